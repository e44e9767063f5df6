"""A minimal client written from protocol/SPEC.md alone, without importing
syncgraph: its own COBS, its own CRC-32C, its own field layouts. It must read
the golden frames the real codec wrote, so SPEC.md is complete enough for a
stranger (and any disagreement between SPEC.md and the codec fails here).
"""
from __future__ import annotations

import json
import re
import struct
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SPEC = (ROOT / "protocol" / "SPEC.md").read_text(encoding="utf-8")
VECTORS = ROOT / "protocol" / "vectors"

# Message ids and kinds as a stranger would copy them from the tables in SPEC.md.
TELEMETRY, INFO, NACK, ACK = 0x40, 0x02, 0x04, 0x03


def crc32c(data: bytes) -> int:
    """SPEC 2.1: reflected 0x82F63B78, init and final xor 0xFFFFFFFF (bitwise, slow, obvious)."""
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF


def unstuff(enc: bytes) -> bytes:
    """SPEC 2.1 COBS: code n+1 then n bytes; a zero follows codes below 0xFF except at the end."""
    out = bytearray()
    i = 0
    while i < len(enc):
        code = enc[i]
        if code == 0 or i + code > len(enc):
            raise ValueError("bad COBS")
        out += enc[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(enc):
            out.append(0)
    return bytes(out)


def read_frame(frame: bytes) -> tuple[int, int, bytes]:
    """SPEC 2.1/2.2: returns (msg_id, seq, payload) of one frame ending in 0x00."""
    assert frame[-1] == 0 and 0 not in frame[:-1]
    body = unstuff(frame[:-1])
    assert 8 <= len(body) <= 1280
    assert struct.unpack("<I", body[-4:])[0] == crc32c(body[:-4]), "CRC"
    assert body[0] == 1, "version"
    return body[1], body[2] | body[3] << 8, body[4:-4]


class Reader:
    def __init__(self, data: bytes) -> None:
        self.d, self.o = data, 0

    def take(self, fmt: str):
        v = struct.unpack_from("<" + fmt, self.d, self.o)
        self.o += struct.calcsize("<" + fmt)
        return v if len(v) > 1 else v[0]

    def counted(self, elem: str, prefix: str = "B"):
        n = self.take(prefix)
        return tuple(self.take(f"{n}{elem}")) if n and elem != "s" else self.take(f"{n}{elem}") if n else ()

    def text(self) -> str:
        n = self.take("B")
        s = self.d[self.o:self.o + n].decode("utf-8")
        self.o += n
        return s

    def done(self) -> None:
        assert self.o == len(self.d), "trailing bytes"


def decode_telemetry(p: bytes) -> dict:
    r = Reader(p)
    t = {"tick": r.take("I"), "time_us": r.take("Q"), "table_hash": r.take("I"), "state": r.take("B")}
    t["angle"] = list(r.counted("H"))
    t["cmp"] = list(r.counted("H"))
    t["node_flags"] = list(r.counted("B"))
    t["r_left"], t["psi_left"], t["r_right"], t["psi_right"] = r.take("HHHH")
    r.done()
    return t


def decode_info(p: bytes, roles: dict[int, str]) -> dict:
    r = Reader(p)
    i = {"protocol_version": r.take("B"), "fingerprint": r.take("I"), "firmware_version": r.text(),
         "role": roles[r.take("B")], "modules": r.take("B"), "max_nodes": r.take("H"), "max_edges": r.take("H"),
         "top": r.take("H"), "tick_min_us": r.take("I"), "tick_max_us": r.take("I"),
         "tick_period_us": r.take("I"), "max_body": r.take("H"), "device_id": r.take("I")}
    r.done()
    return i


def decode_nack(p: bytes, statuses: dict[int, str]) -> dict:
    r = Reader(p)
    n = {"status": statuses[r.take("B")], "detail": r.take("H"), "reason": r.text()}
    r.done()
    return n


def enum_table(name: str) -> dict[int, str]:
    """Reads an enum's value -> name table out of SPEC.md."""
    section = SPEC.split(f"#### `{name}` (u8)", 1)[1].split("\n\n", 2)[1]
    return {int(v): n for v, n in re.findall(r"^\| (\d+) \| `(\w+)` \|", section, re.M)}


def _vectors(name: str) -> list[dict]:
    return [v for v in json.loads((VECTORS / "serial.json").read_text(encoding="utf-8"))["vectors"]
            if v["message"] == name]


def test_reads_telemetry_frames():
    vs = _vectors("telemetry")
    assert vs
    for v in vs:
        msg_id, seq, payload = read_frame(bytes.fromhex(v["frame"]))
        assert (msg_id, seq) == (TELEMETRY, v["seq"])
        assert decode_telemetry(payload) == v["fields"]


def test_reads_info_frames():
    roles = enum_table("role")
    assert set(roles.values()) == {"coordinator", "module", "emulator"}
    for v in _vectors("info"):
        msg_id, seq, payload = read_frame(bytes.fromhex(v["frame"]))
        assert msg_id == INFO and seq == v["seq"]
        assert decode_info(payload, roles) == v["fields"]


def test_reads_nack_frames():
    statuses = enum_table("status")
    assert statuses[0] == "ok" and statuses[2] == "bad_crc"
    for v in _vectors("nack"):
        msg_id, _, payload = read_frame(bytes.fromhex(v["frame"]))
        assert msg_id == NACK
        assert decode_nack(payload, statuses) == v["fields"]


def test_spec_worked_examples_are_right():
    ack = bytes.fromhex(re.search(r"frame on the wire:\n\n    ([0-9a-f ]+)\n", SPEC).group(1))
    assert read_frame(ack) == (ACK, 1, b"")
    assert crc32c(b"123456789") == 0xE3069283
    radio = bytes.fromhex(re.search(r"network 0x1234, epoch 3, counter 17:\n\n    ([0-9a-f ]+)\n", SPEC).group(1))
    version, kind, net, sender, epoch, counter = struct.unpack_from("<BBHBII", radio)
    assert (version, kind, net, sender, epoch, counter) == (1, 4, 0x1234, 254, 3, 17)
    assert struct.unpack_from("<IB", radio, 13) == (100, 1) and len(radio) == 13 + 5 + 8


def test_fingerprint_rule_of_spec_gives_the_stated_fingerprint():
    """SPEC 2.4, applied by hand to schema.toml, must give the fingerprint SPEC.md states."""
    import tomllib

    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k != "meaning"}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v

    raw = tomllib.loads((ROOT / "protocol" / "schema.toml").read_text(encoding="utf-8"))
    canonical = json.dumps(strip(raw), sort_keys=True, separators=(",", ":"), ensure_ascii=True).encode("ascii")
    stated = int(re.search(r"Schema fingerprint: \*\*0x([0-9A-F]{8})\*\*", SPEC).group(1), 16)
    assert crc32c(canonical) == stated
