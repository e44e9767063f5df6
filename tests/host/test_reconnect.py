"""Reconnect after a lost link, with fake devices: the gap is recorded, nothing received is dropped."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fake_device import FakeDevice

from syncgraph.errors import DeviceLost, LinkError, SchemaMismatchError
from syncgraph.proto import generated as g
from syncgraph.recording.replay import replay
from syncgraph.recording.sglog import NOTE, SglogWriter, read_sglog
from syncgraph.session.device import Device
from syncgraph.topology.build import build_family

TOPO = build_family("complete", modules=2, k=100, tick_ms=20)


def _restore(dev: Device) -> str:
    if dev.active_table_hash() != TOPO.table_hash():
        dev.push(TOPO)
        dev.start()
        return "table pushed again, started"
    return ""


def _session(first: FakeDevice, later: list, **kw) -> Device:  # noqa: ANN003
    def reopen() -> FakeDevice:
        item = later.pop(0) if later else LinkError("nothing there")
        if isinstance(item, Exception):
            raise item
        return item

    dev = Device(first, url="fake://", timeout_s=0.3, retries=0, reopen=reopen, **kw)
    dev.push(TOPO)
    dev.start()
    return dev


def test_a_reset_device_is_reconnected_restored_and_the_gap_recorded(tmp_path: Path) -> None:
    first = FakeDevice()
    first.vanish_after_ticks = 30
    second = FakeDevice()
    log = tmp_path / "run.sglog"
    with SglogWriter(log, {"modules": 2}) as sink:
        dev = _session(first, [LinkError("not yet"), LinkError("not yet"), second], reconnect_s=5.0)
        dev.set_sink(sink)
        dev.restore = _restore
        rec = dev.run_for(2.0, step_s=0.2, keep_earlier=True)
    assert len(rec.gaps) == 1
    gap = rec.gaps[0]
    assert gap["attempts"] == 3 and gap["resumed_unix_s"] is not None
    assert gap["restore"] == "table pushed again, started"
    assert gap["device_reset"] and gap["first_tick"] == 0
    ticks = list(rec.device_tick)
    before = ticks[:gap["after_sample"]]
    assert before == list(range(before[0], 30)), "every tick received before the loss is kept"
    assert ticks[gap["after_sample"]:][:3] == [0, 1, 2]
    assert np.all(np.diff(rec.tick) > 0) and np.all(np.diff(rec.time_s) > 0), "the time axis goes on"
    # The frame log holds the gap note at the same place, and replay finds it.
    _, frames = read_sglog(log)
    notes = [f.note() for f in frames if f.direction == NOTE]
    assert [n["type"] for n in notes] == ["gap", "gap_end"]
    _, rec2, counts = replay(log)
    assert counts["gaps"] == 1 and rec2.gaps[0]["after_sample"] == gap["after_sample"]
    assert rec2.gaps[0]["restore"] == gap["restore"] and rec2.gaps[0]["device_reset"]
    assert list(rec2.device_tick) == ticks and np.array_equal(rec2.tick, rec.tick)


def test_a_device_that_never_comes_back_ends_the_run_with_what_arrived() -> None:
    first = FakeDevice()
    first.vanish_after_ticks = 10
    dev = _session(first, [], reconnect_s=0.3)
    with pytest.raises(DeviceLost, match="not back within 0.3 s") as ei:
        dev.run_for(1.0, step_s=0.1)
    rec = ei.value.recording  # type: ignore[attr-defined]
    assert list(rec.tick) == list(range(int(rec.tick[0]), 10))
    assert len(rec.gaps) == 1 and rec.gaps[0]["resumed_unix_s"] is None


def test_without_reopen_a_loss_ends_the_run_as_before() -> None:
    first = FakeDevice()
    first.vanish_after_ticks = 5
    dev = Device(first, url="fake://", timeout_s=0.3, retries=0)
    dev.push(TOPO)
    with pytest.raises(DeviceLost):
        dev.run_for(1.0, step_s=0.1)


def test_a_different_device_answering_after_the_loss_is_refused() -> None:
    first = FakeDevice()
    first.vanish_after_ticks = 5
    dev = _session(first, [FakeDevice(fingerprint=g.FINGERPRINT ^ 1)], reconnect_s=2.0)
    with pytest.raises(SchemaMismatchError):
        dev.run_for(1.0, step_s=0.1)


def test_link_counters_pair_host_and_device_counts(fake_dev: Device) -> None:
    fake_dev.push(TOPO)
    c0 = fake_dev.link_counters()
    fake_dev.run_for(1.0)
    c1 = fake_dev.link_counters()
    # The fake counts ticks as telemetry_tx; the host counted every telemetry frame before the reply.
    assert c1["host_telemetry_rx"] - c0["host_telemetry_rx"] == 50
    assert c1["device_telemetry_tx"] - c0["device_telemetry_tx"] == 50


class Freezing(FakeDevice):
    """Answers until frozen, then swallows everything while the port stays open (a hung link)."""

    frozen = False

    def write(self, data: bytes) -> int:
        if self.frozen:
            return len(data)
        return super().write(data)


def test_a_frozen_realtime_link_is_probed_and_reconnected() -> None:
    first = Freezing(lockstep=False)
    dev = Device(first, url="fake://", timeout_s=0.3, retries=0, reopen=lambda: FakeDevice(lockstep=False),
                 reconnect_s=2.0)
    assert not dev.lockstep
    dev.stall_s = 0.2
    first.frozen = True
    rec = dev.run_for(1.2)
    assert len(rec.gaps) == 1 and "get_stats" in rec.gaps[0]["reason"]
    assert dev.conn.port is not first
