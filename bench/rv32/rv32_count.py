"""Build freestanding rv32imac programs and count the instructions they execute.

The programs are compiled with the flags of the cross-compile check (Debian's
riscv64-unknown-elf-g++, rv32imac, ilp32, freestanding, no C library) but at
-O2, the optimisation the ESP-IDF component gives the core on the chip,
linked against the rv32imac/ilp32 libgcc for soft-float, and run under
qemu-riscv32 with the counting plugin (insn_count_plugin.c). Counting is exact:
every executed guest instruction between a begin and an end marker call.
Instructions whose address lies inside a libgcc soft-float routine (found by
name in the ELF's symbol table) are also counted apart.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

CROSS_CXX = "riscv64-unknown-elf-g++"
CROSS_NM = "riscv64-unknown-elf-nm"
QEMU = "qemu-riscv32"
HOST_CC = "gcc"

# The code-generation flags of tools/cross_check.sh (what it proves builds),
# at the -O2 that firmware/esp32/components/sg_core gives the core in the
# images: counting -Os code would count a tick the chip never runs.
TARGET_FLAGS = ["-march=rv32imac_zicsr_zifencei", "-mabi=ilp32", "-ffreestanding", "-fno-exceptions",
                "-fno-rtti", "-O2", "-std=c++17", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror"]
# The bench's own runtime must not have its loops turned into calls to itself.
RT_FLAGS = ["-fno-builtin", "-fno-tree-loop-distribute-patterns"]
# The harness's fake hardware is excluded from the counts by address, so its
# copy loops must stay in its own functions rather than become memcpy calls.
PROGRAM_FLAGS = ["-fno-threadsafe-statics", "-fno-tree-loop-distribute-patterns"]

# libgcc's single- and double-precision soft-float entry points, and the
# count-leading-zeros helper those routines call on a core without Zbb.
SOFT_FLOAT_SYMBOL = re.compile(
    r"^__(?:(?:add|sub|mul|div)[sd]f3|neg[sd]f2|(?:eq|ne|lt|le|gt|ge|unord|cmp)[sd]f2"
    r"|fix(?:uns)?[sd]f[sd]i|float(?:un)?[sd]i[sd]f|extendsfdf2|truncdfsf2|clzsi2)$")


class CountError(RuntimeError):
    """A tool is missing, a build failed, or a counted program did not finish cleanly."""


@dataclass(frozen=True)
class Segment:
    """One stretch between a begin and an end marker."""

    mark: int
    instructions: int
    soft_float_instructions: int


@dataclass(frozen=True)
class Counted:
    """What one run counted: every segment, and a flat profile per marker pair.

    profile[mark] lists (function, instructions) summed over that pair's
    segments, largest first; instructions outside any sized symbol are
    listed as "?".
    """

    segments: list[Segment]
    profile: dict[int, list[tuple[str, int]]]

    def of(self, mark: int) -> list[Segment]:
        return [s for s in self.segments if s.mark == mark]


def require_tools() -> None:
    """Raise CountError naming the first missing tool and its Debian package."""
    for tool, package in ((CROSS_CXX, "gcc-riscv64-unknown-elf"), (QEMU, "qemu-user"), (HOST_CC, "gcc")):
        if shutil.which(tool) is None:
            raise CountError(f"{tool} not found (Debian package {package}; tools/ensure-system-deps.sh installs it)")


def _run(cmd: list[str], what: str) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise CountError(f"{what} failed ({' '.join(cmd[:3])} ...):\n{proc.stderr.strip()}")


def _stale(target: Path, inputs: list[Path]) -> bool:
    if not target.exists():
        return True
    t = target.stat().st_mtime
    return any(p.stat().st_mtime > t for p in inputs)


def libgcc_path() -> Path:
    """The rv32imac/ilp32 multilib libgcc.a (the zicsr/zifencei spelling selects no multilib)."""
    out = subprocess.run([CROSS_CXX.replace("g++", "gcc"), "-march=rv32imac", "-mabi=ilp32",
                          "-print-libgcc-file-name"], capture_output=True, text=True, check=True).stdout.strip()
    path = Path(out)
    if "rv32imac" not in path.parts or not path.exists():
        raise CountError(f"no rv32imac/ilp32 libgcc.a from the cross compiler (got {out!r})")
    return path


def build_plugin(build_dir: Path) -> Path:
    """Compile the counting plugin for the host's qemu (a shared library)."""
    src = HERE / "insn_count_plugin.c"
    out = build_dir / "insn_count_plugin.so"
    if _stale(out, [src]):
        build_dir.mkdir(parents=True, exist_ok=True)
        _run([HOST_CC, "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-o", str(out), str(src)],
             "building the counting plugin")
    return out


