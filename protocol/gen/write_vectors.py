"""Write protocol/vectors/*.json from field values through the *Python* codec.

The C++ tests read these files and must reproduce every byte, so a divergence
between the generated C++ and Python codecs fails a test. Invalid vectors are
built by construction (a known fault put into a known frame); the writer
asserts that the Python side reports the intended status, so a vector can
never silently encode a Python bug as "expected".

Everything is seeded: regenerating gives identical files.
"""
from __future__ import annotations

import json
import random
import struct
import sys
from pathlib import Path
from typing import Any

import table_vectors


def _load(root: Path):
    sys.path.insert(0, str(root / "host"))
    from syncgraph.proto import framing, generated, table_blob  # noqa: PLC0415
    from syncgraph.proto.fields_json import to_fields  # noqa: PLC0415

    return generated, framing, table_blob, to_fields


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


SCALAR_RANGE = {"u8": (0, 0xFF), "u16": (0, 0xFFFF), "u32": (0, 0xFFFFFFFF), "u64": (0, 2**64 - 1),
                "i8": (-128, 127), "i16": (-32768, 32767), "i32": (-2**31, 2**31 - 1)}
# Enums that were a bare u8 field when the vectors were first written.
DRAWN_AS_REPR = {"log_level"}
TEXTS = ["", "ok", "table applied", "tick overrun at 75 ms", "héllo wörld ✓", "µs → ∞"]


class Maker:
    """Builds field values for a message class from its FIELD_TYPES."""

    def __init__(self, g, rng: random.Random) -> None:
        self.g = g
        self.rng = rng

    def value(self, cls, name: str, spelled: str, mode: str, count: int | None) -> Any:
        g, rng = self.g, self.rng
        if spelled in DRAWN_AS_REPR:
            # Drawn exactly as the u8 it replaced, so the random stream (and every
            # vector written after this field) stays byte-identical.
            members = list(g.ENUMS[spelled])
            if mode == "min":
                return members[0]
            return members[-1] if mode == "max" else members[rng.randint(0, 0xFF) % len(members)]
        if spelled in g.ENUMS:
            members = list(g.ENUMS[spelled])
            return members[0] if mode == "min" else rng.choice(members)
        if spelled in SCALAR_RANGE:
            lo, hi = SCALAR_RANGE[spelled]
            if mode == "min":
                return 0
            if mode == "max":
                return hi
            return rng.randint(lo, hi)
        if spelled == "f32":
            if mode == "min":
                return 0.0
            return _f32(rng.choice([rng.uniform(-1000, 1000), rng.uniform(-1, 1), 1e-3, -0.5, 3.1415927]))
        if spelled.startswith("bytes[") and spelled != "bytes[]":
            return bytes(rng.randrange(256) for _ in range(int(spelled[6:-1])))
        mx = self._max(cls, name)
        if spelled.startswith("bytes["):
            n = int(spelled[6:-1]) if spelled != "bytes[]" else (0 if mode == "min" else count or rng.randint(1, mx))
            if mode == "max" and spelled == "bytes[]":
                n = mx
            return bytes(rng.randrange(256) for _ in range(n))
        if spelled == "str":
            if mode == "min":
                return ""
            if mode == "max":
                return "x" * mx
            choices = [t for t in TEXTS if len(t.encode()) <= mx]
            return rng.choice(choices)
        elem = spelled[:-2]
        if mode == "min":
            n = 0
        elif mode == "max":
            n = mx
        else:
            n = count if count is not None else rng.randint(1, mx)
        if elem == "f32":
            return tuple(_f32(rng.uniform(-10, 10)) for _ in range(n))
        lo, hi = SCALAR_RANGE[elem]
        return tuple(rng.randint(lo, hi) for _ in range(n))

    def _max(self, cls, name: str) -> int:
        return self.g.FIELD_MAX[cls.NAME][name]

    def message(self, cls, mode: str, count: int | None = None):
        kw = {name: self.value(cls, name, spelled, mode, count) for name, spelled in cls.FIELD_TYPES.items()}
        return cls(**kw)


def _dump(obj: Any) -> str:
    return json.dumps(obj, indent=1, ensure_ascii=False) + "\n"


