"""The closed-form airtime model (host/syncgraph/airtime.py) against the emulator's airtime model.

Tolerances: the busy fraction within 10 % of the model's utilisation; delivered fractions within
0.04 (spread traffic) and 0.06 (synchronized bursts, averaged over three seeds) of the model's.
Airtime per frame and frames per tick must match exactly.
"""
from __future__ import annotations

import statistics

import pytest

from emu_airtime import measure
from emu_client import EmuClient
from syncgraph import airtime
from syncgraph.proto import generated as g


def test_coordinator_frames_and_their_airtime_are_the_models() -> None:
    # Collective sizes where every module keeps being heard: no control frames besides the commands.
    for modules, tick_ms, mbps in ((9, 75, 1), (6, 20, 1), (16, 20, 11)):
        m = measure("centralized", modules, tick_ms, mbps)
        rate = airtime.phy_from_mbps(mbps)
        assert m.coordinator_frames_per_tick == m.model_coordinator_frames_per_tick == 2.0
        assert m.coordinator_airtime_per_frame_us == airtime.frame_airtime_us(
            rate, airtime.command_frame_bytes(2 * modules))


@pytest.mark.parametrize("modules,tick_ms,mbps", [(9, 75, 1), (28, 75, 1), (16, 20, 11), (32, 10, 54),
                                                   (64, 20, 24)])
def test_spread_traffic_busy_fraction_and_loss_follow_the_model(modules: int, tick_ms: float, mbps: float) -> None:
    m = measure("distributed", modules, tick_ms, mbps)
    assert m.utilisation == pytest.approx(m.model_utilisation, rel=0.10)
    assert m.uplink_delivered == pytest.approx(m.model_spread_delivered, abs=0.04)


@pytest.mark.parametrize("modules,tick_ms,mbps", [(9, 75, 1), (28, 75, 1), (16, 20, 11)])
def test_synchronized_reports_collide_as_a_burst(modules: int, tick_ms: float, mbps: float) -> None:
    # The emulator powers every module on at once and each reports once per tick from power-on:
    # the reports are ready together, and each survives only if no other drew its backoff slot.
    runs = [measure("centralized", modules, tick_ms, mbps, seed=s) for s in (1, 2, 3)]
    delivered = statistics.mean(r.uplink_delivered for r in runs)
    assert delivered == pytest.approx(runs[0].model_burst_delivered, abs=0.06)
    assert delivered < runs[0].model_spread_delivered - 0.1  # far from what spread traffic would lose


def test_without_phy_rate_the_air_counters_stay_zero() -> None:
    with EmuClient("--loss", "0", modules=3, seed=1) as c:
        c.hello()
        c.step(10)
        counters = c.request(g.GetStats()).counters
    for stat in (g.Stat.radio_air_tx_us, g.Stat.radio_air_collisions, g.Stat.radio_air_deferrals,
                 g.Stat.radio_air_busy_ppm):
        assert counters[stat] == 0
    assert counters[g.Stat.radio_tx] > 0
