"""The device session against the real core (the emulator), and against a fake only where
the real core cannot be made to misbehave in the way under test."""

from __future__ import annotations

import numpy as np
import pytest

from emulator_marks import needs_emulator
from fake_device import FakeDevice
from syncgraph.errors import DeviceError, DeviceLost, DeviceTimeout, HandshakeError
from syncgraph.proto import generated as g
from syncgraph.proto.framing import FrameDecoder
from syncgraph.session.device import Device
from syncgraph.topology import build_family
from syncgraph.topology.calibration import Curve
from syncgraph.topology.model import Topology


class FrameTap:
    """A frame sink that keeps every frame the host sent."""

    def __init__(self) -> None:
        self.sent = bytearray()

    def frame(self, direction: int, t_ns: int, raw: bytes) -> None:
        if direction == 1:
            self.sent += raw


# ---------------------------------------------------------------- on the real core
@needs_emulator
def test_handshake_reads_info_and_detects_lockstep(emu_dev: Device) -> None:
    assert emu_dev.info.fingerprint == g.FINGERPRINT
    assert emu_dev.is_emulator and emu_dev.lockstep
    d = emu_dev.describe()
    assert d["role"] == "emulator" and d["fingerprint"] == f"0x{g.FINGERPRINT:08X}"


@needs_emulator
def test_realtime_emulator_is_not_lockstep(emulator) -> None:  # noqa: ANN001
    assert not emulator(2, "clock=realtime").lockstep


@needs_emulator
def test_push_transfers_in_chunks_commits_and_verifies(emulator) -> None:  # noqa: ANN001
    dev = emulator(16)
    t = build_family("complete", modules=16, k=100.0)
    assert len(t.to_blob()) > 2 * g.MAX_CHUNK  # really chunked
    tap = FrameTap()
    dev.set_sink(tap)
    seen = []
    h = dev.push(t, progress=lambda done, total: seen.append((done, total)))
    dev.set_sink(None)
    assert h == t.table_hash()
    assert dev.read_table() == (h, t.to_blob())
    blob = t.to_blob()
    assert seen[-1] == (len(blob), len(blob)) and len(seen) >= 3
    chunks = [f.message for f in FrameDecoder().feed(bytes(tap.sent)) if isinstance(f.message, g.TableChunk)]
    assert all(len(c.data) <= g.MAX_CHUNK for c in chunks) and b"".join(c.data for c in chunks) == blob


@needs_emulator
def test_run_for_returns_device_time_in_ticks(emu_dev: Device) -> None:
    emu_dev.push(build_family("complete", modules=4, k=400.0, tick_ms=50))
    emu_dev.start()
    rec = emu_dev.run_for(3.0)
    assert len(rec) == round(3.0 / 0.05)
    assert np.all(np.diff(rec.tick) == 1)
    assert np.allclose(np.diff(rec.time_s), 0.05)
    assert rec.angles.shape == (len(rec), 8) and rec.angles.min() >= 0 and rec.angles.max() < 2 * np.pi
    assert rec.r_left[-1] > 0.95  # strong all-to-all coupling synchronises the ideal plant


@needs_emulator
def test_deactivated_module_shows_in_flags(emulator) -> None:  # noqa: ANN001
    dev = emulator(3)
    dev.push(build_family("complete", modules=3, k=10.0))
    dev.start()
    dev.deactivate(1)
    rec = dev.run_for(1.0).slice(5)  # a few ticks for the module to take the order
    assert not rec.active[:, 2:4].any() and rec.active[:, [0, 1, 4, 5]].all()
    dev.reactivate(1)
    assert dev.run_for(1.0).slice(5).active.all()
    with pytest.raises(DeviceError, match="bad_module"):
        dev.deactivate(7)


@needs_emulator
def test_estop_latches_until_arm(emulator) -> None:  # noqa: ANN001
    dev = emulator(2)
    dev.push(build_family("complete", modules=2, k=10.0))
    dev.estop()
    with pytest.raises(DeviceError, match="estop_latched"):
        dev.start()
    dev.arm()
    dev.start()


@needs_emulator
def test_calibration_round_trip_on_device(emu_dev: Device) -> None:
    assert emu_dev.calib_get(3) is None
    emu_dev.calib_set(3, Curve(-1.5, 0.003, 1e-7, 400, 2000))
    back = emu_dev.calib_get(3)
    assert back is not None and back.cmp_min == 400 and back.c1 == pytest.approx(0.003, rel=1e-6)


@needs_emulator
def test_stats_by_name(emu_dev: Device) -> None:
    s = emu_dev.stats()
    assert set(s) >= {m.name for m in g.Stat}
    assert s["serial_frames_rx"] >= 1


# ---------------------------------------------------------------- what only a fake can do
def test_fingerprint_mismatch_names_both_sides() -> None:
    # A peer built from another schema: the real core always carries this schema's fingerprint.
    other = g.FINGERPRINT ^ 0x1234
    with pytest.raises(HandshakeError) as ei:
        Device(FakeDevice(fingerprint=other), timeout_s=0.3)
    msg = str(ei.value)
    assert f"0x{g.FINGERPRINT:08X}" in msg and f"0x{other:08X}" in msg
    assert f"host speaks protocol {g.PROTOCOL_VERSION}" in msg and f"device speaks protocol {g.PROTOCOL_VERSION}" in msg


def test_version_mismatch_names_both_versions() -> None:
    # Another protocol version likewise exists only in a fake.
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
    hellos = [f for f in FrameDecoder().feed(bytes(s.written)) if isinstance(f.message, g.Hello)]
    assert len(hellos) == 3 and len({f.seq for f in hellos}) == 3


def test_rejected_push_names_status_and_reason_and_aborts(fake_dev: Device, fake: FakeDevice) -> None:
    # The host refuses every table the real core would refuse, so only a fake with a rule of its
    # own (bases above 1900) can show how the session reports a refused commit.
    good = build_family("complete", modules=3, k=50.0)
    fake_dev.push(good)
    bad = Topology(3, (1950,) + (1000,) * 5, good.edges)
    with pytest.raises(DeviceError) as ei:
        fake_dev.push(bad)
    e = ei.value
    assert e.status == "table_bad_comparator" and e.reason == "fake limit 1900" and e.detail == 0
    assert "table_commit" in str(e) and "table_bad_comparator" in str(e) and "fake limit 1900" in str(e)
    assert isinstance(fake.requests[-1], g.TableAbort)
    assert fake.hash == good.table_hash()  # the old table stays


def test_device_lost_keeps_what_arrived(fake_dev: Device, fake: FakeDevice) -> None:
    # The port vanishing at an exact tick, mid-run, is what the fake is for.
    fake_dev.push(build_family("complete", modules=2, k=10.0))
    fake_dev.start()
    fake.vanish_after_ticks = fake.tick + 30
    with pytest.raises(DeviceLost, match="device lost") as ei:
        fake_dev.run_for(10.0, step_s=0.75)
    rec = ei.value.recording  # type: ignore[attr-defined]
    assert len(rec) == 30


def test_unsupported_request_is_a_clear_error(fake_dev: Device) -> None:
    # Every request of the schema is served by the real core; the fake serves only a few.
    with pytest.raises(DeviceError, match="device rejected learner_status: unsupported"):
        fake_dev.learner_status()
