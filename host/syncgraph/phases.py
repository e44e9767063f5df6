"""Phase arithmetic of leg angles: wrapping, the order parameter, left-right differences.

Only numpy, so a recording can use it without loading the filters of
:mod:`syncgraph.analysis` (which builds on this module). Angles are radians with
the node on the last axis; ``mask`` selects the nodes that take part.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

TWO_PI = 2.0 * np.pi


def wrap_pi(x: ArrayLike) -> FloatArray:
    """Wrap angles to the half-open interval (-pi, pi]."""
    a = np.asarray(x, dtype=float)
    w = np.mod(a + np.pi, TWO_PI) - np.pi
    # mod maps +pi to -pi; the paper's signed difference keeps +pi.
    return np.where(w == -np.pi, np.pi, w)


def wrap_2pi(x: ArrayLike) -> FloatArray:
    """Wrap angles to [0, 2 pi)."""
    return np.mod(np.asarray(x, dtype=float), TWO_PI)


def _masked_unit(theta: ArrayLike, mask: Optional[ArrayLike]) -> tuple[ComplexArray, FloatArray]:
    th = np.asarray(theta, dtype=float)
    z = np.exp(1j * th)
    if mask is None:
        w = np.ones_like(th)
    else:
        w = np.broadcast_to(np.asarray(mask, dtype=bool), th.shape).astype(float)
    return z * w, w


def order_parameter(theta: ArrayLike, mask: Optional[ArrayLike] = None) -> ComplexArray:
    """Complex order parameter r e^{i psi} = (1/N) sum_j e^{i theta_j} over the last axis (eq. 1).

    The paper prints e^{theta_j}; the imaginary unit is meant. With a mask, N counts only the
    selected nodes; rows with no selected node give NaN.
    """
    z, w = _masked_unit(theta, mask)
    n = w.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = z.sum(axis=-1) / n
    return np.where(n > 0, out, np.nan + 0j)


def order_r_psi(theta: ArrayLike, mask: Optional[ArrayLike] = None) -> tuple[FloatArray, FloatArray]:
    """Magnitude r in [0, 1] and mean phase psi in [0, 2 pi) of the order parameter."""
    z = order_parameter(theta, mask)
    return np.abs(z), wrap_2pi(np.angle(z))


def circular_mean(theta: ArrayLike, mask: Optional[ArrayLike] = None) -> FloatArray:
    """Circular mean atan2(sum sin, sum cos) over the last axis, in [0, 2 pi) (CBE rules)."""
    z, _ = _masked_unit(theta, mask)
    s = z.sum(axis=-1)
    return wrap_2pi(np.arctan2(s.imag, s.real))


def phase_difference(psi_left: ArrayLike, psi_right: ArrayLike, signed: bool = False) -> FloatArray:
    """Left-right phase difference: signed in (-pi, pi], or its magnitude in [0, pi]."""
    d = wrap_pi(np.asarray(psi_left, dtype=float) - np.asarray(psi_right, dtype=float))
    return d if signed else np.abs(d)