def emit(root: Path) -> dict[str, str]:
    g, framing, table_blob, to_fields = _load(root)
    rng = random.Random(20240601)
    mk = Maker(g, rng)
    out: dict[str, str] = {}

    # ------------------------------------------------------------ valid serial
    serial = []
    for cls in g.SERIAL_MESSAGES.values():
        modes = ["min", "random"] if cls.MIN_SIZE != cls.MAX_SIZE else ["random"]
        if cls.MIN_SIZE != cls.MAX_SIZE:
            modes.append("max")
        for mode in modes:
            count = None
            if cls is g.Telemetry and mode == "random":
                count = 6  # telemetry arrays are all per node: same length
            if cls is g.LearnerCandidates and mode == "random":
                count = 5
            msg = mk.message(cls, mode, count)
            seq = rng.randrange(0x10000)
            frame = framing.encode_frame(msg, seq)
            serial.append({"message": cls.NAME, "variant": mode, "seq": seq, "fields": to_fields(msg),
                           "payload": msg.encode().hex(), "frame": frame.hex()})
    out["protocol/vectors/serial.json"] = _dump({
        "about": "valid serial frames: frame = COBS(version|msg_id|seq|payload|crc32c) 00, all hex",
        "vectors": serial})

    # ------------------------------------------------------------ valid radio
    radio = []
    for cls in g.RADIO_MESSAGES.values():
        for mode in ("min", "random", "max") if cls.MIN_SIZE != cls.MAX_SIZE else ("min", "random"):
            key = bytes(rng.randrange(256) for _ in range(16))
            msg = mk.message(cls, mode)
            sender = g.COORDINATOR_ID if cls is not g.RadioReport else rng.randrange(g.MAX_MODULES)
            header = g.RadioHeader(version=g.RADIO_VERSION, kind=g.RadioKind(cls.ID),
                                   network_id=rng.randrange(0x10000), sender=sender,
                                   epoch=rng.randrange(1, 1000), counter=rng.randrange(2**32))
            frame = framing.seal(header, msg, key)
            radio.append({"message": cls.NAME, "variant": mode, "key": key.hex(), "header": to_fields(header),
                          "fields": to_fields(msg), "body": msg.encode().hex(), "frame": frame.hex()})
    out["protocol/vectors/radio.json"] = _dump({
        "about": "valid radio frames: header | body | siphash24(key, header|body) as u64 LE, all hex",
        "vectors": radio})

    out["protocol/vectors/invalid_serial.json"] = _dump(_invalid_serial(g, framing, rng))
    out["protocol/vectors/invalid_radio.json"] = _dump(_invalid_radio(g, framing, rng))
    out["protocol/vectors/invalid_payload.json"] = _dump(_invalid_payloads(g, rng))
    out["protocol/vectors/cobs_crc.json"] = _dump(_cobs_crc(framing, rng))
    out["protocol/vectors/tables.json"] = _dump(table_vectors.tables(g, table_blob, rng))
    return out


# ---------------------------------------------------------------- invalid serial
def _run_serial(g, framing, stream: bytes) -> list[str]:
    results = []
    for item in framing.FrameDecoder().feed(stream):
        results.append(item.status.name if isinstance(item, framing.FrameError) else "ok")
    return results


def _raw(framing, body: bytes) -> bytes:
    from cobs import cobs

    return cobs.encode(body) + b"\x00"


def _body(g, framing, msg_id: int, seq: int, payload: bytes, version: int | None = None) -> bytes:
    v = g.PROTOCOL_VERSION if version is None else version
    head = struct.pack("<BBH", v, msg_id, seq) + payload
    return head + struct.pack("<I", framing.crc32c(head))


