"""The closed-form airtime model beside the emulator's airtime model, per configuration.

    .venv/bin/python bench/emu/airtime_check.py [--markdown]

Prints one JSON object per (mode, modules, tick, PHY rate, seed): the model's utilisation and
occupancy, the emulator's measured busy fraction, and the delivered fraction of the modules'
frames beside the model's spread-traffic and synchronized-burst figures (see
tests/sim/emu_airtime.py for how each is measured). --markdown prints the table of
sim_harness/AIRTIME.md instead, seeds averaged.
"""
from __future__ import annotations

import dataclasses
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "sim"))

from emu_airtime import measure  # noqa: E402

CONFIGS = [(9, 75, 1), (28, 75, 1), (6, 20, 1), (16, 20, 11), (32, 10, 54), (64, 20, 24), (64, 75, 6)]
SEEDS = (1, 2, 3)


def main() -> int:
    markdown = "--markdown" in sys.argv[1:]
    rows = []
    for mode in ("centralized", "distributed"):
        for modules, tick_ms, mbps in CONFIGS:
            runs = [measure(mode, modules, tick_ms, mbps, seed=s) for s in SEEDS]
            if not markdown:
                for r in runs:
                    print(json.dumps({"bench": "airtime_check", **dataclasses.asdict(r)}), flush=True)
                continue
            mean = lambda key: statistics.mean(getattr(r, key) for r in runs)  # noqa: E731
            rows.append(f"| {mode} | {modules} | {tick_ms:g} | {mbps:g} | {runs[0].model_utilisation:.3f} | "
                        f"{mean('utilisation'):.3f} | {runs[0].model_spread_delivered:.3f} | "
                        f"{runs[0].model_burst_delivered:.3f} | {mean('uplink_delivered'):.3f} |")
    if markdown:
        print("| mode | N | tick ms | Mbit/s | model utilisation | measured busy | model delivered, spread | "
              "model delivered, burst | measured delivered |")
        print("|---|---|---|---|---|---|---|---|---|")
        print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
