"""Fault injection: unit deactivation (the paper's rule), cut links, reboots,
encoder faults, stalls, serial corruption, plant and radio parameters."""
from __future__ import annotations

import numpy as np

from emu_client import EmuClient, complete_subgraph_edges, order_r
from syncgraph.proto import generated as g

ACTIVE, STALE, MISSING, FAILSAFE = 1, 2, 4, 8
TICK_S = 0.075


def test_deactivated_module_runs_at_base_while_the_others_use_its_last_angles() -> None:
    # Ideal plant and radio: the deactivated legs' motion is then known exactly.
    n, F, dead = 6, 4.0, 2
    bases = [900 + 20 * i for i in range(2 * n)]
    with EmuClient("--plant", "ideal", "--radio", "ideal", "--ideal-hz", str(F), modules=n, seed=9) as c:
        c.hello()
        c.push_table(bases, complete_subgraph_edges(n, 150))
        c.start()
        c.step(80)
        c.ok(g.ModuleControl(module=dead, op=g.ModuleOp.deactivate))
        c.step(60)
        c.ok(g.ModuleControl(module=dead, op=g.ModuleOp.reactivate))
        c.step(20)
        theta, cmp, flags = c.angles(), c.comparators(), c.flags()
        times = np.array([t.time_us for t in c.telemetry]) * 1e-6
    nodes = [2 * dead, 2 * dead + 1]
    others = [i for i in range(2 * n) if i not in nodes]
    off = np.flatnonzero((flags[:, nodes[0]] & ACTIVE) == 0)
    assert len(off) >= 55, "the module is reported inactive while deactivated"
    first, last = off[0], off[-1]
    # The coordinator keeps using its last angles: frozen in telemetry, and its comparators are the bases.
    assert np.all(theta[first:last + 1, nodes] == theta[first - 1, nodes])
    assert np.all(cmp[first:last + 1, nodes] == np.array(bases)[nodes])
    # The others keep going: they move and stay coupled among themselves.
    moved = np.abs(np.diff(np.unwrap(theta[first:last + 1, others], axis=0), axis=0)).sum(axis=0)
    assert np.all(moved > 2 * np.pi)
    # Its legs kept turning at their base comparators: the first angle after reactivation is where
    # 2 pi F base / TOP predicts from its last report. Between the reactivation (right after tick `last`)
    # and the first fresh command, sg::Module either keeps the bases or waits at 0 for a fresh command;
    # both are predicted exactly, anything else (legs stopped or coupled while deactivated) is far off.
    back = last + 1 + int(np.argmax((flags[last + 1:, nodes[0]] & (ACTIVE | STALE)) == ACTIVE))
    omega = 2 * np.pi * F * np.array(bases)[nodes] / g.TOP
    deactivated_for = times[last] - times[first - 1]
    rejoining = times[back] - times[last]
    errors = []
    for moving_while_rejoining in (0.0, 1.0):
        predicted = theta[first - 1, nodes] + omega * (deactivated_for + moving_while_rejoining * rejoining)
        errors.append(np.abs((theta[back, nodes] - predicted + np.pi) % (2 * np.pi) - np.pi).max())
    assert min(errors) < 2e-3, f"deactivated legs off their base speed by {errors} rad"
    assert deactivated_for > 4.0


def test_cut_link_makes_a_module_missing_and_restore_brings_it_back() -> None:
    with EmuClient(modules=4, seed=2) as c:
        c.hello()
        c.push_table([1000] * 8, complete_subgraph_edges(4, 150))
        c.start()
        c.step(20)
        c.ok(g.SimFault(fault=g.Fault.cut_link, target=1, value=0))
        c.step(30)
        c.ok(g.SimFault(fault=g.Fault.restore_link, target=1, value=0))
        c.step(40)
        flags = c.flags()
    assert np.all(flags[15:20, 2] & MISSING == 0)
    assert np.all(flags[40:50, 2] & MISSING)  # silent for more than missing_ticks
    assert np.all(flags[40:50, 0] & MISSING == 0)  # the others are fine
    assert np.all(flags[-5:, 2] & (MISSING | STALE) == 0)


def test_faults_with_bad_targets_or_values_are_refused_and_change_nothing() -> None:
    with EmuClient(modules=2) as c:
        c.hello()
        for msg in (g.SimFault(fault=g.Fault.cut_link, target=2, value=0),
                    g.SimFault(fault=g.Fault.reboot_module, target=9, value=0),
                    g.SimFault(fault=g.Fault.encoder_off, target=4, value=0),
                    g.SimPlant(param=g.PlantParam.speed_scale, node=7, value=1.0),
                    g.SimPlant(param=g.PlantParam.load_torque, node=0, value=-1.0),
                    g.SimPlant(param=g.PlantParam.floor_contact, node=0, value=0.5),
                    g.SimRadio(loss=1.5, burst_len=1, latency_us=0, jitter_us=0, duplicate=0, reorder=0),
                    g.SimRadio(loss=0.1, burst_len=0.5, latency_us=0, jitter_us=0, duplicate=0, reorder=0)):
            reply = c.request(msg)
            assert isinstance(reply, g.Nack), msg
            assert reply.status in (g.Status.bad_module, g.Status.bad_field), reply
        c.ok(g.SimRadio(loss=0.05, burst_len=3, latency_us=2000, jitter_us=500, duplicate=0.01, reorder=0.01))
        c.ok(g.SimPlant(param=g.PlantParam.encoder_noise_rad, node=255, value=0.01))