def _invalid_serial(g, framing, rng) -> dict:
    good = framing.encode_frame(g.SetTick(period_us=75000), 11)
    hello = framing.encode_frame(g.Hello(protocol_version=1, fingerprint=g.FINGERPRINT), 12)
    cases: list[tuple[str, bytes, list[str]]] = []
    body = _body(g, framing, g.SetTick.ID, 3, struct.pack("<I", 20000))
    flipped = bytearray(body)
    flipped[-1] ^= 0x01
    cases.append(("bad_crc_in_crc_field", _raw(framing, bytes(flipped)), ["bad_crc"]))
    flipped = bytearray(body)
    flipped[5] ^= 0x40
    cases.append(("bad_crc_payload_bit_flip", _raw(framing, bytes(flipped)), ["bad_crc"]))
    cases.append(("truncated_body_7_bytes", _raw(framing, body[:7]), ["bad_length"]))
    cases.append(("truncated_body_keeps_crc_of_full", _raw(framing, body[:-1]), ["bad_crc"]))
    cases.append(("empty_body", b"\x01\x00", ["bad_length"]))
    big = _body(g, framing, g.Log.ID, 1, bytes(rng.randrange(1, 256) for _ in range(g.MAX_BODY - 7)))
    assert len(big) == g.MAX_BODY + 1
    cases.append(("oversize_body_max_body_plus_1", _raw(framing, big), ["bad_length"]))
    cases.append(("oversize_stream_then_resync", bytes([0x5A]) * 3000 + b"\x00" + good, ["bad_length", "ok"]))
    cases.append(("unknown_message_id", _raw(framing, _body(g, framing, 0xEE, 4, b"\x01\x02")), ["unknown_message"]))
    cases.append(("wrong_version", _raw(framing, _body(g, framing, g.SetTick.ID, 5, struct.pack("<I", 75000),
                                                       version=2)), ["bad_version"]))
    cases.append(("cobs_code_past_end", bytes([0x05, 0x11, 0x22]) + b"\x00", ["bad_frame"]))
    cases.append(("garbage_then_frame", bytes([0x07, 0x99, 0x98]) + b"\x00" + good, ["bad_frame", "ok"]))
    cases.append(("frame_cut_by_delimiter", good[:5] + b"\x00" + hello, ["bad_frame", "ok"]))
    cases.append(("idle_delimiters_ignored", b"\x00\x00" + good + b"\x00\x00" + hello, ["ok", "ok"]))
    cases.append(("payload_too_short", _raw(framing, _body(g, framing, g.SetTick.ID, 6, b"\x10\x27")), ["bad_length"]))
    cases.append(("payload_trailing_byte", _raw(framing, _body(g, framing, g.SetTick.ID, 7, struct.pack("<IB", 75000, 0))),
                  ["bad_length"]))
    cases.append(("enum_value_not_listed", _raw(framing, _body(g, framing, g.RunControl.ID, 8, b"\x09")), ["bad_field"]))
    over = struct.pack("<IQIB", 1, 2, 3, 0) + bytes([g.MAX_NODES + 1]) + bytes(2 * (g.MAX_NODES + 1)) + bytes([0, 0]) + bytes(8)
    cases.append(("array_count_above_max", _raw(framing, _body(g, framing, g.Telemetry.ID, 9, over)), ["bad_length"]))
    cases.append(("invalid_utf8_text", _raw(framing, _body(g, framing, g.Log.ID, 10, b"\x01\x02\xc3\x28")), ["bad_field"]))
    cases.append(("nack_with_unlisted_status", _raw(framing, _body(g, framing, g.Nack.ID, 13, b"\xf0\xff\xff\x00")),
                  ["bad_field"]))
    vectors = []
    for name, stream, want in cases:
        got = _run_serial(g, framing, stream)
        assert got == want, f"invalid serial vector {name}: Python decoder gives {got}, vector says {want}"
        vectors.append({"name": name, "stream": stream.hex(), "results": want})
    return {"about": "feed `stream` to a serial decoder; each completed frame gives, in order, the status in "
                     "`results` (frame checks, then message id and payload decoding)", "vectors": vectors}


# ---------------------------------------------------------------- invalid radio
def _run_radio(g, framing, frames: list[bytes], key: bytes, net: int) -> list[str]:
    from syncgraph.proto.errors import ProtocolError

    guards: dict[int, Any] = {}
    results = []
    for f in frames:
        try:
            header, _msg = framing.open_radio(f, key, net)
        except ProtocolError as exc:
            results.append(exc.status.name)
            continue
        guard = guards.setdefault(header.sender, framing.ReplayGuard())
        st = guard.check(header.epoch, header.counter)
        if st == g.Status.ok:
            guard.accept(header.epoch, header.counter)
        results.append(st.name)
    return results


