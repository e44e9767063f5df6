"""The host link: link loss mid-recording, and no frame lost at the maximum rate.

Small variants of the scenarios in tests/host/link_scenarios.py (host_campaign.py runs
them at full size). Pass criteria: the host reconnects within 3 s of the device being
reachable again, marks exactly one gap (RUN.json, sglog, Recording), keeps every byte
it had received (compared with what the proxy delivered), and over an uninterrupted
run at tick 5 ms counts exactly as many good telemetry frames as the device sent.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

import link_scenarios as sc  # noqa: E402
from net_rig import emulator_built  # noqa: E402

pytestmark = pytest.mark.skipif(not emulator_built(), reason="emulator not built (run `make build`)")

RECONNECT_LIMIT_S = 3.0


def _show(fig: dict) -> None:
    print({k: v for k, v in fig.items()})  # the measured figures, in the test log


def test_run_for_survives_a_cut_link_and_keeps_every_byte() -> None:
    fig = sc.proxy_cut(seconds=3.0, cut_at_s=0.8, outage_s=1.0)
    _show(fig)
    assert fig["gaps"] == 1 and fig["gap_notes"] == ["gap", "gap_end"]
    assert fig["reconnect_latency_s"] is not None and 0 <= fig["reconnect_latency_s"] < RECONNECT_LIMIT_S
    assert fig["received_everything"] and fig["connections"] >= 2
    assert fig["telemetry_received"] == fig["telemetry_delivered_and_read"] > 0
    assert fig["segments_contiguous"] and not fig["device_reset"]


def test_record_survives_a_device_reset_and_restores_its_table(tmp_path: Path) -> None:
    fig = sc.cli_record_reset(tmp_path, seconds=3.5, kill_after_s=0.8, down_s=0.7)
    _show(fig)
    assert fig["exit_code"] == 0 and fig["status"] == "complete", fig["stderr"]
    assert fig["gaps_in_json"] == 1 and fig["gaps_in_sglog"] == 1 and fig["device_reset"]
    assert fig["restore"] == "table pushed again, started"
    assert fig["reconnect_s"] is not None and fig["reconnect_s"] < RECONNECT_LIMIT_S
    assert fig["reconnect_latency_s"] is not None and fig["reconnect_latency_s"] < RECONNECT_LIMIT_S
    assert fig["samples_after_gap"] > 0 and fig["new_table_after_gap"]
    assert fig["received_everything"] and fig["segments_contiguous"]


def test_a_reappearing_pty_is_reopened(tmp_path: Path) -> None:
    fig = sc.pty_reappear(tmp_path, seconds=2.0, kill_at_s=0.6, down_s=0.4)
    _show(fig)
    assert fig["gaps"] == 1 and fig["device_reset"]
    assert fig["reconnect_s"] is not None and fig["reconnect_s"] < RECONNECT_LIMIT_S
    assert fig["reconnect_latency_s"] is not None and fig["reconnect_latency_s"] < RECONNECT_LIMIT_S
    assert fig["segments_contiguous"]


def test_lockstep_good_frames_equal_frames_sent_at_tick_5ms() -> None:
    fig = sc.count_lockstep(device_s=30.0)
    _show(fig)
    assert fig["device_telemetry_tx"] == round(30.0 * 1000 / sc.FAST_TICK_MS)
    assert fig["host_good_telemetry"] == fig["device_telemetry_tx"] == fig["recording_samples"]
    assert fig["host_frame_errors"] == 0


def test_realtime_good_frames_equal_frames_sent_at_tick_5ms() -> None:
    fig = sc.count_realtime(seconds=3.0)
    _show(fig)
    assert fig["device_telemetry_tx"] > 0.8 * 3.0 * 1000 / sc.FAST_TICK_MS  # the device really ran at 5 ms
    assert fig["host_good_telemetry"] == fig["device_telemetry_tx"]
    assert fig["host_frame_errors"] == 0