def test_encoder_stuck_freezes_one_leg_and_speed_scale_zero_stops_one() -> None:
    with EmuClient(modules=3, seed=4) as c:
        c.hello()
        c.push_table([1000] * 6, [])
        c.start()
        c.step(20)
        c.ok(g.SimFault(fault=g.Fault.encoder_stuck, target=1, value=0))  # node R0
        c.ok(g.SimPlant(param=g.PlantParam.speed_scale, node=4, value=0.0))  # node L2
        c.step(30)
        c.ok(g.SimFault(fault=g.Fault.encoder_ok, target=1, value=0))
        c.step(10)
        theta = c.angles()
    window = theta[25:50]
    assert np.all(window[:, 1] == window[0, 1])  # stuck encoder
    assert np.all(window[:, 4] == window[0, 4])  # stopped leg
    assert np.all(np.abs(np.diff(window[:, 0])) > 0)  # its neighbour turns
    assert np.all(np.abs(np.diff(theta[-5:, 1])) > 0)  # repaired


def test_reboot_module_and_stall_coordinator() -> None:
    with EmuClient(modules=3, seed=6) as c:
        c.hello()
        c.push_table([1000] * 6, complete_subgraph_edges(3, 150))
        c.start()
        c.step(20)
        c.ok(g.SimFault(fault=g.Fault.reboot_module, target=0, value=0))
        c.step(60)
        after_reboot = c.flags()[-10:]
        before = len(c.telemetry)
        c.ok(g.SimFault(fault=g.Fault.stall_coordinator, target=0, value=1_500_000))
        c.step(40)  # 3 s of device time; the coordinator is frozen for 1.5 s of it
        stalled_frames = len(c.telemetry) - before
        times = np.array([t.time_us for t in c.telemetry[before - 1:]])
    # The rebooted module is back in the loop (re-armed by the coordinator, reporting again).
    assert np.all(after_reboot[:, 0] & (MISSING | STALE) == 0), after_reboot[:, 0]
    # No telemetry while stalled: 20 ticks' worth missing, and a gap of about 1.5 s.
    assert 18 <= 40 - stalled_frames <= 21
    assert np.diff(times).max() >= 1_500_000


def test_corrupt_serial_damages_the_next_bytes_only() -> None:
    with EmuClient(modules=2, seed=1) as c:
        c.hello()
        c.push_table([1000] * 4, [])
        c.start()
        c.ok(g.SimFault(fault=g.Fault.corrupt_serial, target=0, value=200))
        c.step(30)
        errors = len(c.frame_errors)
        good = len(c.telemetry)
        assert c.hello().role == g.Role.emulator
    assert errors > 0
    assert good < 30 and good > 15  # ~200 bytes of telemetry lost, the rest intact


def test_realistic_plant_with_floor_and_backbone_still_synchronises() -> None:
    with EmuClient("--floor", "--backbone", "0.0005", modules=5, seed=8) as c:
        c.hello()
        c.push_table([1100] * 10, complete_subgraph_edges(5, 300))
        c.start()
        c.step(200)
        theta = c.angles()[-27:]
    assert order_r(theta[:, 0::2]).mean() > 0.9
    assert order_r(theta[:, 1::2]).mean() > 0.9


def failsafe_ticks(*args: str, rearm_ms: int = 0) -> tuple[int, np.ndarray]:
    with EmuClient(*args, modules=5, seed=8) as c:
        c.hello()
        c.push_table([1100] * 10, complete_subgraph_edges(5, 300))
        if rearm_ms:
            c.ok(g.RearmPolicy(max_failsafe_ms=rearm_ms))
        c.start()
        c.step(300)
        flags = c.flags()
    return int((flags & FAILSAFE).any(axis=1).sum()), flags


def test_bursty_loss_trips_module_failsafes_that_independent_loss_does_not() -> None:
    # The same mean loss: only bursts silence a module for the 3.5 ticks that trip its fail-safe.
    independent, _ = failsafe_ticks("--loss", "0.05")
    bursty, flags = failsafe_ticks("--loss", "0.05", "--burst", "4")
    assert independent == 0
    assert bursty > 0
    # Without a re-arm policy a module whose fail-safe tripped waits for the host's arm: every
    # leg that ever showed the fail-safe still shows it at the end.
    tripped = (flags & FAILSAFE).any(axis=0)
    assert tripped.any() and np.all((flags[-1] & FAILSAFE)[tripped])
    # A host in a room this lossy forgives short fail-safes: the coordinator re-arms them, and
    # not all end stopped.
    bursty, flags = failsafe_ticks("--loss", "0.05", "--burst", "4", rearm_ms=2000)
    assert bursty > 0
    assert not np.all(flags[-1] & FAILSAFE)
