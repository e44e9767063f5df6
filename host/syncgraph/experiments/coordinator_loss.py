"""Coordinator loss: what a collective does when its coordinator dies, in both modes.

Protocol: N = 9 modules, both subgraphs complete (weight k/N), bases 1000. Per seed and
mode the collective is started (distributed: every module computes its own legs from its
in-neighbours' phase reports, the coordinator is a gateway), left to settle, and its order
parameter measured (``r_before``); then the coordinator is killed (off the air and frozen,
then a cold start) for ``kill_s``. When it is back the host pushes the table again and starts
in the same mode, and the order parameter and the legs' motion are measured (``r_after``,
``moving_after``). Centralized mode fails safe: its legs stop at the phases they had, so its
``r_after`` stays high while ``moving_after`` shows that nothing moves; distributed mode
keeps running through the outage.

Emulator only (the kill is a simulation fault).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from syncgraph.errors import DeviceError, SyncgraphError
from syncgraph.proto import generated as g
from syncgraph.recording.model import Recording
from syncgraph.session import connect
from syncgraph.topology import families
from syncgraph.topology.model import Topology
from .common import DEFAULT_URL, emulator_url, print_table, trial_seed, write_csv, write_results

NAME = "coordinator-loss"
PAPER = "not in the paper: distributed mode (one law, two ways of gathering its inputs)"
MODULES = 9
K = 300.0
MOVING_HZ = 0.3
"""A leg counts as moving when it turns faster than this over the measurement window."""


def _push(dev: Any, topo: Topology) -> None:
    try:
        dev.push(topo)
    except DeviceError as e:
        # A first table is pending until the next tick: the read-back waits one tick.
        if not (e.request == "table_read" and e.status == "not_found"):
            raise
        dev.sim_step(1)
        got, _ = dev.read_table()
        if got != topo.table_hash():
            raise DeviceError("table_commit", f"active table 0x{got:08X} is not the pushed 0x{topo.table_hash():08X}") from None


def _start(dev: Any, topo: Topology, mode: str) -> None:
    _push(dev, topo)
    dev.set_mode(mode)  # chosen while stopped: the start enters it
    dev.start()


def _r(rec: Recording) -> float:
    return float(np.mean(np.minimum(rec.r_left, rec.r_right))) if len(rec.r_left) else float("nan")


def _moving(rec: Recording) -> float:
    """Fraction of legs turning faster than MOVING_HZ over the recording."""
    if len(rec.time_s) < 2:
        return float("nan")
    turns = (np.unwrap(rec.angles, axis=0)[-1] - np.unwrap(rec.angles, axis=0)[0]) / (2 * np.pi)
    hz = np.abs(turns) / max(1e-9, float(rec.time_s[-1] - rec.time_s[0]))
    return float(np.mean(hz > MOVING_HZ))


def _one(url: str, mode: str, seed: int, settle_s: float, kill_s: float, hold_s: float) -> dict[str, Any]:
    topo = Topology(MODULES, [1000] * (2 * MODULES), families.complete(MODULES, K))
    dev = connect(emulator_url(url, MODULES, seed))
    try:
        if not dev.is_emulator:
            raise SyncgraphError(f"{url}: coordinator-loss kills the coordinator: emulator only")
        _start(dev, topo, mode)
        before = dev.run_for(settle_s)
        last2 = max(1, int(2.0 / 0.075))
        r_before = _r(_tail(before, last2))
        dev.sim_fault(g.Fault.kill_coordinator, 0, int(kill_s * 1e6))
        dev.run_for(kill_s + 0.5)
        _start(dev, topo, mode)
        dev.run_for(0.5)  # the gateway hears every module again
        after = dev.run_for(hold_s)
        failsafe = float(np.mean((after.flags[-1] & g.NodeFlag.failsafe) != 0)) if len(after.flags) else float("nan")
        return {"seed": seed, "r_before": r_before, "r_after": _r(after), "moving_after": _moving(after),
                "failsafe_after": failsafe}
    finally:
        dev.close()


def _tail(rec: Recording, n: int) -> Recording:
    return rec.slice(max(0, len(rec) - n), len(rec))


PARAMETERS = ("settle_s", "kill_s", "hold_s")
"""What ``params`` (``syncgraph experiment coordinator-loss --set NAME=VALUE``) may override."""


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/coordinator-loss", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        settle_s: float | None = None, kill_s: float = 5.0, hold_s: float = 3.0,
        quiet: bool = False) -> dict[str, Any]:
    """``trials`` seeds per mode (default 5, quick 2); writes results.json and coordinator_loss.csv.

    Raises:
        ValueError: ``params`` names something other than :data:`PARAMETERS`, or a value that is
            not a positive number.
    """
    for name, value in (params or {}).items():
        if name not in PARAMETERS:
            raise ValueError(f"coordinator-loss has no parameter {name!r}; it has {', '.join(PARAMETERS)}")
        v = float(value)
        if not v > 0:
            raise ValueError(f"{name} must be a positive number of seconds, got {value!r}")
        settle_s, kill_s, hold_s = (v if name == "settle_s" else settle_s, v if name == "kill_s" else kill_s,
                                    v if name == "hold_s" else hold_s)
    out = Path(out_dir)
    trials = trials if trials is not None else (2 if quick else 5)
    # --quick runs fewer seeds only: the windows stay those of the full run.
    settle_s = settle_s if settle_s is not None else 20.0
    modes: dict[str, dict[str, Any]] = {}
    rows = []
    for mode in ("centralized", "distributed"):
        runs = [_one(device_url, mode, trial_seed(seed, t), settle_s, kill_s, hold_s) for t in range(trials)]
        modes[mode] = {
            "r_before": [x["r_before"] for x in runs],
            "r_after": [x["r_after"] for x in runs],
            "moving_after": [x["moving_after"] for x in runs],
            "failsafe_after": [x["failsafe_after"] for x in runs],
            "seeds": [x["seed"] for x in runs],
        }
        rows += [(mode, x["seed"], x["r_before"], x["r_after"], x["moving_after"], x["failsafe_after"]) for x in runs]
    results = {
        "experiment": NAME,
        "modes": modes,
        "choices": {"modules": MODULES, "k": K, "edge_weight": K / MODULES, "bases": 1000, "settle_s": settle_s,
                    "kill_s": kill_s, "hold_s": hold_s, "moving_hz": MOVING_HZ,
                    "r": "mean over the window of min(r_left, r_right) from telemetry",
                    "r_before": "last 2 s before the kill", "r_after": f"{hold_s} s after the coordinator is back"},
        "quick": quick, "seed": seed, "device": device_url,
    }
    write_results(out, results)
    write_csv(out / "coordinator_loss.csv", ["mode", "seed", "r_before", "r_after", "moving_after", "failsafe_after"],
              rows)
    print_table("coordinator loss (means over seeds)", ["mode", "r_before", "r_after", "moving_after"],
                [(m, f"{np.mean(v['r_before']):.3f}", f"{np.mean(v['r_after']):.3f}",
                  f"{np.mean(v['moving_after']):.2f}") for m, v in modes.items()], quiet)
    return results
