"""Start-up of a background emulator: `syncgraph emu start`, and the first command that uses it.

Runs the real CLI as a user would (a new process each time), in a state root of
its own, and measures:

    emu_start_s       process launch of `syncgraph emu start --modules 9` -> it exits, the
                      emulator listening and powered on (interpreter and imports included)
    emulator_ready_s  of which: spawning syncgraph-emu until it reported its port and its
                      module count (the `startup_s` its state records)
    info_named_s      `syncgraph info --port emu://NAME` on the running emulator, launch -> exit
    info_oneshot_s    `syncgraph info --port 'emu://?modules=9'` (spawns its own emulator), for comparison
    stop_s            `syncgraph emu stop NAME`, launch -> exit (the emulator gone)

Each is repeated `--repeats` times; medians and minima are printed with the load average.

Prints one JSON object: {"bench": "emu_start", ...}.

Usage: .venv/bin/python bench/startup/bench_emu_start.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = Path(sys.executable).parent / "syncgraph"


def timed(args: list[str], env: dict[str, str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    p = subprocess.run([str(CLI), *args], env=env, capture_output=True, text=True, timeout=60)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"syncgraph {' '.join(args)} failed: {p.stderr.strip()}")
    return dt, p.stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    figures: dict[str, list[float]] = {k: [] for k in ("emu_start_s", "emulator_ready_s", "info_named_s",
                                                        "info_oneshot_s", "stop_s")}
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, SYNCGRAPH_EMU_STATE=str(Path(tmp) / "state"))
        for _ in range(a.repeats):
            dt, out = timed(["emu", "start", "--name", "bench", "--modules", "9", "--json"], env)
            figures["emu_start_s"].append(dt)
            figures["emulator_ready_s"].append(float(json.loads(out)["startup_s"]))
            figures["info_named_s"].append(timed(["info", "--port", "emu://bench", "--json"], env)[0])
            figures["info_oneshot_s"].append(timed(["info", "--port", "emu://?modules=9", "--json"], env)[0])
            figures["stop_s"].append(timed(["emu", "stop", "bench"], env)[0])
    print(json.dumps({
        "bench": "emu_start", "repeats": a.repeats, "load_average_1min": os.getloadavg()[0],
        **{k: {"median": statistics.median(v), "min": min(v)} for k, v in figures.items()},
    }))


if __name__ == "__main__":
    main()
