"""The package as `pip install ./host` gives it: the emulator built by CMake alone, core commands
without the `plots` extra, Python 3.10 to 3.13, a license and metadata.

The wheel test builds and installs the package into a fresh venv (minutes: it compiles the
emulator), so it is marked slow: `pytest -m slow tests/host/test_packaging.py`.
"""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import time
import venv
from pathlib import Path

import pytest

from syncgraph.cli.common import EXTRA_MODULES

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

REPO = Path(__file__).resolve().parents[2]
HOST = REPO / "host"
PACKAGE = HOST / "syncgraph"
PYPROJECT = tomllib.loads((HOST / "pyproject.toml").read_text())

WITHOUT_EXTRAS = """
import sys
for m in {modules!r}:
    sys.modules[m] = None  # as if not installed: importing it raises ModuleNotFoundError
from syncgraph.cli import main
code = main(sys.argv[1:])
print(sorted(m for m in {modules!r} if sys.modules.get(m) is not None), file=sys.stderr)
sys.exit(code)
"""


def _without_extras(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    code = WITHOUT_EXTRAS.format(modules=sorted(EXTRA_MODULES))
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd, timeout=60)


def test_core_commands_work_without_the_plots_extra(tmp_path: Path) -> None:
    r = _without_extras("topology", "complete", "--modules", "2", "-o", "t.toml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _without_extras("--help", cwd=tmp_path)
    assert r.returncode == 0 and "record" in r.stdout and "plot" in r.stdout
    assert "(not installed: install it with pip install 'syncgraph[plots]')" in " ".join(r.stdout.split())
    r = _without_extras("replay", "--help", cwd=tmp_path)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("args", [["plot", "run1"], ["demo", "--out", "d"], ["experiment", "sweep", "--out", "s"],
                                  ["reproduce", "--quick", "--out", "p", "--json"]])
def test_commands_needing_the_extra_say_what_to_install(tmp_path: Path, args: list[str]) -> None:
    r = _without_extras(*args, cwd=tmp_path)
    assert r.returncode == 1
    assert "needs matplotlib, which is not installed; install it with pip install 'syncgraph[plots]'" in r.stderr
    assert "Traceback" not in r.stderr and list(tmp_path.iterdir()) == []
    if "--json" in args:
        assert json.loads(r.stdout)["kind"] == "MissingExtra"


def test_dependencies_split_core_from_plots() -> None:
    project = PYPROJECT["project"]
    core = " ".join(project["dependencies"])
    assert "matplotlib" not in core and "scipy" not in core
    assert any(d.startswith("tomli>=") and "python_version < '3.11'" in d for d in project["dependencies"])
    extras = project["optional-dependencies"]
    assert {d.split(">=")[0] for d in extras["plots"]} == set(EXTRA_MODULES)
    assert "syncgraph[plots]" in extras["test"]  # `make test` installs host[test]: the tests draw figures
    assert project["requires-python"] == ">=3.10"
    for minor in range(10, 14):
        assert f"Programming Language :: Python :: 3.{minor}" in project["classifiers"]
    assert project["license"] == "Apache-2.0" and project["urls"]
    assert (HOST / "LICENSE").resolve() == (REPO / "LICENSE").resolve()
    assert (REPO / "LICENSE").read_text().lstrip().startswith("Apache License")


# Standard-library names that Python 3.10 does not have (3.11 and later), by module.
NEWER_THAN_310 = {
    "tomllib": None, "wsgiref.types": None,
    "typing": {"Self", "LiteralString", "Never", "NotRequired", "Required", "TypeVarTuple", "Unpack",
               "assert_never", "assert_type", "reveal_type", "dataclass_transform", "get_overloads", "override",
               "TypeAliasType"},
    "enum": {"StrEnum", "ReprEnum", "EnumCheck", "FlagBoundary", "verify", "member", "nonmember", "global_enum",
             "property"},
    "asyncio": {"TaskGroup", "timeout", "Runner", "Barrier"},
    "datetime": {"UTC"},
    "contextlib": {"chdir"},
    "hashlib": {"file_digest"},
    "itertools": {"batched"},
    "operator": {"call"},
    "math": {"cbrt", "exp2", "sumprod"},
}
BUILTINS_NEWER_THAN_310 = {"ExceptionGroup", "BaseExceptionGroup"}


def newer_than_310(source: str) -> list[str]:
    """What ``source`` uses that Python 3.10 lacks: imports and attributes of NEWER_THAN_310 outside a
    ``try`` that has a fallback, ``except*``, unpacking in a subscript, the exception-group builtins,
    and ``add_note``. Syntax newer still (3.12's f-strings, ``type`` statements) does not parse on the
    3.11 that runs the tests, so it cannot reach this check."""
    tree = ast.parse(source)
    guarded = {id(n) for t in ast.walk(tree) if isinstance(t, ast.Try) and t.handlers for n in ast.walk(t)
               if n in t.body or any(n is d for b in t.body for d in ast.walk(b))}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name in NEWER_THAN_310 and NEWER_THAN_310[a.name] is None
                      and id(node) not in guarded]
        elif isinstance(node, ast.ImportFrom) and node.module in NEWER_THAN_310:
            names = NEWER_THAN_310[node.module]
            found += [f"{node.module}.{a.name}" for a in node.names if (names is None or a.name in names)
                      and id(node) not in guarded]
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            names = NEWER_THAN_310.get(node.value.id)
            if names and node.attr in names:
                found.append(f"{node.value.id}.{node.attr}")
        elif isinstance(node, ast.Name) and node.id in BUILTINS_NEWER_THAN_310:
            found.append(node.id)
        elif type(node).__name__ == "TryStar":
            found.append("except*")
        elif isinstance(node, ast.Subscript) and any(isinstance(e, ast.Starred) for e in (
                node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice])):
            found.append("a[*b]")
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "add_note":
            found.append(".add_note()")
    return found


