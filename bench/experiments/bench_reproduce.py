"""Benchmark: wall time of `syncgraph reproduce --quick` and of the full paper-sized run.

Prints one JSON object: wall seconds, device seconds covered and their ratio for each mode
(targets: quick within 60 s, full within 15 minutes on 2 cores). Needs syncgraph-emu.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

from syncgraph.errors import EmulatorNotFound
from syncgraph.link.emu_binary import find_emulator


def main() -> int:
    try:
        emu = find_emulator()
    except EmulatorNotFound as e:
        print(json.dumps({"benchmark": "experiments_reproduce", "skipped": str(e)}))
        return 0
    from syncgraph.experiments.reproduce import reproduce

    out: dict = {"benchmark": "experiments_reproduce", "emulator": str(emu), "jobs": 2, "cpus": os.cpu_count()}
    modes = sys.argv[1:] or ["quick", "full"]
    for mode in modes:
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            s = reproduce(Path(d), quick=mode == "quick", jobs=2, progress=False)
            wall = time.perf_counter() - t
        out[mode] = {"wall_s": round(wall, 2), "device_s": round(s["device_s"], 1),
                     "device_per_wall": round(s["device_s"] / wall, 1),
                     "target_s": 60 if mode == "quick" else 900, "within_target": wall < (60 if mode == "quick" else 900),
                     "experiment_cpu_s": {k: round(v, 2) for k, v in s["cpu_s"].items()}}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
