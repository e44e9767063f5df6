"""The closed-form airtime model: per-frame figures, frames per tick, capacity search, its CLI."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from syncgraph import airtime
from syncgraph.cli.app import cli
from syncgraph.proto import generated as g

R = g.PhyRate


def test_frame_airtime_follows_the_802_11_rules() -> None:
    assert airtime.ESPNOW_OVERHEAD_BYTES == 43
    assert airtime.frame_airtime_us(R.dsss_1m, 34) == 192 + 8 * 77
    assert airtime.frame_airtime_us(R.dsss_5m5, 34) == 192 + math.ceil(8 * 77 / 5.5)
    assert airtime.frame_airtime_us(R.dsss_11m, 250) == 192 + math.ceil(8 * 293 / 11)
    assert airtime.frame_airtime_us(R.ofdm_6m, 34) == 20 + 4 * math.ceil((22 + 8 * 77) / 24) + 6
    assert airtime.frame_airtime_us(R.ofdm_54m, 250) == 20 + 4 * math.ceil((22 + 8 * 293) / 216) + 6
    with pytest.raises(ValueError, match="payload of 251 bytes"):
        airtime.frame_airtime_us(R.dsss_1m, 251)


def test_rates_and_contention() -> None:
    assert airtime.phy_from_mbps(5.5) is R.dsss_5m5
    assert airtime.phy_from_mbps(24) is R.ofdm_24m
    with pytest.raises(ValueError, match="no PHY rate of 3 Mbit/s"):
        airtime.phy_from_mbps(3)
    assert [airtime.rate_mbps(r) for r in airtime.all_rates()] == [1, 2, 5.5, 11, 6, 9, 12, 18, 24, 36, 48, 54]
    assert airtime.contention(R.dsss_2m) == airtime.Contention(slot_us=20, difs_us=50, cw_min=31)
    assert airtime.contention(R.ofdm_12m) == airtime.Contention(slot_us=9, difs_us=28, cw_min=15)


def test_frame_sizes_are_those_of_sealed_frames() -> None:
    header_and_tag = g.RADIO_HEADER_SIZE + g.RADIO_TAG_SIZE
    assert airtime.report_frame_bytes() == header_and_tag + g.RadioReport.SIZE
    assert airtime.phase_frame_bytes() == header_and_tag + g.RadioPhase.SIZE == 50  # SPEC: 50 bytes on air
    # distributed mode's traffic is sized by its own phase reports
    d = airtime.distributed(9, 75_000, R.dsss_1m)
    assert d.airtime_us("across") == 9 * airtime.frame_airtime_us(R.dsss_1m, airtime.phase_frame_bytes())
    assert airtime.command_frame_bytes(2) - airtime.command_frame_bytes(1) == 2
    assert airtime.command_frame_bytes(g.RADIO_CMP_PER_FRAME) <= g.MAX_RADIO
    with pytest.raises(ValueError):
        airtime.command_frame_bytes(0)


def test_centralized_and_distributed_frames_per_tick() -> None:
    small = airtime.centralized(9, 75_000, R.dsss_1m)
    assert small.frames_per_tick("down") == 2  # 18 comparators in one frame, two copies
    assert small.frames_per_tick("up") == 9
    big = airtime.centralized(40, 75_000, R.dsss_1m, reports_per_tick=5, command_copies=3)
    assert big.frames_per_tick("down") == 2 * 3  # 80 comparators: a full frame and a rest
    assert big.frames_per_tick("up") == 200
    d = airtime.distributed(9, 20_000, R.ofdm_6m, frames_per_module_tick=2, payload_bytes=100)
    assert d.frames_per_tick("across") == 18
    assert d.frames_per_tick("down") == 1
    assert d.airtime_us("across") == 18 * airtime.frame_airtime_us(R.ofdm_6m, 100)
    assert d.utilisation == pytest.approx(d.airtime_us() / 20_000)
    assert d.occupancy > d.utilisation
    with pytest.raises(ValueError, match="modules must be at least 1"):
        airtime.centralized(0, 75_000, R.dsss_1m)


def test_largest_sustained_is_the_last_collective_within_the_limits() -> None:
    c = airtime.largest_sustained("centralized", 20_000, R.dsss_1m)
    assert c.limited_by == "airtime"
    assert airtime.centralized(c.modules, 20_000, R.dsss_1m).occupancy <= airtime.DEFAULT_OCCUPANCY_LIMIT
    assert airtime.centralized(c.modules + 1, 20_000, R.dsss_1m).occupancy > airtime.DEFAULT_OCCUPANCY_LIMIT
    capped = airtime.largest_sustained("distributed", 75_000, R.ofdm_54m)
    assert capped.modules == g.MAX_MODULES and capped.air_modules > g.MAX_MODULES
    assert capped.limited_by == "MAX_MODULES"
    # At high OFDM rates DIFS and backoff cost more than the frames themselves.
    assert airtime.largest_sustained("distributed", 10_000, R.ofdm_54m).limited_by == "contention"
    strict = airtime.largest_sustained("distributed", 10_000, R.ofdm_54m, loss_limit=0.02)
    assert strict.limited_by == "collisions" and strict.loss <= 0.02
    with pytest.raises(ValueError, match="unknown mode"):
        airtime.largest_sustained("gossip", 10_000, R.ofdm_54m)


def test_collision_loss_models() -> None:
    assert airtime.burst_delivered(R.dsss_1m, 1) == 1.0
    assert airtime.burst_delivered(R.dsss_1m, 2) == pytest.approx(31 / 32)
    assert airtime.burst_delivered(R.ofdm_6m, 2) == pytest.approx(15 / 16)
    light = airtime.spread_loss(R.dsss_1m, 1e-5, 808)
    heavy = airtime.spread_loss(R.dsss_1m, 1e-3, 808)
    assert 0 < light < heavy < 1


def test_cli_prints_the_table_and_json() -> None:
    r = CliRunner().invoke(cli, ["airtime", "--phy-mbps", "1", "--tick-ms", "20"], catch_exceptions=False)
    assert r.exit_code == 0
    assert "| centralized | 1 Mbit/s DSSS | 808 us | 6 (airtime) |" in r.output
    j = CliRunner().invoke(cli, ["airtime", "--phy-mbps", "54", "--json"], catch_exceptions=False)
    rows = json.loads(j.output)
    assert {(x["mode"], x["tick_us"]) for x in rows} == {(m, t) for m in ("centralized", "distributed")
                                                         for t in (75_000, 20_000, 10_000)}
    assert all(x["rate"] == "ofdm_54m" for x in rows)
    bad = CliRunner().invoke(cli, ["airtime", "--phy-mbps", "3"])
    assert bad.exit_code == 2
    assert "no PHY rate of 3 Mbit/s" in bad.output
