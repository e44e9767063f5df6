"""Signal processing and metrics on synthetic data whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from syncgraph import analysis as an
from syncgraph.experiments import metrics as mt


def test_wrap_pi_keeps_plus_pi_and_maps_into_range():
    x = np.array([0.0, np.pi, -np.pi, 3 * np.pi, 2 * np.pi + 0.1, -0.1])
    w = an.wrap_pi(x)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    assert w[1] == pytest.approx(np.pi) and w[2] == pytest.approx(np.pi)
    assert w[4] == pytest.approx(0.1) and w[5] == pytest.approx(-0.1)


def test_order_parameter_of_identical_angles_is_one_with_that_phase():
    theta = np.full((3, 7), 1.2)
    r, psi = an.order_r_psi(theta)
    assert np.allclose(r, 1.0) and np.allclose(psi, 1.2)


def test_order_parameter_of_evenly_spread_angles_is_zero():
    theta = np.linspace(0, 2 * np.pi, 9, endpoint=False)
    assert abs(an.order_parameter(theta)) < 1e-12


def test_order_parameter_two_clusters_closed_form():
    # half the nodes at 0, half at a: |(1 + e^{ia})/2| = |cos(a/2)|, psi = a/2
    a = 1.0
    theta = np.array([0, 0, 0, a, a, a])
    r, psi = an.order_r_psi(theta)
    assert r == pytest.approx(abs(math.cos(a / 2)))
    assert psi == pytest.approx(a / 2)


def test_order_parameter_mask_drops_nodes_and_empty_rows_are_nan():
    theta = np.array([[0.0, 0.0, np.pi], [0.0, 0.0, np.pi]])
    mask = np.array([[True, True, False], [False, False, False]])
    r, _ = an.order_r_psi(theta, mask)
    assert r[0] == pytest.approx(1.0)
    assert np.isnan(r[1])


def test_circular_mean_across_the_wrap():
    theta = np.array([2 * np.pi - 0.2, 0.4])
    assert an.circular_mean(theta) == pytest.approx(0.1)


def test_phase_difference_signed_and_magnitude():
    assert an.phase_difference(0.1, 2 * np.pi - 0.1, signed=True) == pytest.approx(0.2)
    assert an.phase_difference(0.1, 0.3, signed=True) == pytest.approx(-0.2)
    assert an.phase_difference(0.1, 0.3) == pytest.approx(0.2)
    assert an.phase_difference(np.pi + 0.5, 0.0) == pytest.approx(np.pi - 0.5)


def test_rolling_mean_matches_explicit_loop():
    rng = np.random.default_rng(3)
    x = rng.normal(size=37)
    got = an.rolling_mean(x, 10)
    want = np.array([x[max(0, i - 9): i + 1].mean() for i in range(x.size)])
    assert np.allclose(got, want)
    with pytest.raises(ValueError, match="window"):
        an.rolling_mean(x, 0)


def test_rolling_circular_mean_does_not_break_at_the_wrap():
    theta = np.tile([0.1, 2 * np.pi - 0.1], 20)
    out = an.rolling_circular_mean(theta, 10)
    assert np.all(np.minimum(out, 2 * np.pi - out) < 0.11)


def test_lowpass_keeps_slow_and_removes_fast_sine():
    fs = 100.0
    t = np.arange(0, 20, 1 / fs)
    slow = np.sin(2 * np.pi * 0.5 * t)
    fast = 0.5 * np.sin(2 * np.pi * 20 * t)
    y = an.butter_lowpass(slow + fast, 6.0, fs)
    core = slice(200, -200)
    assert np.max(np.abs(y[core] - slow[core])) < 0.01


def test_bandpass_keeps_2hz_and_removes_dc_and_8hz():
    fs = 40.0
    t = np.arange(0, 30, 1 / fs)
    mid = np.sin(2 * np.pi * 2.4 * t)
    y = an.butter_bandpass(3.0 + mid + np.sin(2 * np.pi * 8 * t), 1.7, 3.5, fs)
    core = slice(200, -200)
    assert np.max(np.abs(y[core] - mid[core])) < 0.05


def test_filters_reject_frequencies_above_nyquist():
    with pytest.raises(ValueError, match="Nyquist"):
        an.butter_lowpass(np.zeros(100), 7.0, 13.3)
    with pytest.raises(ValueError, match="low < high"):
        an.butter_bandpass(np.zeros(100), 3.5, 1.7, 40)


def test_bandpass_angle_recovers_a_noisy_rotation():
    fs = 13.33
    t = np.arange(0, 30, 1 / fs)
    true = an.wrap_2pi(2 * np.pi * 2.1 * t + 0.3)
    rng = np.random.default_rng(0)
    noisy = true + rng.normal(0, 0.3, t.size)
    out = an.bandpass_angle(noisy, 1.7, 3.5, fs)
    err = an.wrap_pi(out - true)[50:-50]
    assert np.sqrt(np.mean(err**2)) < 0.15


def test_lowpass_angle_of_constant_phase_across_wrap():
    theta = np.where(np.arange(200) % 2 == 0, 0.05, 2 * np.pi - 0.05)
    out = an.lowpass_angle(theta, 0.9, 13.33)
    # the alternating +-0.05 is a 6.7 Hz ripple: removed away from the edges
    assert np.all(np.abs(an.wrap_pi(out))[30:-30] < 1e-3)


def test_natural_frequencies_from_unwrapped_slope():
    t = np.arange(0, 8, 0.075)
    f = np.array([1.8, 2.0, 2.3])
    theta = an.wrap_2pi(2 * np.pi * f[None, :] * t[:, None] + np.array([0.1, 2.0, 4.0]))
    assert np.allclose(an.natural_frequencies(t, theta), f, atol=1e-9)


def test_resample_angles_interpolates_through_wrap():
    t = np.array([0.0, 1.0])
    th = np.array([2 * np.pi - 0.2, 0.2])
    assert an.wrap_pi(an.resample_angles(t, th, [0.5]))[0] == pytest.approx(0.0, abs=1e-12)


def test_critical_coupling_first_k_over_threshold_for_all_subgraphs():
    k = np.arange(0, 50, 5)
    rl = np.array([0.2, 0.4, 0.91, 0.95, 0.99, 0.99, 0.99, 0.99, 0.99, 0.99])
    rr = np.array([0.3, 0.5, 0.80, 0.92, 0.99, 0.99, 0.99, 0.99, 0.99, 0.99])
    assert mt.critical_coupling(k, rl) == 10
    assert mt.critical_coupling(k, np.stack([rl, rr], 1)) == 15
    assert mt.critical_coupling(k, np.zeros(10)) is None
    with pytest.raises(ValueError, match="k has"):
        mt.critical_coupling(k, rl[:3])


def test_t_interval_matches_formula():
    x = np.array([2.0, 3.0, 3.0, 4.0, 5.0])
    iv = mt.t_interval(x)
    half = stats.t.ppf(0.975, 4) * np.std(x, ddof=1) / np.sqrt(5)
    assert iv.mean == pytest.approx(3.4)
    assert iv.low == pytest.approx(3.4 - half) and iv.high == pytest.approx(3.4 + half)
    assert math.isnan(mt.t_interval([1.0]).low)
    with pytest.raises(ValueError, match="empty"):
        mt.t_interval([])


def test_m_metric_is_two_for_anti_phase_and_zero_for_in_phase():
    t = np.arange(0, 12, 0.075)
    base = an.wrap_2pi(2 * np.pi * 2.0 * t)
    left = np.repeat(base[:, None], 5, 1)
    anti = an.wrap_2pi(left + np.pi)
    assert mt.segment_difference_metric(t, left, anti, 1.0) == pytest.approx(2.0)
    assert mt.segment_difference_metric(t, left, left, 1.0) == pytest.approx(0.0)
    # left at 0, right at a: |1 - e^{ia}| = 2 sin(a/2)
    a = 1.1
    assert mt.segment_difference_metric(t, left, an.wrap_2pi(left + a), 1.0) == pytest.approx(2 * math.sin(a / 2))
    with pytest.raises(ValueError, match="outside the recording"):
        mt.segment_difference_metric(t, left, left, 5.0)


def test_rmse_and_phase_error():
    assert mt.rmse([3.0, -4.0]) == pytest.approx(math.sqrt(12.5))
    assert mt.phase_error(np.pi - 0.1, np.pi) == pytest.approx(-0.1)
    assert mt.phase_error(-np.pi + 0.1, np.pi) == pytest.approx(0.1)


def test_stance_arc_and_overlap_for_in_and_anti_phase():
    th = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    left = mt.in_stance(th, np.pi * 1.2, np.pi * 1.8)  # 30 % of the cycle
    assert left.mean() == pytest.approx(0.3, abs=0.01)
    right_in = mt.in_stance(th, np.pi * 1.2, np.pi * 1.8)
    right_anti = mt.in_stance(an.wrap_2pi(th + np.pi), np.pi * 1.2, np.pi * 1.8)
    assert mt.stance_overlap(left, right_in) == pytest.approx(1.0)
    assert mt.stance_overlap(left, right_anti) == pytest.approx(0.0)
    wrap_arc = mt.in_stance(np.array([6.2, 0.05, 1.0]), 6.0, 0.5)
    assert list(wrap_arc) == [True, True, False]