def _invalid_radio(g, framing, rng) -> dict:
    key = bytes(rng.randrange(256) for _ in range(16))
    other_key = bytes(rng.randrange(256) for _ in range(16))
    net = 0x5C17

    def hdr(sender=3, epoch=7, counter=100, kind=g.RadioKind.report, version=None, network=net):
        return g.RadioHeader(version=g.RADIO_VERSION if version is None else version, kind=kind,
                             network_id=network, sender=sender, epoch=epoch, counter=counter)

    rep = g.RadioReport(tick=42, sample_us=123456, angle_left=1000, angle_right=40000, status=1)

    def frame(**kw):
        return framing.seal(hdr(**kw), rep, key)

    def raw_seal(header_bytes: bytes, body: bytes, k: bytes = key) -> bytes:
        from syncgraph.proto.siphash import siphash24

        signed = header_bytes + body
        return signed + struct.pack("<Q", siphash24(k, signed))

    ok = frame()
    cases: list[tuple[str, list[bytes], list[str]]] = []
    t = bytearray(ok)
    t[-1] ^= 0x80
    cases.append(("bad_tag_flipped_tag_bit", [bytes(t)], ["bad_tag"]))
    t = bytearray(ok)
    t[15] ^= 0x01
    cases.append(("bad_tag_flipped_body_bit", [bytes(t)], ["bad_tag"]))
    t = bytearray(ok)
    t[9] ^= 0x01  # counter byte: a forger trying to get past the replay guard
    cases.append(("bad_tag_altered_counter", [bytes(t)], ["bad_tag"]))
    cases.append(("bad_tag_other_key", [framing.seal(hdr(), rep, other_key)], ["bad_tag"]))
    cases.append(("wrong_network", [frame(network=net ^ 1)], ["wrong_network"]))
    cases.append(("wrong_version", [raw_seal(bytes([2]) + ok[1:13], ok[13:-8])], ["bad_version"]))
    cases.append(("truncated_below_header_and_tag", [ok[:20]], ["bad_length"]))
    cases.append(("truncated_body_tag_over_rest", [raw_seal(ok[:13], ok[13:-9])], ["bad_length"]))
    cases.append(("oversize_251_bytes", [raw_seal(ok[:13], bytes(g.MAX_RADIO + 1 - 21))], ["bad_length"]))
    cases.append(("unknown_kind", [raw_seal(bytes([g.RADIO_VERSION, 0x09]) + ok[2:13], ok[13:-8])], ["unknown_message"]))
    cases.append(("replayed_counter", [frame(counter=100), frame(counter=100), frame(counter=99), frame(counter=101)],
                  ["ok", "replayed", "replayed", "ok"]))
    cases.append(("replay_across_epochs", [frame(epoch=7, counter=5), frame(epoch=8, counter=0),
                                            frame(epoch=7, counter=6), frame(epoch=8, counter=1)],
                  ["ok", "ok", "replayed", "ok"]))
    cases.append(("senders_are_independent", [frame(sender=1, counter=10), frame(sender=2, counter=3),
                                               frame(sender=1, counter=4), frame(sender=2, counter=4)],
                  ["ok", "ok", "replayed", "ok"]))
    cases.append(("first_frame_of_a_sender_is_accepted", [frame(epoch=0, counter=0)], ["ok"]))
    vectors = []
    for name, frames, want in cases:
        got = _run_radio(g, framing, frames, key, net)
        assert got == want, f"invalid radio vector {name}: Python gives {got}, vector says {want}"
        vectors.append({"name": name, "frames": [f.hex() for f in frames], "results": want})
    return {"about": "open each frame with `key` and `network_id` (length, version, network, tag, kind), decode its "
                     "body, then apply a per-sender replay guard; `results` is the status of each frame in order",
            "key": key.hex(), "network_id": net, "vectors": vectors}