def test_the_package_uses_nothing_python_310_lacks() -> None:
    used = {str(p.relative_to(HOST)): newer_than_310(p.read_text()) for p in PACKAGE.rglob("*.py")}
    assert {k: v for k, v in used.items() if v} == {}


def test_the_310_check_can_fail() -> None:
    assert newer_than_310("import tomllib\n") == ["tomllib"]
    assert newer_than_310("try:\n    import tomllib\nexcept ModuleNotFoundError:\n    import tomli as tomllib\n") == []
    assert newer_than_310("from typing import Self, Any\n") == ["typing.Self"]
    assert newer_than_310("import datetime\nx = datetime.UTC\n") == ["datetime.UTC"]
    assert newer_than_310("raise ExceptionGroup('x', [])\n") == ["ExceptionGroup"]
    assert newer_than_310("try:\n    pass\nexcept* ValueError:\n    pass\n") == ["except*"]
    assert newer_than_310("x = a[*b]\n") == ["a[*b]"]


def test_the_emulator_only_cmake_tree_needs_no_test_or_cross_tools(tmp_path: Path) -> None:
    cmake = shutil.which("cmake")
    cxx = shutil.which("g++") or shutil.which("c++")
    if not cmake or not cxx:
        pytest.skip("cmake or a C++ compiler missing")
    r = subprocess.run([cmake, "-S", str(REPO), "-B", str(tmp_path), "-DSG_EMULATOR_ONLY=ON",
                        f"-DCMAKE_CXX_COMPILER={cxx}"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    cache = (tmp_path / "CMakeCache.txt").read_text()
    assert "DOCTEST_INCLUDE_DIR" not in cache and "CMAKE_C_COMPILER:" not in cache  # no doctest, no C compiler
    r = subprocess.run([cmake, "--build", str(tmp_path), "--target", "help"], capture_output=True, text=True)
    targets = {ln.split()[1].split(":")[0] for ln in r.stdout.splitlines() if ln.startswith("... ")}
    assert {"syncgraph-emu", "sg_core"} <= targets
    assert not any(t.startswith(("sg_core_tests", "sg_fuzz", "sg_reliability")) for t in targets), targets


@pytest.mark.slow
def test_pip_install_builds_the_emulator_in_a_fresh_venv(tmp_path: Path) -> None:
    """`pip install ./host` into a new venv: the emulator runs from the venv without `make build`."""
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("SYNCGRAPH_EMU", "VIRTUAL_ENV")}
    env["PATH"] = "/usr/bin:/bin"  # the repo's build tree and the dev venv are not on it
    t0 = time.monotonic()
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", str(HOST)], capture_output=True, text=True,
                       env=env, cwd=tmp_path, timeout=1800)
    install_s = time.monotonic() - t0
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    print(json.dumps({"bench": "pip_install_host", "install_s": install_s}))
    emu = env_dir / "bin" / "syncgraph-emu"
    r = subprocess.run([str(emu), "--help"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0 and r.stderr.startswith("usage: syncgraph-emu --modules N")
    r = subprocess.run([str(env_dir / "bin" / "syncgraph"), "info", "--port", "emu://?modules=2", "--json"],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=60)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["role"] == "emulator" and info["emulator_modules"] == 2
    r = subprocess.run([str(env_dir / "bin" / "syncgraph"), "plot", "x"], capture_output=True, text=True,
                       env=env, cwd=tmp_path)
    assert r.returncode == 1 and "pip install 'syncgraph[plots]'" in r.stderr
