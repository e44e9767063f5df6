"""The paper's derived numbers: critical coupling, confidence intervals,
eq. 4's m_i, phase-error RMSE, and floor-contact (stance) statistics for gait diagrams.
Fig. 4's desynchronisation scoring is in :mod:`.fault_scoring`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from syncgraph.analysis import FloatArray, order_parameter, resample_angles, wrap_2pi, wrap_pi


def critical_coupling(k: ArrayLike, r: ArrayLike, threshold: float = 0.90) -> Optional[float]:
    """First coupling k (in sweep order) whose order parameter exceeds ``threshold``.

    ``r`` may be 1-D (one subgraph) or 2-D with one column per subgraph; then every subgraph
    must exceed the threshold at that k. None when no k reaches it.
    """
    ks = np.asarray(k, dtype=float)
    rs = np.asarray(r, dtype=float)
    if rs.ndim == 1:
        rs = rs[:, None]
    if rs.shape[0] != ks.shape[0]:
        raise ValueError(f"k has {ks.shape[0]} values but r has {rs.shape[0]}")
    ok = np.all(rs > threshold, axis=1)
    idx = np.flatnonzero(ok)
    return float(ks[idx[0]]) if idx.size else None


@dataclass(frozen=True)
class Interval:
    """Mean with a two-sided confidence interval from Student's t distribution."""

    mean: float
    low: float
    high: float
    n: int


def t_interval(x: ArrayLike, confidence: float = 0.95) -> Interval:
    """Mean and t-interval (n - 1 degrees of freedom), as in Fig. 4B's inset.

    A single sample has no spread estimate: its interval is (nan, nan).
    """
    a = np.asarray(x, dtype=float).ravel()
    if a.size == 0:
        raise ValueError("t-interval of an empty sample")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    m = float(a.mean())
    if a.size < 2:
        return Interval(m, float("nan"), float("nan"), 1)
    half = float(stats.t.ppf(0.5 + confidence / 2, a.size - 1) * a.std(ddof=1) / np.sqrt(a.size))
    return Interval(m, m - half, m + half, int(a.size))


def segment_difference_metric(
    t_s: ArrayLike,
    theta_left: ArrayLike,
    theta_right: ArrayLike,
    t_start: float,
    duration_s: float = 10.0,
    segment_s: float = 0.05,
) -> float:
    """Eq. 4: m = mean over segments of |r_L - r_R| (complex order parameters).

    The window [t_start, t_start + duration) is cut into segments of ``segment_s`` (the paper:
    200 segments of 50 ms in 10 s). Telemetry comes once per tick (often 75 ms), so the angles
    are interpolated (unwrapped) to each segment's midpoint. 2 means two perfectly synchronised
    subgraphs in anti-phase, 0 global synchrony.
    """
    n_seg = int(round(duration_s / segment_s))
    if n_seg < 1:
        raise ValueError(f"window {duration_s} s holds no {segment_s} s segment")
    t = np.asarray(t_s, dtype=float)
    mids = t_start + (np.arange(n_seg) + 0.5) * segment_s
    if mids[0] < t[0] or mids[-1] > t[-1]:
        raise ValueError(
            f"metric window {t_start:.3f}..{t_start + duration_s:.3f} s is outside the recording {t[0]:.3f}..{t[-1]:.3f} s"
        )
    zl = order_parameter(resample_angles(t, theta_left, mids))
    zr = order_parameter(resample_angles(t, theta_right, mids))
    return float(np.mean(np.abs(zl - zr)))


def phase_error(delta: ArrayLike, target_rad: float) -> FloatArray:
    """Signed error of a phase difference from its target, wrapped to (-pi, pi]."""
    return wrap_pi(np.asarray(delta, dtype=float) - target_rad)


def rmse(err: ArrayLike) -> float:
    """Root mean square of an error trace."""
    e = np.asarray(err, dtype=float)
    if e.size == 0:
        raise ValueError("RMSE of an empty trace")
    return float(np.sqrt(np.mean(e**2)))


def in_stance(theta: ArrayLike, stance_start_rad: float, stance_end_rad: float) -> np.ndarray:
    """Whether each angle lies in the stance arc [start, end) (going the positive way round)."""
    th = wrap_2pi(theta)
    a = float(wrap_2pi(stance_start_rad))
    width = float(wrap_2pi(stance_end_rad - stance_start_rad))
    return wrap_2pi(th - a) < width


def stance_overlap(contact_left: ArrayLike, contact_right: ArrayLike) -> float:
    """How much the two sides stand together: |L and R| / |L or R| over time and modules.

    Near 1 for in-phase (gallop-like) contact, near 0 for alternating (trot-like) contact when
    each leg is in stance less than half the cycle.
    """
    cl = np.asarray(contact_left, dtype=bool)
    cr = np.asarray(contact_right, dtype=bool)
    if cl.shape != cr.shape:
        raise ValueError(f"left contact {cl.shape} and right contact {cr.shape} differ in shape")
    union = np.logical_or(cl, cr).sum()
    if union == 0:
        return float("nan")
    return float(np.logical_and(cl, cr).sum() / union)
