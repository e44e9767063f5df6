"""Steps shared by several experiments: base comparators, topologies, steady-state readings.

The topology families themselves come from :mod:`syncgraph.topology.families` (the host's
one source of truth for k/N and g/N normalisation); this module only composes them the way
the paper's protocols do, and reads traces the way its figures do.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.recording.model import Recording
from syncgraph.topology import families
from syncgraph.topology.model import Edge, Topology


TICK_MS = 75.0
"""The paper's usual control tick."""


def topology(modules: int, bases: Sequence[int], edges: Iterable[Edge], tick_ms: float = TICK_MS) -> Topology:
    """A validated table: the given bases and edges, with the experiment's tick."""
    return Topology(modules, tuple(int(b) for b in bases), tuple(edges), tick_ms, source="<experiment>")


@dataclass(frozen=True)
class Subgraphs:
    """Per-tick order parameters of the left and right subgraphs."""

    t_s: np.ndarray
    z_left: np.ndarray
    z_right: np.ndarray

    @property
    def r_left(self) -> np.ndarray:
        return np.abs(self.z_left)

    @property
    def r_right(self) -> np.ndarray:
        return np.abs(self.z_right)

    @property
    def delta_signed(self) -> np.ndarray:
        """psi_L - psi_R in (-pi, pi]."""
        return an.phase_difference(np.angle(self.z_left), np.angle(self.z_right), signed=True)


def subgraphs(trace: Recording, active_only: bool = True, theta: np.ndarray | None = None) -> Subgraphs:
    """Order parameters of each side (eq. 1), over active nodes unless ``active_only`` is False.

    ``theta`` replaces the trace's angles (e.g. band-passed ones) while keeping its flags.
    """
    th = trace.angles if theta is None else theta
    mask = trace.active if active_only else None
    ml = None if mask is None else mask[:, 0::2]
    mr = None if mask is None else mask[:, 1::2]
    return Subgraphs(trace.time_s, an.order_parameter(th[:, 0::2], ml), an.order_parameter(th[:, 1::2], mr))


def steady_r(trace: Recording, window: int = 10) -> tuple[float, float]:
    """Mean of the rolling-averaged r of each side over the trace (give it the steady window)."""
    sg = subgraphs(trace)
    return (float(np.nanmean(an.rolling_mean(sg.r_left, window))),
            float(np.nanmean(an.rolling_mean(sg.r_right, window))))


def steady_phase(trace: Recording, window: int = 10) -> tuple[float, float, float]:
    """Left-right phase difference over a steady window (Fig. 2B's processing).

    Returns (|mean| in [0, pi], signed circular mean in (-pi, pi], std of the deviations), after
    a rolling average of ``window`` samples of the signed difference.
    """
    d = subgraphs(trace).delta_signed
    smooth = an.wrap_pi(an.rolling_circular_mean(d, window))
    mean = float(an.wrap_pi(np.angle(np.mean(np.exp(1j * smooth)))))
    dev = an.wrap_pi(smooth - mean)
    return abs(mean), mean, float(np.std(dev))


def tail(trace: Recording, seconds: float) -> Recording:
    """The last ``seconds`` of a trace (the steady-state window)."""
    if len(trace) == 0:
        return trace
    return trace.window(float(trace.time_s[-1]) - seconds + 1e-9, float(trace.time_s[-1]) + 1.0)


def complete_both(modules: int, k: float) -> list[Edge]:
    """All-to-all coupling k inside both subgraphs (eq. 2)."""
    return families.complete(modules, k, "both") if k != 0 else []
