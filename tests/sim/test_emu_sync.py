"""End to end through the real serial protocol: two subgraphs synchronise, and
six signed inter links program the left-right phase difference (paper Fig. 2)."""
from __future__ import annotations

import numpy as np
import pytest

from emu_client import EmuClient, complete_subgraph_edges, mean_phase, order_r, wrap_pi

N = 9
TICKS_20S = 267  # 20 s of device time at 75 ms
K_STRONG = 300.0  # comparator units; the calibrated plant needs ~120-190 for r > 0.9
G_INTER = 150.0


def inter_links(sign: float) -> list[tuple[int, int, float]]:
    """Six undirected links L_i <-> R_i (i = 0..5), weight sign * g / N."""
    w = sign * G_INTER / N
    edges = []
    for i in range(6):
        edges.append((2 * i, 2 * i + 1, w))
        edges.append((2 * i + 1, 2 * i, w))
    return edges


def run(edges: list[tuple[int, int, float]], seed: int = 3, bases: list[int] | None = None) -> np.ndarray:
    with EmuClient(modules=N, seed=seed) as c:
        c.hello()
        c.push_table(bases or [1000] * (2 * N), edges)
        c.start()
        c.step(TICKS_20S)
        theta = c.angles()
        assert len(theta) == TICKS_20S
        telemetry_r = np.array([(t.r_left, t.r_right) for t in c.telemetry]) / 65535.0
    # The device's own order parameters agree with ours computed from its angles.
    ours = np.stack([order_r(theta[:, 0::2]), order_r(theta[:, 1::2])], axis=1)
    assert np.allclose(ours[1:], telemetry_r[1:], atol=2e-3)  # tick 0: no angle known yet
    return theta


def test_uncoupled_legs_do_not_synchronise() -> None:
    theta = run([])
    last = theta[-27:]  # last 2 s
    assert order_r(last[:, 0::2]).mean() < 0.8
    assert order_r(last[:, 1::2]).mean() < 0.8


@pytest.mark.parametrize("seed", [3, 11])
def test_two_subgraphs_synchronise_with_strong_intra_coupling(seed: int) -> None:
    theta = run(complete_subgraph_edges(N, K_STRONG), seed)
    last = theta[-27:]
    assert order_r(last[:, 0::2]).mean() > 0.9
    assert order_r(last[:, 1::2]).mean() > 0.9


def free_running_hz(seed: int, base: int) -> np.ndarray:
    """Each leg's measured frequency with no coupling (legs at ~2 Hz move < pi per tick: unwrap is safe)."""
    theta = run([], seed, [base] * (2 * N))[40:]  # skip the start-up (3 s)
    turns = (np.unwrap(theta, axis=0)[-1] - np.unwrap(theta, axis=0)[0]) / (2 * np.pi)
    return turns / ((len(theta) - 1) * 0.075)


def side_matched_bases(seed: int) -> list[int]:
    """Bases shifting each side as a whole so that the left and right mean free-running frequencies match
    (the paper calibrates every leg to an assigned frequency; here only the two group means are aligned,
    the spread inside each group stays). The slope is measured, not assumed."""
    f0, f1 = free_running_hz(seed, 1000), free_running_hz(seed, 1100)
    slope = float(np.mean(f1 - f0)) / 100.0  # Hz per comparator count
    assert slope > 0
    left, right = f0[0::2].mean(), f0[1::2].mean()
    mid = (left + right) / 2
    shift = {0: (mid - left) / slope, 1: (mid - right) / slope}
    return [int(round(1000 + shift[node % 2])) for node in range(2 * N)]


@pytest.mark.parametrize("sign,target", [(-1.0, np.pi), (+1.0, 0.0)])
@pytest.mark.parametrize("seed", [3, 11])
def test_signed_inter_links_program_the_phase_difference(sign: float, target: float, seed: int) -> None:
    theta = run(complete_subgraph_edges(N, K_STRONG) + inter_links(sign), seed, side_matched_bases(seed))
    last = theta[-67:]  # last 5 s
    assert order_r(last[:, 0::2]).mean() > 0.9
    assert order_r(last[:, 1::2]).mean() > 0.9
    dpsi = wrap_pi(mean_phase(last[:, 0::2]) - mean_phase(last[:, 1::2]))
    # circular mean of the left-right difference, and its distance from the target
    settled = np.angle(np.exp(1j * dpsi).mean())
    assert abs(wrap_pi(np.array(settled - target))) < 0.3, f"settled at {settled:.3f} rad"
