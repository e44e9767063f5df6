"""End to end through the real serial protocol: distributed mode on the emulator.

The collective synchronises with every module computing its own legs (the
coordinator relays telemetry from the phase reports it hears), and keeps
running through a coordinator that is killed; in centralized mode the same
kill stops every leg (fail-safe)."""
from __future__ import annotations

import numpy as np

from emu_client import EmuClient, complete_subgraph_edges, order_r
from syncgraph.proto import generated as g

N = 9
K_STRONG = 300.0
TICKS_S = 1 / 0.075


def ticks(seconds: float) -> int:
    return int(round(seconds * TICKS_S))


def synced_r(c: EmuClient, last_ticks: int) -> tuple[float, float]:
    theta = c.angles()[-last_ticks:]
    return float(order_r(theta[:, 0::2]).mean()), float(order_r(theta[:, 1::2]).mean())


def start(c: EmuClient, mode: g.RunOp | None) -> int:
    c.hello()
    h = c.push_table([1000] * (2 * N), complete_subgraph_edges(N, K_STRONG))
    if mode is not None:
        c.ok(g.RunControl(op=mode))  # chosen while stopped: the start enters it
    c.start()
    return h


def test_distributed_collective_synchronises_and_the_gateway_relays_its_telemetry() -> None:
    with EmuClient(modules=N, seed=3) as c:
        start(c, g.RunOp.distributed)
        c.step(ticks(20))
        r_left, r_right = synced_r(c, ticks(2))
        cmp = c.comparators()[-ticks(2):]
        flags = c.flags()[-1]
        state = c.telemetry[-1].state
        stats = c.request(g.GetStats())
    assert state & g.StateFlag.distributed and state & g.StateFlag.running
    assert r_left > 0.9 and r_right > 0.9
    # The comparators the modules applied, relayed: the law moves them off the bases.
    assert (cmp > 0).all() and (cmp != 1000).any()
    assert not (flags & (g.NodeFlag.missing | g.NodeFlag.out_of_date | g.NodeFlag.failsafe)).any()
    assert stats.counters[g.Stat.tables_applied] >= 1


def test_the_emulator_option_starts_in_distributed_mode() -> None:
    with EmuClient("--mode", "distributed", modules=N, seed=5) as c:
        start(c, None)
        c.step(ticks(15))
        r_left, r_right = synced_r(c, ticks(2))
        cmp = c.comparators()[-1]
    assert r_left > 0.9 and r_right > 0.9
    assert (cmp > 0).all()


def run_kill(mode: g.RunOp | None) -> tuple[float, np.ndarray]:
    """Sync, kill the coordinator for 5 s, let it come back, push and start again;
    returns r over the last 0.5 s and the node flags of the last telemetry."""
    with EmuClient(modules=N, seed=3) as c:
        start(c, mode)
        c.step(ticks(15))
        c.ok(g.SimFault(fault=g.Fault.kill_coordinator, target=0, value=5_000_000))
        c.step(ticks(5.5))
        before = len(c.telemetry)
        # The coordinator came back from cold: no table, stopped. The host pushes and starts again.
        start(c, mode)
        c.step(ticks(1))
        # Ticks before the table was pushed again report no node.
        after = [t for t in c.telemetry[before:] if len(t.angle) == 2 * N]
        last_flags = np.array(after[-1].node_flags)
        theta = np.array([t.angle for t in after[-ticks(0.5):]], dtype=np.float64) * (2 * np.pi / g.ANGLE_COUNTS)
    r = min(order_r(theta[:, 0::2]).mean(), order_r(theta[:, 1::2]).mean())
    return float(r), last_flags


def test_killing_the_coordinator_stops_only_the_centralized_collective() -> None:
    r_dist, flags_dist = run_kill(g.RunOp.distributed)
    _, flags_central = run_kill(None)
    # Distributed: nobody fell into the fail-safe while the gateway was gone, and the
    # collective is still locked when it is back.
    assert not (flags_dist & (g.NodeFlag.failsafe | g.NodeFlag.missing)).any()
    assert r_dist > 0.9
    # Centralized: every module stopped (fail-safe) while the coordinator was gone, and
    # stays stopped until the host arms (heard again: not missing).
    assert (flags_central & g.NodeFlag.failsafe).all()
    assert not (flags_central & g.NodeFlag.missing).any()


def test_distributed_runs_are_reproducible_for_a_seed() -> None:
    def one() -> list[tuple]:
        with EmuClient(modules=N, seed=7) as c:
            start(c, g.RunOp.distributed)
            c.step(ticks(6))
            return [(t.tick, t.time_us, tuple(t.angle), tuple(t.cmp), tuple(t.node_flags)) for t in c.telemetry]
    a, b = one(), one()
    assert len(a) >= ticks(6) - 1
    assert a == b
