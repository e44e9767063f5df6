"""Signal processing of recorded leg angles, as the paper's Materials and Methods state it.

Everything here is pure numpy/scipy and works on plain arrays, so it runs the same on
recordings from robots and from the emulator. Conventions:

* angles are radians; arrays of node angles have the node on the last axis;
* ``mask`` arguments select the nodes that take part (e.g. only active ones), same shape
  as the angles or broadcastable to them;
* filters are third-order Butterworth, applied forwards and backwards (zero phase).

Angles wrap, so an angle is never filtered or averaged directly: we filter or average its
unit vector e^{i theta} and take the argument again. That is the only meaningful reading of
"filter the angle trace" for a sawtooth in [0, 2 pi).
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

# The phase arithmetic lives in phases.py (numpy only); it is part of this module's surface.
from syncgraph.phases import (  # noqa: F401
    TWO_PI,
    ComplexArray,
    FloatArray,
    circular_mean,
    order_parameter,
    order_r_psi,
    phase_difference,
    wrap_2pi,
    wrap_pi,
)

def rolling_mean(x: ArrayLike, window: int = 10) -> FloatArray:
    """Trailing rolling average over ``window`` samples along axis 0.

    The first window-1 outputs average what is available so far, so the output has the
    input's length and a constant signal stays constant.
    """
    if window < 1:
        raise ValueError(f"rolling window must be at least 1 sample, got {window}")
    a = np.asarray(x, dtype=float)
    if a.shape[0] == 0:
        return a.copy()
    c = np.cumsum(a, axis=0)
    out = np.empty_like(a)
    head = min(window, a.shape[0])
    counts = np.arange(1, head + 1).reshape((-1,) + (1,) * (a.ndim - 1))
    out[:head] = c[:head] / counts
    if a.shape[0] > window:
        out[window:] = (c[window:] - c[:-window]) / window
    return out


def rolling_circular_mean(theta: ArrayLike, window: int = 10) -> FloatArray:
    """Rolling average of angles (through their unit vectors), in [0, 2 pi)."""
    th = np.asarray(theta, dtype=float)
    c = rolling_mean(np.cos(th), window)
    s = rolling_mean(np.sin(th), window)
    return wrap_2pi(np.arctan2(s, c))


def _check_fs(fs_hz: float, *cutoffs: float) -> None:
    if not np.isfinite(fs_hz) or fs_hz <= 0:
        raise ValueError(f"sample rate must be positive, got {fs_hz}")
    for f in cutoffs:
        if not 0 < f < fs_hz / 2:
            raise ValueError(f"filter frequency {f} Hz must lie in (0, {fs_hz / 2:g}) Hz (Nyquist) for fs = {fs_hz:g} Hz")


def _sosfiltfilt(sos: NDArray[np.float64], x: FloatArray) -> FloatArray:
    # Short recordings cannot take scipy's default padding; pad as much as they allow.
    n = x.shape[0]
    default_pad = 3 * (2 * sos.shape[0] + 1)
    return signal.sosfiltfilt(sos, x, axis=0, padlen=min(default_pad, max(n - 1, 0)))


def butter_lowpass(x: ArrayLike, cutoff_hz: float, fs_hz: float, order: int = 3) -> FloatArray:
    """Zero-phase Butterworth low-pass along axis 0 (default third order, as in the paper)."""
    _check_fs(fs_hz, cutoff_hz)
    sos = signal.butter(order, cutoff_hz, btype="lowpass", fs=fs_hz, output="sos")
    return _sosfiltfilt(sos, np.asarray(x, dtype=float))


def butter_bandpass(x: ArrayLike, low_hz: float, high_hz: float, fs_hz: float, order: int = 3) -> FloatArray:
    """Zero-phase Butterworth band-pass along axis 0 (default third order, as in the paper)."""
    if not low_hz < high_hz:
        raise ValueError(f"band-pass needs low < high, got {low_hz} and {high_hz} Hz")
    _check_fs(fs_hz, low_hz, high_hz)
    sos = signal.butter(order, [low_hz, high_hz], btype="bandpass", fs=fs_hz, output="sos")
    return _sosfiltfilt(sos, np.asarray(x, dtype=float))


def lowpass_angle(theta: ArrayLike, cutoff_hz: float, fs_hz: float, order: int = 3) -> FloatArray:
    """Low-pass an angle trace through its unit vector; result in [0, 2 pi)."""
    th = np.asarray(theta, dtype=float)
    c = butter_lowpass(np.cos(th), cutoff_hz, fs_hz, order)
    s = butter_lowpass(np.sin(th), cutoff_hz, fs_hz, order)
    return wrap_2pi(np.arctan2(s, c))


def bandpass_angle(theta: ArrayLike, low_hz: float, high_hz: float, fs_hz: float, order: int = 3) -> FloatArray:
    """Band-pass an angle trace through its unit vector; result in [0, 2 pi).

    Keeps the leg's fundamental rotation (the paper's 1.7-3.5 Hz band around ~2 Hz) and drops
    encoder noise and slow drifts, before order parameters are computed (Fig. 4, S4).
    """
    th = np.asarray(theta, dtype=float)
    c = butter_bandpass(np.cos(th), low_hz, high_hz, fs_hz, order)
    s = butter_bandpass(np.sin(th), low_hz, high_hz, fs_hz, order)
    return wrap_2pi(np.arctan2(s, c))


def sample_rate(t_s: ArrayLike) -> float:
    """Mean sample rate of a time vector in Hz (telemetry comes once per control tick)."""
    t = np.asarray(t_s, dtype=float)
    if t.size < 2:
        raise ValueError("need at least two samples to know the sample rate")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError("time stamps must strictly increase")
    return float(1.0 / np.mean(dt))


def natural_frequencies(t_s: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Mean rotation frequency (Hz) of every node over a window: slope of the unwrapped angle.

    Used on an uncoupled (k = 0) window to measure the realised natural frequencies.
    """
    t = np.asarray(t_s, dtype=float)
    th = np.unwrap(np.asarray(theta, dtype=float), axis=0)
    if t.size < 2:
        raise ValueError("need at least two samples to fit a frequency")
    tc = t - t.mean()
    slope = (tc[:, None] * (th - th.mean(axis=0))).sum(axis=0) / (tc**2).sum()
    return slope / TWO_PI


def resample_angles(t_s: ArrayLike, theta: ArrayLike, t_new: ArrayLike) -> FloatArray:
    """Angles at new instants by linear interpolation of the unwrapped angle, in [0, 2 pi)."""
    t = np.asarray(t_s, dtype=float)
    th = np.unwrap(np.asarray(theta, dtype=float), axis=0)
    tn = np.asarray(t_new, dtype=float)
    if th.ndim == 1:
        return wrap_2pi(np.interp(tn, t, th))
    return wrap_2pi(np.stack([np.interp(tn, t, th[:, j]) for j in range(th.shape[1])], axis=1))
