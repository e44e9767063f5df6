"""What an experiment gets back from a device: telemetry as arrays, plus learner decisions.

A :class:`Trace` is the experiments' view of a recording: device time, every node's angle and
active flag in wire order (node = 2 * module + side, side 0 = left), and the edge learner's
decision events. Traces from consecutive ``run`` calls concatenate into one experiment record.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .analysis import FloatArray


@dataclass(frozen=True)
class LearnerEvent:
    """One decision of the onboard edge learner (the schema's learner_event)."""

    t_s: float
    decision: int
    candidate: int
    action: str
    reward: float
    error_before_rad: float
    error_after_rad: float
    positive: int
    negative: int


@dataclass
class Trace:
    """Telemetry of one or more runs.

    Attributes:
        t_s: device time of every tick, seconds, shape (T,).
        theta: latest measured angle per node, radians in [0, 2 pi), shape (T, 2N).
        active: whether the node's module was active at that tick, shape (T, 2N).
        events: learner decisions in time order.
        marks: named instants (e.g. deactivations) as (time, label, payload) tuples.
    """

    t_s: FloatArray
    theta: FloatArray
    active: np.ndarray
    events: list[LearnerEvent] = field(default_factory=list)
    marks: list[tuple[float, str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.t_s = np.asarray(self.t_s, dtype=float)
        self.theta = np.asarray(self.theta, dtype=float)
        self.active = np.asarray(self.active, dtype=bool)
        if self.theta.ndim != 2 or self.theta.shape[0] != self.t_s.shape[0] or self.theta.shape[1] % 2:
            raise ValueError(f"trace angles must be (ticks, 2*modules); got {self.theta.shape} for {self.t_s.shape[0]} ticks")
        if self.active.shape != self.theta.shape:
            raise ValueError(f"active flags {self.active.shape} do not match angles {self.theta.shape}")

    @property
    def modules(self) -> int:
        return self.theta.shape[1] // 2

    @property
    def left(self) -> FloatArray:
        """Left-leg angles, (T, N)."""
        return self.theta[:, 0::2]

    @property
    def right(self) -> FloatArray:
        """Right-leg angles, (T, N)."""
        return self.theta[:, 1::2]

    @property
    def active_modules(self) -> np.ndarray:
        """Module active flags, (T, N) (a module's two legs share one flag)."""
        return self.active[:, 0::2] & self.active[:, 1::2]

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def window(self, t0: float, t1: float) -> "Trace":
        """Samples with t0 <= t < t1 (events and marks in the same span)."""
        sel = (self.t_s >= t0) & (self.t_s < t1)
        return Trace(self.t_s[sel], self.theta[sel], self.active[sel],
                     [e for e in self.events if t0 <= e.t_s < t1],
                     [m for m in self.marks if t0 <= m[0] < t1])

    def mark(self, label: str, payload: Any = None) -> None:
        """Record a named instant at the end of what was recorded so far."""
        t = float(self.t_s[-1]) if len(self) else 0.0
        self.marks.append((t, label, payload))

    @staticmethod
    def empty(modules: int) -> "Trace":
        return Trace(np.zeros(0), np.zeros((0, 2 * modules)), np.zeros((0, 2 * modules), dtype=bool))

    def extend(self, other: "Trace") -> None:
        """Append a later run's telemetry in place."""
        if other.theta.shape[1] != self.theta.shape[1]:
            raise ValueError(f"cannot join a {other.modules}-module trace to a {self.modules}-module one")
        self.t_s = np.concatenate([self.t_s, other.t_s])
        self.theta = np.concatenate([self.theta, other.theta])
        self.active = np.concatenate([self.active, other.active])
        self.events.extend(other.events)
        self.marks.extend(other.marks)


def concat(traces: Sequence[Trace]) -> Trace:
    """Join traces in order (they must have the same module count)."""
    if not traces:
        raise ValueError("nothing to concatenate")
    out = Trace(traces[0].t_s.copy(), traces[0].theta.copy(), traces[0].active.copy(),
                list(traces[0].events), list(traces[0].marks))
    for t in traces[1:]:
        out.extend(t)
    return out
