"""Several emulator builds measured back to back on the emulator bench.

    ROUNDS=5 SYNCGRAPH_EMU_SIM_SCALE=0.5 .venv/bin/python bench/emu/compare_speed.py OLD/syncgraph-emu NEW/...
    SYNCGRAPH_EMU_SIM_SCALE=0.1 .venv/bin/python bench/emu/compare_speed.py --instructions OLD/... NEW/...

Real-time factors move with the load of a shared machine: the builds take
turns, round after round, and each configuration's median per build is
printed with the ratio to the first build and the raw runs. --instructions
counts instead the instructions each emulator process executes over the
whole bench run (valgrind's cachegrind, no cache model): exact and repeatable,
so a small change shows, but start-up and the table push are included.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

BENCH = Path(__file__).resolve().parent / "bench_emu.py"


def bench(exe: str) -> list[dict]:
    out = subprocess.run([sys.executable, str(BENCH)], env={**os.environ, "SYNCGRAPH_EMU": exe},
                         capture_output=True, text=True, check=True).stdout
    return [json.loads(line) for line in out.splitlines()]


def rates(bins: list[str], rounds: int) -> None:
    res: dict[str, dict[str, list[float]]] = {b: {} for b in bins}
    for _ in range(rounds):
        for b in bins:
            for d in bench(b):
                res[b].setdefault(d["config"], []).append(d["realtime_factor"])
                res[b].setdefault(d["config"] + " [sim s per emulator CPU s]", []).append(
                    d["sim_seconds_per_emulator_cpu_second"])
    for c in res[bins[0]]:
        meds = [statistics.median(res[b][c]) for b in bins]
        print(c, "|", " ".join(f"{m:.1f}" for m in meds), "| ratio",
              " ".join(f"{m / meds[0]:.2f}" for m in meds[1:]), "|", [res[b][c] for b in bins])


def instructions(bins: list[str]) -> None:
    if shutil.which("valgrind") is None:
        sys.exit("--instructions needs valgrind")
    counts: dict[str, list[int]] = {}
    configs: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        for n, b in enumerate(bins):
            wrap = Path(tmp) / f"emu{n}.sh"
            # One log per emulator process, numbered by start time: the bench runs its configurations in order.
            wrap.write_text(f"#!/bin/sh\nexec valgrind --tool=cachegrind --cache-sim=no "
                            f"--cachegrind-out-file=/dev/null --log-file={tmp}/log{n}-$(date +%s%N).txt {b} \"$@\"\n")
            wrap.chmod(0o755)
            configs = [d["config"] for d in bench(str(wrap))]
            logs = sorted(Path(tmp).glob(f"log{n}-*.txt"))
            counts[b] = [int(re.search(r"I\s+refs:\s+([\d,]+)", p.read_text()).group(1).replace(",", "")) for p in logs]
    for i, c in enumerate(configs):
        base = counts[bins[0]][i]
        print(c, "|", " ".join(f"{counts[b][i]:,}" for b in bins), "| ratio",
              " ".join(f"{counts[b][i] / base:.3f}" for b in bins[1:]))


def main() -> int:
    args = sys.argv[1:]
    if args and args[0] == "--instructions":
        instructions(args[1:])
    elif args:
        rates(args, int(os.environ.get("ROUNDS", "3")))
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
