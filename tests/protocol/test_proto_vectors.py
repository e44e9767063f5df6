"""The Python codec against protocol/vectors (which the C++ tests also read).

Valid vectors were written by this codec, so these tests pin the bytes: a
change to the codec or the schema that alters a frame fails here until the
vectors are regenerated (and then in C++ if the two codecs disagree).
"""
from __future__ import annotations

import pytest
from cobs import cobs
from proto_helpers import load

from syncgraph.proto import framing
from syncgraph.proto import generated as g
from syncgraph.proto.errors import ProtocolError
from syncgraph.proto.fields_json import from_fields, to_fields
from syncgraph.proto.siphash import siphash24

SERIAL = load("serial.json")["vectors"]
RADIO = load("radio.json")["vectors"]


def _id(v: dict) -> str:
    return f"{v['message']}-{v['variant']}"


def test_every_message_has_a_vector():
    assert {v["message"] for v in SERIAL} == {c.NAME for c in g.SERIAL_MESSAGES.values()}
    assert {v["message"] for v in RADIO} == {c.NAME for c in g.RADIO_MESSAGES.values()}


@pytest.mark.parametrize("v", SERIAL, ids=_id)
def test_serial_vector(v):
    cls = g.MESSAGES_BY_NAME[v["message"]]
    msg = from_fields(cls, v["fields"])
    assert msg.encode().hex() == v["payload"]
    assert framing.encode_frame(msg, v["seq"]).hex() == v["frame"]
    (frame,) = framing.FrameDecoder().feed(bytes.fromhex(v["frame"]))
    assert isinstance(frame, framing.Frame), frame
    assert (frame.msg_id, frame.seq) == (cls.ID, v["seq"])
    assert frame.message == msg
    assert to_fields(frame.message) == v["fields"]


@pytest.mark.parametrize("v", RADIO, ids=_id)
def test_radio_vector(v):
    cls = g.MESSAGES_BY_NAME[v["message"]]
    key = bytes.fromhex(v["key"])
    header = from_fields(g.RadioHeader, v["header"])
    msg = from_fields(cls, v["fields"])
    assert msg.encode().hex() == v["body"]
    assert framing.seal(header, msg, key).hex() == v["frame"]
    h, m = framing.open_radio(bytes.fromhex(v["frame"]), key, header.network_id)
    assert h == header and m == msg


@pytest.mark.parametrize("v", load("invalid_serial.json")["vectors"], ids=lambda v: v["name"])
def test_invalid_serial(v):
    stream = bytes.fromhex(v["stream"])
    whole = [r.status.name if isinstance(r, framing.FrameError) else "ok" for r in framing.FrameDecoder().feed(stream)]
    assert whole == v["results"]
    # Same answer when the stream arrives one byte at a time.
    dec = framing.FrameDecoder()
    bytewise = []
    for i in range(len(stream)):
        for r in dec.feed(stream[i:i + 1]):
            bytewise.append(r.status.name if isinstance(r, framing.FrameError) else "ok")
    assert bytewise == v["results"]


def test_invalid_radio():
    doc = load("invalid_radio.json")
    key = bytes.fromhex(doc["key"])
    for v in doc["vectors"]:
        guards: dict[int, framing.ReplayGuard] = {}
        got = []
        for f in v["frames"]:
            try:
                h, _ = framing.open_radio(bytes.fromhex(f), key, doc["network_id"])
            except ProtocolError as exc:
                got.append(exc.status.name)
                continue
            guard = guards.setdefault(h.sender, framing.ReplayGuard())
            st = guard.check(h.epoch, h.counter)
            if st == g.Status.ok:
                guard.accept(h.epoch, h.counter)
            got.append(st.name)
        assert got == v["results"], v["name"]


@pytest.mark.parametrize("v", load("invalid_payload.json")["vectors"], ids=lambda v: f"{v['message']}-{v['name']}")
def test_invalid_payload(v):
    table = g.SERIAL_MESSAGES if v["link"] == "serial" else g.RADIO_MESSAGES
    with pytest.raises(ProtocolError) as err:
        table[v["id"]].decode(bytes.fromhex(v["payload"]))
    assert err.value.status.name == v["status"]
    assert v["message"] in str(err.value)  # the error names the message


def test_cobs_and_crc_vectors():
    doc = load("cobs_crc.json")
    for v in doc["cobs"]:
        assert cobs.decode(bytes.fromhex(v["encoded"])) == bytes.fromhex(v["data"])
    for v in doc["crc32c"]:
        assert framing.crc32c(bytes.fromhex(v["data"])) == v["crc"]


def test_siphash_reference_vectors():
    doc = load("siphash_reference.json")
    key = bytes.fromhex(doc["key"])
    assert len(doc["outputs"]) == 64
    for n, want in enumerate(doc["outputs"]):
        assert siphash24(key, bytes(range(n))) == int(want, 16), n
