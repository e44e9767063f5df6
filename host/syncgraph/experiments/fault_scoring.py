"""Fig. 4 scored as the paper defines it, on order-parameter traces that use no future samples.

A graph enters the robustness count only if it was synchronised before the first loss: both
subgraphs' r above ``SYNC_R`` over the whole ``SYNC_WINDOW_S`` before the first deactivation;
otherwise it is *excluded* (counted, never scored 0). A *failure* is the paper's: r, after being
above 0.8, falls below 0.6 in a subgraph, and only samples from the first deactivation on can be
one. A graph with no failure after its last deactivation is a *survivor* (reported as such, not
as a ceiling number).

The paper band-passes the angles (3rd order, 1.7-3.5 Hz) and rolling-averages angles and r over
10 samples. A zero-phase filter would let samples after time t decide whether the network failed
at t; here both the band-pass and the rolling averages are causal (state carried forward only),
so the decision at t depends on samples up to t, and the detection lags the drop by the filter's
delay (a few hundred milliseconds next to 3 s between losses).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from syncgraph.analysis import order_parameter, rolling_circular_mean, rolling_mean

SYNC_R = 0.9
"""Synchronised before the first loss: r above this (the paper's synchronisation threshold of Fig. 2A)."""
SYNC_WINDOW_S = 2.0
"""...sustained over this window just before the first deactivation."""
ARM, FAIL = 0.8, 0.6
"""Paper: desynchronised when r, after being above 0.8, falls below 0.6 in at least one subgraph."""
BAND_HZ = (1.7, 3.5)
ROLLING = 10

EXCLUDED, FAILED, SURVIVED = "excluded", "failed", "survived"


def causal_bandpass(x: ArrayLike, low_hz: float, high_hz: float, fs_hz: float, order: int = 3) -> np.ndarray:
    """Third-order Butterworth band-pass along axis 0, forward only (output at i uses x[:i+1])."""
    sos = signal.butter(order, [low_hz, high_hz], btype="bandpass", fs=fs_hz, output="sos")
    return signal.sosfilt(sos, np.asarray(x, dtype=float), axis=0)


def causal_order(t_s: ArrayLike, angles: ArrayLike, active: ArrayLike | None, band_hz: tuple[float, float] = BAND_HZ,
                 rolling: int = ROLLING) -> np.ndarray:
    """(T, 2) r of the left and right subgraphs, Fig. 4's processing made causal.

    Angles (T, nodes; even columns left, odd right) are band-passed through their unit vectors,
    rolling-averaged, turned into each side's order parameter over its active nodes, and the
    order parameter is rolling-averaged again; every step looks only backwards.
    """
    t = np.asarray(t_s, dtype=float)
    th = np.asarray(angles, dtype=float)
    fs = float(1.0 / np.mean(np.diff(t)))
    c = causal_bandpass(np.cos(th), band_hz[0], band_hz[1], fs)
    s = causal_bandpass(np.sin(th), band_hz[0], band_hz[1], fs)
    phase = rolling_circular_mean(np.arctan2(s, c), rolling)
    mask = None if active is None else np.asarray(active, dtype=bool)
    rl = np.abs(order_parameter(phase[:, 0::2], None if mask is None else mask[:, 0::2]))
    rr = np.abs(order_parameter(phase[:, 1::2], None if mask is None else mask[:, 1::2]))
    return np.stack([rolling_mean(rl, rolling), rolling_mean(rr, rolling)], 1)


@dataclass(frozen=True)
class Score:
    """One graph's outcome: excluded, failed after ``count`` deactivations, or survived them all."""

    status: str
    count: Optional[int]
    t_fail_s: Optional[float]


def synchronised_before(t_s: ArrayLike, r: ArrayLike, t_first_s: float, window_s: float = SYNC_WINDOW_S,
                        level: float = SYNC_R) -> bool:
    """Whether every subgraph's r stayed above ``level`` over the ``window_s`` before ``t_first_s``.

    The window must be covered by samples (a trace shorter than the window is not synchronised).
    """
    t = np.asarray(t_s, dtype=float)
    rs = np.asarray(r, dtype=float).reshape(len(t), -1)
    sel = (t >= t_first_s - window_s) & (t < t_first_s)
    if not sel.any() or t[sel][0] - (t_first_s - window_s) > 2 * float(np.median(np.diff(t))):
        return False
    win = rs[sel]
    return bool(np.all(np.isfinite(win)) and np.all(win > level))


def failure_time(t_s: ArrayLike, r: ArrayLike, t_first_s: float, arm: float = ARM, fail: float = FAIL) -> Optional[float]:
    """First time at or after the first deactivation when a subgraph, armed (r above ``arm`` at some
    earlier sample), is below ``fail``; None if none. NaN samples neither arm nor fail."""
    t = np.asarray(t_s, dtype=float)
    rs = np.asarray(r, dtype=float).reshape(len(t), -1)
    best: Optional[float] = None
    for col in rs.T:
        above = np.flatnonzero(col > arm)
        if above.size == 0:
            continue
        cand = np.flatnonzero((col < fail) & (t >= t_first_s) & (np.arange(len(t)) > above[0]))
        if cand.size:
            tf = float(t[cand[0]])
            best = tf if best is None else min(best, tf)
    return best


def score(t_s: ArrayLike, r: ArrayLike, t_deactivations_s: Sequence[float], window_s: float = SYNC_WINDOW_S,
          level: float = SYNC_R, arm: float = ARM, fail: float = FAIL) -> Score:
    """Exclusion, failure and survival of one graph from its (T, sides) r trace and loss times."""
    if not t_deactivations_s:
        raise ValueError("a fault trial needs at least one deactivation")
    times = np.asarray(t_deactivations_s, dtype=float)
    if np.any(np.diff(times) <= 0):
        raise ValueError("deactivation times must increase")
    if not synchronised_before(t_s, r, float(times[0]), window_s, level):
        return Score(EXCLUDED, None, None)
    tf = failure_time(t_s, r, float(times[0]), arm, fail)
    if tf is None:
        return Score(SURVIVED, None, None)
    return Score(FAILED, int(np.sum(times <= tf)), tf)
