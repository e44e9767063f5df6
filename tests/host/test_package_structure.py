"""The host package's shape: every module imports on its own, and imports only flow one way.

The import graph is read from the source (module-level imports, not those under
``if TYPE_CHECKING``), so a cycle fails here even when import order happens to
hide it at run time. An import inside a function is refused too: it is the
usual way to hide a cycle, and it moves import errors to whenever the function
first runs.
"""
from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

import syncgraph

ROOT = Path(syncgraph.__file__).resolve().parent

# Function-level imports that remain, each with why it is not fixed here.
KNOWN_INNER_IMPORTS = {
    # The loader imports calibration, and calibration reuses the loader's size-limited file read:
    # a real cycle inside topology, to be cut by giving that reader a module of its own.
    ("syncgraph.topology.calibration", "syncgraph.topology.loader"),
}


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _resolve(node: ast.ImportFrom | ast.Import, importer: str) -> list[str]:
    """The syncgraph modules an import statement loads (a name imported from a package counts
    as that submodule when one exists)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == "syncgraph"]
    base = node.module or ""
    if node.level:
        pkg = importer if _is_package(importer) else importer.rsplit(".", 1)[0]
        parts = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
        base = ".".join(parts + ([base] if base else []))
    if base.split(".")[0] != "syncgraph":
        return []
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]


def _module_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    found: list[ast.Import | ast.ImportFrom] = []

    def walk(body: list[ast.stmt]) -> None:
        for stmt in body:
            if isinstance(stmt, (ast.Import, ast.ImportFrom)):
                found.append(stmt)
            elif isinstance(stmt, ast.If):
                if "TYPE_CHECKING" in ast.unparse(stmt.test):
                    continue  # annotations only: never executed
                walk(stmt.body)
                walk(stmt.orelse)
            elif isinstance(stmt, ast.Try):
                walk(stmt.body)
                for h in stmt.handlers:
                    walk(h.body)

    walk(tree.body)
    return found


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        graph[name] = {t for n in _module_level_imports(tree) for t in _resolve(n, name) if t != name}
    return graph


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        state[n] = 2
        stack.pop()
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def _part(module: str) -> str:
    """The subpackage (or top-level module) a module belongs to: syncgraph.session.device -> session."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "syncgraph"


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n != "syncgraph.__main__"))
def test_every_module_imports(name: str) -> None:
    assert importlib.import_module(name).__name__ == name


def test_the_module_list_matches_what_python_finds() -> None:
    found = {m.name for m in pkgutil.walk_packages(syncgraph.__path__, "syncgraph.")} | {"syncgraph"}
    assert found == set(MODULES)


def test_no_import_cycle_between_modules() -> None:
    assert _find_cycle(_graph()) is None


def test_no_import_cycle_between_subpackages() -> None:
    parts: dict[str, set[str]] = {}
    for a, targets in _graph().items():
        for b in targets:
            # The package's front door (syncgraph/__init__) may use anything; nothing may use it back.
            if _part(a) != _part(b) and _part(a) != "syncgraph":
                parts.setdefault(_part(a), set()).add(_part(b))
    assert _find_cycle(parts) is None, parts


def test_no_part_imports_the_package_front_door() -> None:
    users = sorted(a for a, targets in _graph().items() if "syncgraph" in targets and a != "syncgraph")
    assert users == []


def test_imports_inside_functions_are_only_the_known_ones() -> None:
    inner = set()
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for node in ast.walk(fn):
                    if isinstance(node, (ast.Import, ast.ImportFrom)):
                        inner |= {(name, t) for t in _resolve(node, name)}
    assert inner <= KNOWN_INNER_IMPORTS


def test_the_checker_sees_a_cycle() -> None:
    # The cycle finder itself must be able to fail, or the tests above prove nothing.
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None