def _headers() -> list[Path]:
    return sorted((ROOT / "firmware/core/include").rglob("*.hpp")) + sorted((HERE / "shim").iterdir())


def build_program(build_dir: Path, name: str, sources: list[Path], with_core: bool = True,
                  extra_flags: list[str] | None = None) -> Path:
    """Compile sources (+ the firmware core, + start.S and rt.cpp) into one static rv32 ELF.

    extra_flags go to the core and the sources (not to start.S and rt.cpp);
    objects are reused from build_dir when newer than their inputs, so give
    each set of extra_flags its own build_dir.
    """
    extra = list(extra_flags or [])
    build_dir.mkdir(parents=True, exist_ok=True)
    include = ["-I", str(HERE / "shim"), "-I", str(ROOT / "firmware/core/include")]
    headers = _headers()
    objects: list[Path] = []

    def compile_one(src: Path, flags: list[str]) -> None:
        rel = src.relative_to(ROOT) if src.is_relative_to(ROOT) else Path(src.name)
        # The flags are part of the object's name: a change of flags is a rebuild.
        tag = hashlib.sha256(" ".join([*TARGET_FLAGS, *flags]).encode()).hexdigest()[:10]
        obj = build_dir / "obj" / (str(rel).replace("/", "_") + f".{tag}.o")
        obj.parent.mkdir(parents=True, exist_ok=True)
        if _stale(obj, [src] + headers):
            _run([CROSS_CXX, *TARGET_FLAGS, *flags, *include, "-c", str(src), "-o", str(obj)], f"compiling {rel}")
        objects.append(obj)

    compile_one(HERE / "start.S", [])
    compile_one(HERE / "rt.cpp", RT_FLAGS)
    if with_core:
        for src in sorted((ROOT / "firmware/core/src").rglob("*.cpp")):
            compile_one(src, extra)
    for src in sources:
        compile_one(src, PROGRAM_FLAGS + extra)
    elf = build_dir / f"{name}.elf"
    _run([CROSS_CXX, "-march=rv32imac_zicsr_zifencei", "-mabi=ilp32", "-nostdlib", "-nostartfiles", "-static",
          "-o", str(elf), *map(str, objects), str(libgcc_path())], f"linking {name}")
    return elf


