"""Fig. 4's scoring rules on synthetic order-parameter traces: exclusion, failure only after a
deactivation and only from past samples, survivors kept apart from failures."""

from __future__ import annotations

import numpy as np
import pytest

from syncgraph.analysis import bandpass_angle, order_parameter
from syncgraph.experiments import fault_scoring as fs

DT = 0.075
T = np.arange(0, 20, DT)


def _r(*segments: tuple[float, float, float]) -> np.ndarray:
    """(T, 2) r: 0.97 everywhere except (t0, t1, value) segments on the left side."""
    r = np.full((len(T), 2), 0.97)
    for t0, t1, v in segments:
        r[(T >= t0) & (T < t1), 0] = v
    return r


def test_a_graph_not_synchronised_over_the_window_before_the_first_loss_is_excluded():
    # synchronised only 1 s before the first loss at t = 8: the 2 s window is not sustained
    r = _r((0, 7.0, 0.5))
    s = fs.score(T, r, [8.0, 11.0, 14.0])
    assert s.status == fs.EXCLUDED and s.count is None
    # the same trace synchronised 2.5 s before the loss is scored
    assert fs.score(T, _r((0, 5.5, 0.5)), [8.0, 11.0, 14.0]).status == fs.SURVIVED
    # a dip inside the window (r 0.85 < 0.9) also excludes
    assert fs.score(T, _r((6.5, 7.0, 0.85)), [8.0, 11.0]).status == fs.EXCLUDED


def test_a_drop_before_the_first_deactivation_is_no_failure():
    # r fell below 0.6 at t = 2 (start-up transient), long before the losses: not a failure
    r = _r((2.0, 3.0, 0.3))
    s = fs.score(T, r, [8.0, 11.0, 14.0])
    assert s.status == fs.SURVIVED and s.t_fail_s is None


def test_failure_counts_the_deactivations_made_before_it():
    r = _r((12.0, 20.0, 0.4))  # falls after the second loss (t = 11), before the third (t = 14)
    s = fs.score(T, r, [8.0, 11.0, 14.0])
    assert s.status == fs.FAILED and s.count == 2
    assert 12.0 <= s.t_fail_s < 12.0 + DT


def test_failure_needs_arming_and_a_fall_below_0_6():
    r = _r((9.0, 20.0, 0.7))  # lower but not below 0.6
    assert fs.score(T, r, [8.0, 11.0]).status == fs.SURVIVED
    never_armed = np.full((len(T), 2), 0.5)
    assert fs.failure_time(T, never_armed, 8.0) is None


def test_survivors_are_not_given_a_count():
    s = fs.score(T, _r(), [8.0, 11.0, 14.0, 17.0])
    assert s == fs.Score(fs.SURVIVED, None, None)


def test_bad_deactivation_lists_are_refused():
    with pytest.raises(ValueError, match="at least one"):
        fs.score(T, _r(), [])
    with pytest.raises(ValueError, match="increase"):
        fs.score(T, _r(), [8.0, 8.0])


def _angles(drift_from_s: float) -> np.ndarray:
    """Four legs per side at 2 Hz; from ``drift_from_s`` one left leg runs at 2.6 Hz."""
    th = np.tile(2 * np.pi * 2.0 * T[:, None], (1, 8)) + np.linspace(0, 0.1, 8)
    late = T >= drift_from_s
    th[late, 0] += 2 * np.pi * 0.6 * (T[late] - drift_from_s)
    return np.mod(th, 2 * np.pi)


def test_the_causal_order_parameter_uses_no_future_samples():
    a, b = _angles(12.0), _angles(10.0)  # identical up to t = 10
    ra, rb = fs.causal_order(T, a, None), fs.causal_order(T, b, None)
    upto = T < 10.0
    np.testing.assert_allclose(ra[upto], rb[upto])


def _scatter(from_s: float) -> np.ndarray:
    """Synchronised legs; from ``from_s`` the left legs spread evenly round the circle (r -> 0)."""
    th = np.tile(2 * np.pi * 2.0 * T[:, None], (1, 8))
    late = T >= from_s
    th[np.ix_(late, [0, 2, 4, 6])] += np.array([0.0, 0.5, 1.0, 1.5]) * np.pi
    return np.mod(th, 2 * np.pi)


def test_a_zero_phase_filter_would_see_the_failure_before_it_happens_the_causal_one_does_not():
    fs_hz = 1 / DT
    before = T < 12.0

    def zero_phase_r(th: np.ndarray) -> np.ndarray:
        return np.abs(order_parameter(bandpass_angle(th, 1.7, 3.5, fs_hz)[:, 0::2]))

    # Zero-phase processing (forward and backward): r before the change already feels it.
    lookahead = np.max(np.abs(zero_phase_r(_scatter(12.0))[before] - zero_phase_r(_scatter(1e9))[before]))
    assert lookahead > 0.05
    # The causal trace is the same as the unchanged one until the change...
    np.testing.assert_allclose(fs.causal_order(T, _scatter(12.0), None)[before],
                               fs.causal_order(T, _scatter(1e9), None)[before])
    # ...and the failure it finds comes after the change, within the filters' delay.
    tf = fs.failure_time(T, fs.causal_order(T, _scatter(12.0), None), 8.0)
    assert tf is not None and 12.0 <= tf < 13.5
