"""Hypothesis properties of the Python codec, framing and radio sealing."""
from __future__ import annotations

import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from proto_helpers import messages

from syncgraph.proto import framing
from syncgraph.proto import generated as g
from syncgraph.proto.errors import ProtocolError
from syncgraph.proto.telemetry import decode_telemetry_batch

ALL = list(g.SERIAL_MESSAGES.values()) + list(g.RADIO_MESSAGES.values())
FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("cls", ALL, ids=lambda c: c.NAME)
@FAST
@given(data=st.data())
def test_round_trip(cls, data):
    msg = data.draw(messages(cls))
    payload = msg.encode()
    assert cls.MIN_SIZE <= len(payload) <= cls.MAX_SIZE
    assert cls.decode(payload) == msg
    if payload:
        with pytest.raises(ProtocolError):
            cls.decode(payload[:-1])
    with pytest.raises(ProtocolError):
        cls.decode(payload + b"\x00")


@pytest.mark.parametrize("cls", list(g.SERIAL_MESSAGES.values()), ids=lambda c: c.NAME)
@FAST
@given(data=st.data(), seq=st.integers(0, 0xFFFF))
def test_serial_frame_round_trip(cls, data, seq):
    msg = data.draw(messages(cls))
    frame = framing.encode_frame(msg, seq)
    assert frame.endswith(b"\x00") and b"\x00" not in frame[:-1]
    (f,) = framing.FrameDecoder().feed(frame)
    assert isinstance(f, framing.Frame) and f.seq == seq and f.message == msg


@pytest.mark.parametrize("cls", list(g.RADIO_MESSAGES.values()), ids=lambda c: c.NAME)
@FAST
@given(data=st.data(), key=st.binary(min_size=16, max_size=16), net=st.integers(0, 0xFFFF),
       epoch=st.integers(0, 2**32 - 1), counter=st.integers(0, 2**32 - 1))
def test_radio_round_trip(cls, data, key, net, epoch, counter):
    msg = data.draw(messages(cls))
    header = g.RadioHeader(version=g.RADIO_VERSION, kind=g.RadioKind(cls.ID), network_id=net, sender=7,
                           epoch=epoch, counter=counter)
    frame = framing.seal(header, msg, key)
    assert len(frame) <= g.MAX_RADIO
    assert framing.open_radio(frame, key, net) == (header, msg)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=3000))
def test_random_bytes_never_pass_as_frames(data):
    for item in framing.FrameDecoder().feed(data + b"\x00"):
        assert isinstance(item, framing.FrameError)


@settings(max_examples=300, deadline=None)
@given(st.binary(min_size=0, max_size=g.MAX_RADIO + 2), st.booleans())
def test_random_radio_frames_never_open(data, fix_header):
    if fix_header and len(data) > 4:
        data = bytes([g.RADIO_VERSION, data[1], 0x34, 0x12]) + data[4:]
    with pytest.raises(ProtocolError):
        framing.open_radio(data, bytes(range(16)), 0x1234)


@pytest.mark.parametrize("cls", ALL, ids=lambda c: c.NAME)
@settings(max_examples=80, deadline=None)
@given(payload=st.binary(max_size=80))
def test_random_payloads_decode_exactly_or_raise(cls, payload):
    try:
        msg = cls.decode(payload)
    except ProtocolError as exc:
        assert exc.status in (g.Status.bad_length, g.Status.bad_field)
        return
    assert msg.encode() == payload  # decoding is exact, so it inverts encoding


def test_encode_rejects_bad_values_naming_the_field():
    with pytest.raises(ProtocolError, match=r"set_tick\.period_us") as err:
        g.SetTick(period_us=-1).encode()
    assert err.value.status == g.Status.bad_field
    with pytest.raises(ProtocolError, match=r"telemetry\.angle") as err:
        g.Telemetry(angle=[0] * (g.MAX_NODES + 1)).encode()
    assert err.value.status == g.Status.bad_length
    with pytest.raises(ProtocolError, match=r"run_control\.op"):
        g.RunControl(op=99)
    with pytest.raises(ProtocolError, match=r"provision\.key"):
        g.Provision(key=b"short").encode()


def test_telemetry_batch_equals_one_by_one():
    rng = random.Random(7)
    payloads, msgs = [], []
    for i in range(300):
        n = rng.choice([0, 1, 4, 128])
        m = g.Telemetry(tick=i, time_us=rng.randrange(2**64), table_hash=rng.randrange(2**32), state=rng.randrange(256),
                        angle=[rng.randrange(65536) for _ in range(n)], cmp=[rng.randrange(2001) for _ in range(n)],
                        node_flags=[rng.randrange(16) for _ in range(n)], r_left=rng.randrange(65536),
                        psi_left=rng.randrange(65536), r_right=rng.randrange(65536), psi_right=rng.randrange(65536))
        msgs.append(m)
        payloads.append(m.encode())
    b = decode_telemetry_batch(payloads)
    assert len(b) == len(msgs)
    for i, m in enumerate(msgs):
        n = len(m.angle)
        assert b.nodes[i] == n
        assert (b.tick[i], b.time_us[i], b.table_hash[i], b.state[i]) == (m.tick, m.time_us, m.table_hash, m.state)
        assert tuple(b.angle[i, :n]) == m.angle and tuple(b.cmp[i, :n]) == m.cmp
        assert tuple(b.node_flags[i, :n]) == m.node_flags
        assert (b.r_left[i], b.psi_left[i], b.r_right[i], b.psi_right[i]) == (m.r_left, m.psi_left, m.r_right, m.psi_right)
        assert not b.angle[i, n:].any()


def test_telemetry_batch_names_the_bad_payload():
    good = g.Telemetry(angle=[1, 2], cmp=[3, 4], node_flags=[0, 0]).encode()
    uneven = g.Telemetry(angle=[1, 2, 3], cmp=[3], node_flags=[0]).encode()  # 28 + 5*... by accident of counts
    with pytest.raises(ProtocolError, match="telemetry payload 1"):
        decode_telemetry_batch([good, good[:-1]])
    with pytest.raises(ProtocolError, match="telemetry payload 2"):
        decode_telemetry_batch([good, good, uneven])
