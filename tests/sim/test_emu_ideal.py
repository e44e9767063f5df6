"""--plant ideal --radio ideal is exactly the discrete Kuramoto map with a
zero-order hold; checked against an independent numpy implementation."""
from __future__ import annotations

import math

import numpy as np

from emu_client import EmuClient

TOP = 2000
COUNTS = 65536


def wire_counts(theta: np.ndarray) -> np.ndarray:
    """The u16 wire angle of an angle in [0, 2 pi), computed as the module does: float32 angle,
    float32 turns, rounded to the nearest count."""
    two_pi_f = np.float32(6.28318530717959)
    turns = np.float32(theta) * (np.float32(1.0) / two_pi_f)
    return np.floor(turns * np.float32(COUNTS) + np.float32(0.5)).astype(np.int64) % COUNTS


def reference_map(bases: np.ndarray, w: np.ndarray, ideal_hz: float, tick_s: float, ticks: int) -> np.ndarray:
    """The discrete Kuramoto map with a zero-order hold, from all legs at angle 0:
    theta[n+1] = theta[n] + 2 pi F cmp[n] / TOP * T,
    cmp[n]_i = clamp(round(base_i + sum_j w[j, i] sin(q_j - q_i))) with q the u16 wire angle."""
    theta = np.zeros(len(bases))
    out = []
    for _ in range(ticks):
        out.append(theta.copy())
        q = wire_counts(theta) * (2 * np.pi / COUNTS)
        coupling = (w * np.sin(q[:, None] - q[None, :])).sum(axis=0)  # w[j, i] * sin(q_j - q_i)
        cmp = np.clip(np.floor(bases + coupling + 0.5), 0, TOP)
        theta = (theta + 2 * np.pi * ideal_hz * cmp / TOP * tick_s) % (2 * np.pi)
    return np.array(out)


def test_ideal_mode_matches_the_discrete_map_over_200_ticks() -> None:
    modules, ticks, ideal_hz, tick_us = 5, 200, 4.0, 75000
    nodes = 2 * modules
    rng = np.random.default_rng(20240607)
    bases = rng.integers(800, 1200, size=nodes)
    w = np.zeros((nodes, nodes))
    edges = []
    for j in range(nodes):
        for i in range(nodes):
            if i != j and rng.random() < 0.6:
                weight = float(np.float32(rng.uniform(-60, 60)))
                w[j, i] = weight
                edges.append((j, i, weight))
    with EmuClient("--plant", "ideal", "--radio", "ideal", "--ideal-hz", str(ideal_hz), "--initial-angles", "zero",
                   modules=modules, seed=5) as c:
        c.hello()
        c.push_table([int(b) for b in bases], edges, tick_period_us=tick_us)
        c.start()
        # Tick 0 swaps the committed table in (no module heard under it yet) and the start burst arms the
        # modules, so the legs are first driven by tick 1's comparators: tick 1 is where the map starts.
        c.step(ticks + 1)
        measured = c.angles()[1:]
        flags = c.flags()[1:]
        times = np.array([t.time_us for t in c.telemetry])[1:]
    assert measured.shape == (ticks, nodes)
    assert np.all(np.diff(times) == tick_us)
    assert not np.any(flags & 0b1110), "ideal radio: from tick 1 every angle is fresh, nobody missing"
    assert np.all(measured[0] == 0.0), "legs must still be at their power-on angle 0 at tick 1"
    ref = reference_map(bases, w, ideal_hz, tick_us * 1e-6, ticks)
    # The wire angles the device sent against the reference's true angles (quantisation <= 4.8e-5 rad).
    err = np.abs((measured - ref + np.pi) % (2 * np.pi) - np.pi)
    assert err.max() < 1e-3, f"max error {err.max():.2e} rad at tick {np.unravel_index(err.argmax(), err.shape)}"
    # The legs really moved and really interacted: the comparison is not between two trivial states.
    travelled = np.abs(np.diff(np.unwrap(measured, axis=0), axis=0)).sum(axis=0)
    assert np.all(travelled > 10 * math.pi)
    uncoupled = reference_map(bases, np.zeros_like(w), ideal_hz, tick_us * 1e-6, ticks)
    assert np.abs((measured - uncoupled + np.pi) % (2 * np.pi) - np.pi).max() > 0.5
