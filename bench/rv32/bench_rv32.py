"""Instructions the ESP32-C6 executes per control tick, counted exactly.

Builds tick_program.cpp with the firmware core for rv32imac (the flags of the
cross-compile check), runs it under qemu-riscv32 with the counting plugin for
each table size, and prints one JSON object:

    {"bench": "rv32_instructions", "clock_mhz": 160, "entries": [
      {"path": "coordinator_tick" | "module_tick", "size": "paper" | "64x6" | "max",
       "arith": "float", "instructions": N, "soft_float_instructions": N,
       "us_at_cpi1": X, ...}, ...]}

`instructions` is the mean over the measured ticks (each tick is counted on
its own; min and max are given too); `top_functions` is the flat profile
(instructions spent in each function itself, per tick). The program's fake
radio, serial link and store are not counted: only the core's own work and
its calls into them. The program is deterministic, so the
figures repeat exactly from run to run on any machine; they change only when
the code (or the compiler) does. `us_at_cpi1` assumes one instruction per
cycle at 160 MHz: an optimistic bound, since loads, taken branches and
multiplies take more than one cycle on the C6.

Usage: .venv/bin/python bench/rv32/bench_rv32.py [--sizes paper,64x6,max]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import rv32_count  # noqa: E402

CLOCK_MHZ = 160  # ESP32-C6 CPU clock
SIZES = {  # size -> (modules, edges), as tick_program.cpp builds them
    "paper": (9, 156),
    "64x6": (64, 768),
    "max": (64, 8192),
}
# Arithmetic variants of the core to count: name -> extra compiler flags for
# the core and the program. Only the float law exists today; a law chosen at
# compile time for FPU-less chips is counted by adding its flags here, and
# its entries then carry its name in "arith".
# float: the float law, as the ESP32 and S3 run it (here built for rv32, so its
# float operations are the soft-float calls an FPU-less chip would make);
# fixed: the ESP32-C6's own capacity profile, whose coordinator runs the integer law.
ARITH: dict[str, list[str]] = {"float": [], "fixed": ["-DSG_CAPACITY_PROFILE=SG_CAPACITY_ESP32C6"]}
MARKS = [("sg_mark_begin_0", "sg_mark_end_0"), ("sg_mark_begin_1", "sg_mark_end_1")]
PATHS = ["coordinator_tick", "module_tick"]
# The program's fake hardware (radio bus, serial, store): not the chip's work.
FAKE_HARDWARE = r"^\(anonymous namespace\)::Bench"
TOP_FUNCTIONS = 8


def short_name(name: str) -> str:
    """A demangled name without its argument list (sg::compute_law(...) -> sg::compute_law)."""
    anon = "(anonymous namespace)"
    depth = 0
    i = 0
    while i < len(name):
        if name.startswith(anon, i):
            i += len(anon)
            continue
        ch = name[i]
        if ch == "(" and depth == 0 and i > 0 and not name.endswith("operator", 0, i):
            return name[:i]
        depth += ch == "<"
        depth -= ch == ">"
        i += 1
    return name


def entry(path: str, size: str, arith: str, segments: list[rv32_count.Segment],
          profile: list[tuple[str, int]]) -> dict[str, object]:
    if not segments:
        raise rv32_count.CountError(f"no {path} was counted at size {size}")
    n = [s.instructions for s in segments]
    sf = [s.soft_float_instructions for s in segments]
    mean = round(sum(n) / len(n))
    modules, edges = SIZES[size]
    total = max(1, sum(c for _, c in profile))
    return {
        "path": path, "size": size, "arith": arith, "modules": modules, "nodes": 2 * modules, "edges": edges,
        "instructions": mean, "soft_float_instructions": round(sum(sf) / len(sf)),
        "instructions_min": min(n), "instructions_max": max(n), "ticks_counted": len(n),
        "us_at_cpi1": round(mean / CLOCK_MHZ, 1),
        "top_functions": [{"function": short_name(name), "instructions": round(n / len(segments)),
                           "share": round(n / total, 3)}
                          for name, n in profile[:TOP_FUNCTIONS]],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=",".join(SIZES), help="comma-separated subset of " + ", ".join(SIZES))
    ap.add_argument("--build-dir", type=Path, default=rv32_count.ROOT / "build" / "rv32")
    args = ap.parse_args(argv)
    sizes = [s for s in args.sizes.split(",") if s]
    unknown = [s for s in sizes if s not in SIZES]
    if unknown:
        ap.error(f"unknown size(s) {', '.join(unknown)} (known: {', '.join(SIZES)})")
    try:
        rv32_count.require_tools()
        plugin = rv32_count.build_plugin(args.build_dir)
        entries = []
        for arith, flags in ARITH.items():
            elf = rv32_count.build_program(args.build_dir / arith, "tick_program",
                                           [Path(__file__).resolve().parent / "tick_program.cpp"], extra_flags=flags)
            for size in sizes:
                counted = rv32_count.count(elf, [size], MARKS, plugin, exclude=FAKE_HARDWARE)
                for mark, path in enumerate(PATHS):
                    entries.append(entry(path, size, arith, counted.of(mark), counted.profile.get(mark, [])))
    except rv32_count.CountError as e:
        print(f"bench_rv32: {e}", file=sys.stderr)
        return 1
    print(json.dumps({
        "bench": "rv32_instructions",
        "target": "rv32imac/ilp32 -O2 freestanding, libgcc soft-float (ESP32-C6 has no FPU)",
        "compiler": rv32_count.compiler_version(),
        "counter": "qemu-riscv32 TCG plugin, every executed instruction between markers",
        "clock_mhz": CLOCK_MHZ,
        "entries": entries,
    }, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
