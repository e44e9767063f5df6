"""The device session against a fake device that speaks the real protocol."""

from __future__ import annotations

import numpy as np
import pytest

from fake_device import FakeDevice
from syncgraph.errors import DeviceError, DeviceLost, DeviceTimeout, HandshakeError
from syncgraph.proto import generated as g
from syncgraph.session.device import Device
from syncgraph.topology import build_family
from syncgraph.topology.model import Topology


def test_handshake_reads_info_and_detects_lockstep(fake_dev: Device) -> None:
    assert fake_dev.info.fingerprint == g.FINGERPRINT
    assert fake_dev.is_emulator and fake_dev.lockstep
    d = fake_dev.describe()
    assert d["role"] == "emulator" and d["fingerprint"] == f"0x{g.FINGERPRINT:08X}"


def test_realtime_emulator_is_not_lockstep() -> None:
    dev = Device(FakeDevice(lockstep=False), timeout_s=0.3)
    assert not dev.lockstep


def test_fingerprint_mismatch_names_both_sides() -> None:
    other = g.FINGERPRINT ^ 0x1234
    with pytest.raises(HandshakeError) as ei:
        Device(FakeDevice(fingerprint=other), timeout_s=0.3)
    msg = str(ei.value)
    assert f"0x{g.FINGERPRINT:08X}" in msg and f"0x{other:08X}" in msg
    assert f"host speaks protocol {g.PROTOCOL_VERSION}" in msg and f"device speaks protocol {g.PROTOCOL_VERSION}" in msg


def test_version_mismatch_names_both_versions() -> None:
    with pytest.raises(HandshakeError) as ei:
        Device(FakeDevice(version=g.PROTOCOL_VERSION + 1), timeout_s=0.2, retries=0)
    msg = str(ei.value)
    assert f"device speaks protocol {g.PROTOCOL_VERSION + 1}" in msg
    assert f"host speaks protocol {g.PROTOCOL_VERSION}" in msg and f"0x{g.FINGERPRINT:08X}" in msg


class Silent(FakeDevice):
    """Swallows everything: a port with nothing behind it."""

    def write(self, data: bytes) -> int:
        self.written += data
        return len(data)


def test_silent_device_times_out_after_retries() -> None:
    s = Silent()
    with pytest.raises(DeviceTimeout, match="no answer to the handshake.*3 attempts"):
        Device(s, timeout_s=0.1, retries=2)
    from syncgraph.proto.framing import FrameDecoder

    hellos = [f for f in FrameDecoder().feed(bytes(s.written)) if isinstance(f.message, g.Hello)]
    assert len(hellos) == 3 and len({f.seq for f in hellos}) == 3


def test_push_transfers_commits_and_verifies(fake_dev: Device, fake: FakeDevice) -> None:
    t = build_family("complete", modules=16, k=100.0)
    assert len(t.to_blob()) > 2 * g.MAX_CHUNK  # really chunked
    seen = []
    h = fake_dev.push(t, progress=lambda done, total: seen.append((done, total)))
    assert h == t.table_hash() == fake.hash
    assert fake.blob == t.to_blob()
    assert seen[-1] == (len(fake.blob), len(fake.blob)) and len(seen) >= 3
    chunks = [m for m in fake.requests if isinstance(m, g.TableChunk)]
    assert all(len(c.data) <= g.MAX_CHUNK for c in chunks) and b"".join(c.data for c in chunks) == fake.blob


def test_rejected_push_names_status_and_reason_and_aborts(fake_dev: Device, fake: FakeDevice) -> None:
    good = build_family("complete", modules=3, k=50.0)
    fake_dev.push(good)
    bad = Topology(3, (1950,) + (1000,) * 5, good.edges)  # valid for the host, the fake refuses > 1900
    with pytest.raises(DeviceError) as ei:
        fake_dev.push(bad)
    e = ei.value
    assert e.status == "table_bad_comparator" and e.reason == "fake limit 1900" and e.detail == 0
    assert "table_commit" in str(e) and "table_bad_comparator" in str(e) and "fake limit 1900" in str(e)
    assert isinstance(fake.requests[-1], g.TableAbort)
    assert fake.hash == good.table_hash()  # the old table stays


def test_run_for_returns_device_time_in_ticks(fake_dev: Device) -> None:
    fake_dev.push(build_family("complete", modules=4, k=400.0, tick_ms=50))
    fake_dev.start()
    rec = fake_dev.run_for(3.0)
    assert len(rec) == round(3.0 / 0.05)
    assert np.all(np.diff(rec.tick) == 1)
    assert np.allclose(np.diff(rec.time_s), 0.05)
    assert rec.angles.shape == (len(rec), 8) and rec.angles.min() >= 0 and rec.angles.max() < 2 * np.pi
    assert rec.r_left[-1] > 0.95  # strong all-to-all coupling synchronises the ideal plant


def test_deactivated_module_shows_in_flags(fake_dev: Device) -> None:
    fake_dev.push(build_family("complete", modules=3, k=10.0))
    fake_dev.start()
    fake_dev.deactivate(1)
    rec = fake_dev.run_for(1.0)
    assert not rec.active[:, 2:4].any() and rec.active[:, [0, 1, 4, 5]].all()
    fake_dev.reactivate(1)
    assert fake_dev.run_for(0.3).active.all()
    with pytest.raises(DeviceError, match="bad_module"):
        fake_dev.deactivate(7)


def test_estop_latches_until_arm(fake_dev: Device) -> None:
    fake_dev.push(build_family("complete", modules=2, k=10.0))
    fake_dev.estop()
    with pytest.raises(DeviceError, match="estop_latched: arm first"):
        fake_dev.start()
    fake_dev.arm()
    fake_dev.start()


def test_device_lost_keeps_what_arrived(fake_dev: Device, fake: FakeDevice) -> None:
    fake_dev.push(build_family("complete", modules=2, k=10.0))
    fake_dev.start()
    fake.vanish_after_ticks = fake.tick + 30
    with pytest.raises(DeviceLost, match="device lost") as ei:
        fake_dev.run_for(10.0, step_s=0.75)
    rec = ei.value.recording  # type: ignore[attr-defined]
    assert len(rec) == 30


def test_calibration_round_trip_on_device(fake_dev: Device) -> None:
    from syncgraph.topology.calibration import Curve

    assert fake_dev.calib_get(3) is None
    c = Curve(-1.5, 0.003, 1e-7, 400, 2000)
    fake_dev.calib_set(3, c)
    back = fake_dev.calib_get(3)
    assert back is not None and back.cmp_min == 400 and back.c1 == pytest.approx(0.003, rel=1e-6)


def test_stats_by_name(fake_dev: Device) -> None:
    s = fake_dev.stats()
    assert "serial_frames_rx" in s and s["serial_frames_rx"] >= 1


def test_unsupported_request_is_a_clear_error(fake_dev: Device) -> None:
    with pytest.raises(DeviceError, match="device rejected learner_status: unsupported"):
        fake_dev.learner_status()
