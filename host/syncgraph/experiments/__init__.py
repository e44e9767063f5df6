"""The paper's experiments, runnable on robots or on the emulator with one command each.

Every experiment module has ``NAME``, ``PAPER`` (the figure it reproduces), ``PROTOCOL`` (every
open parameter with the rule that sets it, see :mod:`.protocol`), ``TRIALS`` (the paper's trial
count), ``run(device_url, out_dir, trials, seed, quick, params=...) -> dict``, which writes
``out_dir/results.json``, CSV tables and figures and prints a short summary, ``headline`` and
``holds`` (the paper's conclusion, tested on a result) and ``write_outputs``. The command line
for them is in :mod:`syncgraph.cli.experiment_cmds`.
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import Any

from . import cbe, coordinator_loss, faults, gait, lf_compare, phase, sparse, sweep
from .common import DEFAULT_URL
from .sensitivity import split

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
                   seed: int = 1, quick: bool = False, params: dict[str, Any] | None = None,
                   **kw: Any) -> dict[str, Any]:
    """Run one experiment by name (``device_url`` None: the emulator).

    ``params`` overrides protocol parameters by name (text is converted to the rule's type); a
    plant parameter of :data:`.sensitivity.DEVICE_PARAMETERS` changes the emulator URL instead.
    """
    url = device_url or DEFAULT_URL
    proto: dict[str, Any] = {}
    for k, v in (params or {}).items():
        url, over = split(k, v, url)
        proto.update(over)
    return experiment(name).run(url, Path(out_dir), trials, seed, quick, params=proto, **kw)
