"""Telemetry of two emulator builds, compared byte for byte over seeds and options.

    .venv/bin/python bench/emu/compare_telemetry.py OLD/syncgraph-emu NEW/syncgraph-emu

A speed-up of the emulator must not move a bit of what it reports: every
case (plant, floor, backbone, lossy radio, ideal plant, fixed law, a plant
change and a module reboot mid-run) runs under both binaries and the
telemetry payloads are hashed. Exits 1 if any case differs.
"""
import hashlib, os, sys
sys.path.insert(0, "tests/sim")
import emu_client
from emu_client import EmuClient, complete_subgraph_edges
from syncgraph.proto import generated as g

CASES = [
    ("realistic", ()),
    ("floor", ("--floor",)),
    ("backbone", ("--backbone", "0.001")),
    ("lossy", ("--loss", "0.1", "--burst", "3", "--jitter-us", "2000", "--duplicate", "0.05", "--reorder", "0.05", "--encoder-noise", "0.003")),
    ("floor+backbone+quad", ("--floor", "--backbone", "0.0005", "--encoder", "quadrature:512")),
    ("ideal", ("--plant", "ideal", "--radio", "ideal")),
    ("fixed-law", ("--law", "fixed", "--physics-us", "700")),
]

def digest(exe, args, seed, modules):
    os.environ["SYNCGRAPH_EMU"] = exe
    with EmuClient(*args, modules=modules, seed=seed) as c:
        c.hello()
        c.push_table([1000] * (2 * modules), complete_subgraph_edges(modules, 200))
        c.start()
        c.step(150)
        c.ok(g.SimPlant(param=g.PlantParam.load_torque, node=3, value=0.001))
        c.ok(g.SimPlant(param=g.PlantParam.speed_scale, node=255, value=1.2))
        c.step(100)
        c.ok(g.SimFault(fault=g.Fault.reboot_module, target=2, value=0))
        c.step(100)
        h = hashlib.sha256(b"".join(c.telemetry_payloads)).hexdigest()[:16]
        return h, len(c.telemetry_payloads)

base, new = sys.argv[1], sys.argv[2]
bad = 0
for name, args in CASES:
    for seed in (1, 5, 23):
        for modules in (3, 9):
            a, b = digest(base, args, seed, modules), digest(new, args, seed, modules)
            ok = a == b
            bad += not ok
            print(f"{name:22s} seed {seed:2d} modules {modules}: {a} {b} {'same' if ok else 'DIFFERENT'}")
print("differences:", bad)
sys.exit(1 if bad else 0)
