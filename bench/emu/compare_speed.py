"""Real-time factors of several emulator builds, measured back to back.

    ROUNDS=5 SYNCGRAPH_EMU_SIM_SCALE=0.5 .venv/bin/python bench/emu/compare_speed.py OLD/syncgraph-emu NEW/...

The machine is shared and its load moves: the builds take turns, round
after round, and each configuration's median per build is printed with the
ratio to the first build and the raw runs.
"""
import json, os, subprocess, sys, statistics
bins = sys.argv[1:]
rounds = int(os.environ.get("ROUNDS", "3"))
res = {b: {} for b in bins}
for r in range(rounds):
    for b in bins:
        out = subprocess.run([".venv/bin/python", "bench/emu/bench_emu.py"], env={**os.environ, "SYNCGRAPH_EMU": b},
                             capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            d = json.loads(line)
            res[b].setdefault(d["config"], []).append(d["realtime_factor"])
cfgs = list(res[bins[0]])
for c in cfgs:
    meds = [statistics.median(res[b][c]) for b in bins]
    print(c, "|", " ".join(f"{m:.1f}" for m in meds), "| ratio", " ".join(f"{m/meds[0]:.2f}" for m in meds[1:]), "|", [res[b][c] for b in bins])
