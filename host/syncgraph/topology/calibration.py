"""Comparator -> free-running frequency curves, one per leg, and their inverse.

A curve is ``freq_hz = c0 + c1*cmp + c2*cmp**2`` valid for ``cmp_min..cmp_max``
(the same shape the device stores with calib_set). ``syncgraph calibrate``
measures them; topologies that ask for natural frequencies are turned into base
comparators by inverting them.

Default curve (used when a topology gives no calibration file): a straight line
through 0 Hz at comparator 500 and 2 Hz at comparator 1000 (c0 = -2, c1 = 0.004,
c2 = 0, valid 500..TOP). It mirrors the emulator's realistic plant (a dead zone
near a quarter of full duty, about 2 Hz at mid-range); real legs differ, so
calibrate before trusting absolute frequencies.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from syncgraph.errors import CalibrationError
from syncgraph.proto.generated import TOP


@dataclass(frozen=True)
class Curve:
    """One leg's fitted comparator -> frequency curve."""

    c0: float
    c1: float
    c2: float
    cmp_min: int
    cmp_max: int

    def freq_hz(self, cmp: float) -> float:
        """Frequency at comparator ``cmp`` (extrapolates outside the fit range)."""
        return self.c0 + self.c1 * cmp + self.c2 * cmp * cmp

    def comparator_for(self, freq_hz: float) -> int:
        """Integer comparator in cmp_min..cmp_max whose frequency is closest to ``freq_hz``.

        Raises:
            CalibrationError: the frequency lies outside what the fit range reaches.
        """
        grid = np.arange(self.cmp_min, self.cmp_max + 1, dtype=np.float64)
        f = self.c0 + self.c1 * grid + self.c2 * grid * grid
        lo, hi = float(f.min()), float(f.max())
        # Half a comparator step of slack so the ends of the range are reachable.
        slack = float(np.max(np.abs(np.diff(f)))) if len(f) > 1 else 0.0
        if not (lo - slack <= freq_hz <= hi + slack):
            raise CalibrationError(f"{freq_hz:.3f} Hz is outside this leg's calibrated range "
                                   f"{lo:.3f}..{hi:.3f} Hz (comparators {self.cmp_min}..{self.cmp_max})")
        return int(grid[int(np.argmin(np.abs(f - freq_hz)))])


MAX_CALIBRATION_BYTES = 1 << 20
"""Largest host calibration file read (a few KB for 128 legs)."""

DEFAULT_CURVE = Curve(c0=-2.0, c1=0.004, c2=0.0, cmp_min=500, cmp_max=TOP)


@dataclass(frozen=True)
class Calibration:
    """Curves per node name; nodes without a curve use ``default``."""

    curves: Mapping[str, Curve]
    default: Curve = DEFAULT_CURVE

    def curve(self, node: str) -> Curve:
        """The curve of ``node`` (its own, else the default)."""
        return self.curves.get(node, self.default)

    def to_json(self) -> dict:
        """Plain data for the host calibration file."""
        return {"format": "syncgraph-calibration-1",
                "legs": {k: asdict(v) for k, v in sorted(self.curves.items())}}

    def save(self, path: str | Path) -> None:
        """Write the host calibration file."""
        Path(path).write_text(json.dumps(self.to_json(), indent=2) + "\n", encoding="utf-8")


def load_calibration(path: str | Path) -> Calibration:
    """Read a host calibration file written by ``syncgraph calibrate``.

    Raises:
        CalibrationError: the file is missing or malformed (names the file and leg).
    """
    from syncgraph.topology.loader import read_limited

    p = Path(path)
    raw = read_limited(p, MAX_CALIBRATION_BYTES, CalibrationError)  # a topology may name any path
    try:
        data = json.loads(raw.decode("utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as e:
        raise CalibrationError(f"{p}: not a JSON calibration file: {type(e).__name__}") from None
    legs = data.get("legs") if isinstance(data, dict) else None
    if not isinstance(legs, dict):
        raise CalibrationError(f"{p}: missing object 'legs'")
    curves: dict[str, Curve] = {}
    for name, c in legs.items():
        try:
            curve = Curve(float(c["c0"]), float(c["c1"]), float(c["c2"]), int(c["cmp_min"]), int(c["cmp_max"]))
        except (KeyError, TypeError, ValueError, OverflowError) as e:
            raise CalibrationError(f"{p}: legs.{name[:40]}: needs numbers c0, c1, c2, cmp_min, cmp_max ({e})") from None
        if not all(math.isfinite(v) for v in (curve.c0, curve.c1, curve.c2)) or \
                not 0 <= curve.cmp_min < curve.cmp_max <= TOP:
            raise CalibrationError(f"{p}: legs.{name}: coefficients must be finite and "
                                   f"0 <= cmp_min < cmp_max <= {TOP}")
        curves[name] = curve
    return Calibration(curves)


def natural_frequencies(nodes: int, mean_hz: float, std_hz: float, seed: int) -> np.ndarray:
    """Draw one natural frequency per node from N(mean, std), seeded (numpy default_rng)."""
    return np.random.default_rng(seed).normal(mean_hz, std_hz, size=nodes)


def fit_curve(cmps: np.ndarray, freqs: np.ndarray, min_freq_hz: float = 0.05) -> Curve:
    """Least-squares quadratic over the points where the leg actually turns.

    Raises:
        CalibrationError: fewer than three turning points.
    """
    cmps = np.asarray(cmps, dtype=np.float64)
    freqs = np.asarray(freqs, dtype=np.float64)
    turning = np.isfinite(freqs) & (freqs > min_freq_hz)
    if int(turning.sum()) < 3:
        raise CalibrationError(f"leg turned at only {int(turning.sum())} of {len(cmps)} comparator steps; "
                               "need at least 3 to fit a curve (is it connected and armed?)")
    c2, c1, c0 = np.polyfit(cmps[turning], freqs[turning], 2)
    return Curve(float(c0), float(c1), float(c2), int(cmps[turning].min()), int(cmps[turning].max()))