# ---------------------------------------------------------------- invalid payloads
def _invalid_payloads(g, rng) -> dict:
    from syncgraph.proto.errors import ProtocolError

    cases = []
    for cls in list(g.SERIAL_MESSAGES.values()) + list(g.RADIO_MESSAGES.values()):
        good = Maker(g, rng).message(cls, "random", 3).encode()
        cases.append((cls, "trailing_byte", good + b"\x00", "bad_length"))
        if good:
            cases.append((cls, "last_byte_missing", good[:-1], "bad_length"))
    # Every variable-length field with a count one above its maximum (all other fields minimal).
    import schema_model

    schema = schema_model.load(Path(g.__file__).resolve().parents[3] / "protocol" / "schema.toml")
    for m in schema.serial() + schema.radio():
        cls = g.MESSAGES_BY_NAME[m.name]
        base = Maker(g, rng).message(cls, "min").encode()
        off = 0
        for f in m.fields:
            t = f.type
            if not t.fixed and t.count + 1 <= (255 if t.prefix == "u8" else 65535):
                psz = 1 if t.prefix == "u8" else 2
                n = t.count + 1
                bad = base[:off] + n.to_bytes(psz, "little") + bytes(n * t.elem_size) + base[off + psz:]
                cases.append((cls, f"{f.name}_count_above_max", bad, "bad_length"))
            off += t.min_size
    cases.append((g.RunControl, "enum_zero", b"\x00", "bad_field"))
    cases.append((g.ModuleControl, "enum_after_short_is_length", b"\x01", "bad_length"))
    cases.append((g.ModuleControl, "enum_bad", b"\x01\x07", "bad_field"))
    cases.append((g.SimFault, "enum_bad_then_short", b"\x63\x01", "bad_field"))
    cases.append((g.Info, "firmware_version_too_long", b"\x01" + bytes(4) + b"\x19" + b"a" * 25, "bad_length"))
    cases.append((g.Log, "level_not_a_log_level", b"\x04\x00", "bad_field"))
    cases.append((g.Log, "overlong_utf8", b"\x00\x02\xc0\xaf", "bad_field"))
    cases.append((g.Log, "surrogate_utf8", b"\x00\x03\xed\xa0\x80", "bad_field"))
    cases.append((g.Log, "truncated_utf8", b"\x00\x02\xe2\x82", "bad_field"))
    cases.append((g.Log, "above_u10ffff", b"\x00\x04\xf4\x90\x80\x80", "bad_field"))
    cases.append((g.TableChunk, "count_above_1024", struct.pack("<IH", 0, 1025) + bytes(1025), "bad_length"))
    cases.append((g.RadioCommand, "count_above_64", struct.pack("<IIBBB", 1, 75000, 0, 0, 65) + bytes(130), "bad_length"))
    out = []
    for cls, name, payload, want in cases:
        try:
            cls.decode(payload)
            got = "ok"
        except ProtocolError as exc:
            got = exc.status.name
        assert got == want, f"invalid payload {cls.NAME}/{name}: Python gives {got}, vector says {want}"
        out.append({"link": cls.LINK, "id": cls.ID, "message": cls.NAME, "name": name, "payload": payload.hex(),
                    "status": want})
    return {"about": "decode `payload` as the message with this link and id: the status it must give",
            "vectors": out}


# ---------------------------------------------------------------- cobs and crc
def _cobs_crc(framing, rng) -> dict:
    from cobs import cobs

    datas = [b"", b"\x00", b"\x00\x00", b"\x01", b"\x11\x22\x00\x33", b"\x01" * 253, b"\x01" * 254, b"\x01" * 255,
             b"\x01" * 254 + b"\x00", b"\x01" * 253 + b"\x00", b"\x00" + b"\x01" * 254, b"\x01" * 508, b"\x01" * 1280]
    for n in (10, 100, 300, 700, 1280):
        datas.append(bytes(rng.choice([0, rng.randrange(1, 256)]) for _ in range(n)))
    cobs_v = [{"data": d.hex(), "encoded": cobs.encode(d).hex()} for d in datas]
    crc_v = [{"data": b"123456789".hex(), "crc": 0xE3069283, "note": "published CRC-32C check value"}]
    for d in datas[1:] + [bytes(range(256))]:
        crc_v.append({"data": d.hex(), "crc": framing.crc32c(d)})
    return {"about": "COBS encodings (PyPI cobs package) and CRC-32C values (PyPI crc32c package)",
            "cobs": cobs_v, "crc32c": crc_v}
