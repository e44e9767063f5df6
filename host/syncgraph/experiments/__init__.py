"""The paper's experiments, runnable on robots or on the emulator with one command each.

Every experiment module has ``NAME``, ``PAPER`` (the figure it reproduces) and
``run(device_url, out_dir, trials, seed, quick) -> dict``, which writes ``out_dir/results.json``,
CSV tables and PNG figures and prints a short summary. The command line for them is in
:mod:`syncgraph.cli.experiment_cmds`.
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import Any

from . import cbe, coordinator_loss, faults, gait, lf_compare, phase, sparse, sweep
from .common import DEFAULT_URL

MODULES: dict[str, ModuleType] = {
    "sweep": sweep,
    "phase": phase,
    "gait": gait,
    "sparse": sparse,
    "faults": faults,
    "cbe": cbe,
    "lf-compare": lf_compare,
}
"""Experiment name (as on the command line) -> its module in this package."""


EXTRA: dict[str, ModuleType] = {
    "coordinator-loss": coordinator_loss,
}
"""Experiments beyond the paper's: run by name, not part of ``reproduce``."""


def experiment(name: str) -> ModuleType:
    """The module of experiment ``name``.

    Raises:
        KeyError: no such experiment (the message lists the known ones).
    """
    try:
        return MODULES[name] if name in MODULES else EXTRA[name]
    except KeyError:
        raise KeyError(f"unknown experiment {name!r}; known: {', '.join([*MODULES, *EXTRA])}") from None


def run_experiment(name: str, device_url: str | None = None, out_dir: str | Path = "out", trials: int | None = None,
                   seed: int = 1, quick: bool = False, **kw: Any) -> dict[str, Any]:
    """Run one experiment by name (``device_url`` None: the emulator)."""
    return experiment(name).run(device_url or DEFAULT_URL, Path(out_dir), trials, seed, quick, **kw)
