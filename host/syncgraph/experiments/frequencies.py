"""Natural frequencies as the paper assigned them: drawn from a Gaussian, then calibrated per leg.

The paper drew one natural frequency per actuator and calibrated its PWM so the leg ran near it.
Here each trial measures its own legs (two uncoupled windows at two comparators, a straight line
per leg, which is what the emulated DC motor is above its dead zone) and inverts that line. The
variant ``"plant"`` puts every base at the nominal comparator of the mean frequency, so the only
spread is the legs' own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from syncgraph.calibrate import leg_frequencies
from syncgraph.proto.generated import TOP
from syncgraph.topology.calibration import DEFAULT_CURVE, natural_frequencies
from . import procedures as pr
from .rig import Rig

CAL_CMP = (800, 1200)
"""Comparators of the two calibration windows: both above the emulated dead zone (cmp 500), either side of 1000."""
CAL_SETTLE_S = 1.0
CAL_MEASURE_S = 4.0


@dataclass(frozen=True)
class Assignment:
    """The bases a trial runs with and how they were obtained."""

    bases: list[int]
    target_hz: list[float] | None
    measured_hz_at: dict[int, list[float]]

    def as_dict(self) -> dict[str, Any]:
        return {"bases": self.bases, "target_hz": self.target_hz,
                "measured_hz_at_cmp": {str(c): f for c, f in self.measured_hz_at.items()}}


def draw(nodes: int, mean_hz: float, std_hz: float, seed: int) -> np.ndarray:
    """One natural frequency per node from N(mean, std), seeded."""
    return natural_frequencies(nodes, mean_hz, std_hz, seed)


def measure_lines(rig: Rig, modules: int) -> dict[int, np.ndarray]:
    """Each leg's free-running frequency (Hz) at the calibration comparators, uncoupled."""

    out: dict[int, np.ndarray] = {}
    for c in CAL_CMP:
        rig.push(pr.topology(modules, [c] * (2 * modules), []))
        rig.run(CAL_SETTLE_S)
        out[c] = leg_frequencies(rig.run(CAL_MEASURE_S))
    return out


def bases_through_lines(target_hz: np.ndarray, lines: dict[int, np.ndarray]) -> list[int]:
    """Invert each leg's two-point line at its target frequency (clamped to 0..TOP).

    Raises:
        ValueError: a leg whose frequency did not rise between the two comparators (it is stuck
            or in its dead zone): it cannot be calibrated.
    """
    (c0, f0), (c1, f1) = sorted(lines.items())
    slope = (np.asarray(f1) - np.asarray(f0)) / (c1 - c0)
    bad = np.flatnonzero(~(np.isfinite(slope) & (slope > 0)))
    if bad.size:
        raise ValueError(f"legs {bad.tolist()} did not speed up between comparators {c0} and {c1}; cannot calibrate")
    cmp = c0 + (np.asarray(target_hz) - np.asarray(f0)) / slope
    return [int(v) for v in np.clip(np.rint(cmp), 0, TOP)]


def assign(rig: Rig, modules: int, mode: str, mean_hz: float, std_hz: float, seed: int) -> Assignment:
    """The bases of one trial: ``"assigned"`` (Gaussian draw through each leg's measured line) or
    ``"plant"`` (every leg at the nominal comparator of the mean).

    Raises:
        ValueError: an unknown mode, or a leg that cannot be calibrated.
    """
    nodes = 2 * modules
    if mode == "plant":
        return Assignment([DEFAULT_CURVE.comparator_for(mean_hz)] * nodes, None, {})
    if mode == "assigned":
        target = draw(nodes, mean_hz, std_hz, seed)
        lines = measure_lines(rig, modules)
        return Assignment(bases_through_lines(target, lines), [float(x) for x in target],
                          {c: [float(x) for x in f] for c, f in lines.items()})
    raise ValueError(f"frequencies must be 'assigned' or 'plant', got {mode!r}")