def symbols(elf: Path) -> dict[str, tuple[int, int]]:
    """Function symbols of the ELF, C++ names demangled: name -> (address, size)."""
    out = subprocess.run([CROSS_NM, "-S", "-C", "--defined-only", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    table: dict[str, tuple[int, int]] = {}
    for line in out.splitlines():
        m = re.match(r"^([0-9a-f]+) (?:([0-9a-f]+) )?([tTwW]) (.+)$", line)
        if m:
            table.setdefault(m.group(4), (int(m.group(1), 16), int(m.group(2) or "0", 16)))
    return table


def _functions(table: dict[str, tuple[int, int]]) -> list[tuple[str, int, int]]:
    """Sized functions by address, without aliases or overlaps (the plugin's profile list)."""
    out: list[tuple[str, int, int]] = []
    for name, (a, size) in sorted(table.items(), key=lambda kv: (kv[1][0], kv[0])):
        if size > 0 and (not out or a >= out[-1][2]):
            out.append((name, a, a + size))
    return out


def soft_float_ranges(elf: Path) -> list[tuple[str, int, int]]:
    """(name, lo, hi) of every soft-float routine linked into the ELF."""
    return sorted((name, a, a + s) for name, (a, s) in symbols(elf).items() if s > 0 and SOFT_FLOAT_SYMBOL.match(name))


def count(elf: Path, args: list[str], marks: list[tuple[str, str]], plugin: Path,
          exclude: str | None = None) -> Counted:
    """Run elf under qemu-riscv32 and return every counted segment and the profile.

    marks: (begin symbol, end symbol) pairs; segment.mark is the pair's index.
    exclude: a regular expression; instructions inside functions whose
    (demangled) name matches are not counted.
    Raises CountError if the program exits non-zero (its checks failed).
    """
    table = symbols(elf)
    funcs = _functions(table)
    lines = []
    for begin, end in marks:
        for sym in (begin, end):
            if sym not in table:
                raise CountError(f"marker {sym} not found in {elf.name}")
        lines.append(f"mark {table[begin][0]:x} {table[end][0]:x}")
    lines += [f"softfloat {lo:x} {hi:x}" for _, lo, hi in soft_float_ranges(elf)]
    if exclude:
        lines += [f"exclude {lo:x} {hi:x}" for name, lo, hi in funcs if re.search(exclude, name)]
    lines += [f"func {lo:x} {hi:x}" for _, lo, hi in funcs]
    with tempfile.TemporaryDirectory(prefix="rv32count-") as tmp:
        cfg = Path(tmp) / "config"
        out = Path(tmp) / "segments"
        cfg.write_text("\n".join(lines) + "\n")
        proc = subprocess.run([QEMU, "-plugin", f"{plugin},config={cfg},out={out}", str(elf), *args],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise CountError(f"{elf.name} {' '.join(args)} exited with status {proc.returncode} "
                             f"(a check in the program failed){': ' + proc.stderr.strip() if proc.stderr else ''}")
        if not out.exists():
            raise CountError(f"the counting plugin wrote nothing for {elf.name}: {proc.stderr.strip()}")
        text = out.read_text().split("\n")
    if "overflow" in text:
        raise CountError(f"{elf.name}: more segments than the plugin keeps")
    segs: list[Segment] = []
    profile: dict[int, list[tuple[str, int]]] = {}
    for line in text:
        parts = line.split()
        if parts and parts[0] == "seg":
            m, n, sf = (int(x) for x in parts[1:])
            segs.append(Segment(m, n, sf))
        elif parts and parts[0] == "func":
            m, i, n = (int(x) for x in parts[1:])
            profile.setdefault(m, []).append((funcs[i][0], n))
    for m, rows in profile.items():
        total = sum(s.instructions for s in segs if s.mark == m)
        unattributed = total - sum(n for _, n in rows)
        if unattributed > 0:
            rows.append(("?", unattributed))
        rows.sort(key=lambda r: -r[1])
    return Counted(segs, profile)


def trace_count(elf: Path, args: list[str]) -> int:
    """Every instruction the program executes, from qemu's one-instruction-per-block exec trace.

    An independent second counter (no plugin), for checking the plugin.
    """
    with tempfile.TemporaryDirectory(prefix="rv32trace-") as tmp:
        log = Path(tmp) / "trace"
        proc = subprocess.run([QEMU, "-singlestep", "-d", "exec,nochain", "-D", str(log), str(elf), *args],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise CountError(f"{elf.name} exited with status {proc.returncode} under the trace")
        with log.open() as f:
            return sum(1 for line in f if line.startswith("Trace "))


def compiler_version() -> str:
    """First line of the cross compiler's --version (the figures depend on it)."""
    out = subprocess.run([CROSS_CXX, "--version"], capture_output=True, text=True, check=True).stdout
    return out.splitlines()[0] if out else CROSS_CXX
