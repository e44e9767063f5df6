"""Load protocol/schema.toml into a checked model that every emitter shares.

The model is deliberately small: scalar, enum, fixed-bytes, counted-array,
counted-bytes and string fields. Everything an emitter needs (wire sizes,
count-prefix widths, names in each language) is computed here once, so the
C++ and Python codecs cannot disagree about a layout.
"""
from __future__ import annotations

import json
import keyword
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

SCALARS: dict[str, tuple[int, str, str]] = {
    # name: (bytes, C++ type, struct code)
    "u8": (1, "uint8_t", "B"),
    "u16": (2, "uint16_t", "H"),
    "u32": (4, "uint32_t", "I"),
    "u64": (8, "uint64_t", "Q"),
    "i8": (1, "int8_t", "b"),
    "i16": (2, "int16_t", "h"),
    "i32": (4, "int32_t", "i"),
    "f32": (4, "float", "f"),
}

SERIAL_HEADER_SIZE = 4  # version, msg_id, seq
CRC_SIZE = 4
RADIO_TAG_SIZE = 8

CPP_KEYWORDS = set(
    """alignas alignof and and_eq asm auto bitand bitor bool break case catch char char16_t char32_t class compl
    const constexpr const_cast continue decltype default delete do double dynamic_cast else enum explicit export
    extern false float for friend goto if inline int long mutable namespace new noexcept not not_eq nullptr
    operator or or_eq private protected public register reinterpret_cast return short signed sizeof static
    static_assert static_cast struct switch template this thread_local throw true try typedef typeid typename
    union unsigned using virtual void volatile wchar_t while xor xor_eq""".split()
)


class SchemaError(Exception):
    """The schema breaks one of its own rules; the message names the culprit."""


def pascal(snake: str) -> str:
    return "".join(part.capitalize() for part in snake.split("_"))


def k_name(upper: str) -> str:
    """MAX_NODES -> kMaxNodes."""
    return "k" + "".join(part.capitalize() for part in upper.lower().split("_"))


def scalar_range(name: str) -> tuple[int, int]:
    size = SCALARS[name][0]
    if name.startswith("u"):
        return 0, (1 << (8 * size)) - 1
    return -(1 << (8 * size - 1)), (1 << (8 * size - 1)) - 1


@dataclass
class EnumValue:
    name: str
    value: int
    meaning: str


@dataclass
class Enum:
    name: str  # schema name, e.g. run_op
    repr: str
    meaning: str
    values: list[EnumValue]

    @property
    def type_name(self) -> str:
        return pascal(self.name)


@dataclass
class FlagBit:
    name: str
    bit: int
    meaning: str


@dataclass
class Flags:
    name: str
    meaning: str
    bits: list[FlagBit]

    @property
    def type_name(self) -> str:
        return pascal(self.name) + "Flag"


@dataclass
class FieldType:
    """kind is one of scalar, enum, fixed_bytes, array, var_bytes, str."""

    kind: str
    scalar: str = ""  # element / storage scalar
    enum: Enum | None = None
    count: int = 0  # fixed_bytes length or max elements
    spelled: str = ""  # as written in the schema

    @property
    def prefix(self) -> str:
        """Count-prefix scalar of variable-length fields."""
        if self.kind == "str":
            return "u8"
        return "u8" if self.count < 256 else "u16"

    @property
    def elem_size(self) -> int:
        return SCALARS[self.scalar][0]

    @property
    def fixed(self) -> bool:
        return self.kind in ("scalar", "enum", "fixed_bytes")

    @property
    def min_size(self) -> int:
        if self.kind in ("scalar", "enum"):
            return self.elem_size
        if self.kind == "fixed_bytes":
            return self.count
        return SCALARS[self.prefix][0]

    @property
    def max_size(self) -> int:
        if self.kind in ("scalar", "enum", "fixed_bytes"):
            return self.min_size
        return SCALARS[self.prefix][0] + self.count * self.elem_size


@dataclass
class Field:
    name: str
    type: FieldType
    meaning: str
    unit: str = ""


@dataclass
class Message:
    name: str
    id: int
    link: str  # serial | radio | blob | header
    kind: str
    meaning: str
    fields: list[Field]
    reply: str = ""
    idempotent: bool = False  # a serial request that only reads (or sets what it carries), safe to resend after a lost reply

    @property
    def type_name(self) -> str:
        return pascal(self.name)

    @property
    def min_size(self) -> int:
        return sum(f.type.min_size for f in self.fields)

    @property
    def max_size(self) -> int:
        return sum(f.type.max_size for f in self.fields)

    @property
    def fixed(self) -> bool:
        return all(f.type.fixed for f in self.fields)

    @property
    def min_body(self) -> int:
        """Serial body bytes (header, payload, crc) with every variable field empty: the
        overhead a sender subtracts from max_body to know how much data fits."""
        return SERIAL_HEADER_SIZE + self.min_size + CRC_SIZE


@dataclass
class Schema:
    raw: dict
    protocol: dict
    constants: list[tuple[str, int, str]]
    enums: dict[str, Enum]
    flags: dict[str, Flags]
    messages: list[Message]  # serial then radio, schema order
    radio_header: Message
    table_header: Message
    table_edge: Message
    blob_meaning: str
    fingerprint: int = 0
    canonical: bytes = b""
    structs: list[Message] = field(default_factory=list)  # every encodable struct

    def serial(self) -> list[Message]:
        return [m for m in self.messages if m.link == "serial"]

    def radio(self) -> list[Message]:
        return [m for m in self.messages if m.link == "radio"]

    def idempotent_requests(self) -> list[Message]:
        return [m for m in self.serial() if m.idempotent]

    @property
    def stat_count(self) -> int:
        """Counters a device keeps: the stat enum runs 0..n-1 (checked at load)."""
        return len(self.enums["stat"].values)

    def message(self, name: str) -> Message:
        for m in self.messages:
            if m.name == name:
                return m
        raise KeyError(name)

    @property
    def max_radio_body(self) -> int:
        return self.protocol["max_radio"] - self.radio_header.max_size - RADIO_TAG_SIZE

    @property
    def max_serial_payload(self) -> int:
        return self.protocol["max_body"] - SERIAL_HEADER_SIZE - CRC_SIZE


# ---------------------------------------------------------------- fingerprint
def _crc32c(data: bytes) -> int:
    # Bitwise on purpose: the generator must not depend on the runtime it checks.
    crc = 0xFFFFFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def strip_meaning(value):
    if isinstance(value, dict):
        return {k: strip_meaning(v) for k, v in value.items() if k != "meaning"}
    if isinstance(value, list):
        return [strip_meaning(v) for v in value]
    return value


def canonical_json(raw: dict) -> bytes:
    """Sorted keys, no whitespace, ASCII: the bytes the fingerprint hashes."""
    return json.dumps(strip_meaning(raw), sort_keys=True, separators=(",", ":"), ensure_ascii=True).encode("ascii")


def fingerprint_of(raw: dict) -> int:
    return _crc32c(canonical_json(raw))


# ---------------------------------------------------------------- loading
_IDENT = re.compile(r"^[a-z][a-z0-9_]*$")


def _check_ident(name: str, where: str) -> None:
    if not _IDENT.match(name):
        raise SchemaError(f"{where}: name {name!r} must be snake_case ([a-z][a-z0-9_]*)")
    if keyword.iskeyword(name) or name in CPP_KEYWORDS:
        raise SchemaError(f"{where}: name {name!r} is a Python or C++ keyword")


def _parse_type(spec: dict, enums: dict[str, Enum], where: str) -> FieldType:
    t = spec.get("type")
    if not isinstance(t, str):
        raise SchemaError(f"{where}: missing type")
    if t in SCALARS:
        return FieldType("scalar", scalar=t, spelled=t)
    if t in enums:
        return FieldType("enum", scalar=enums[t].repr, enum=enums[t], spelled=t)
    m = re.fullmatch(r"bytes\[(\d+)\]", t)
    if m:
        n = int(m.group(1))
        if n < 1:
            raise SchemaError(f"{where}: bytes[N] needs N >= 1")
        return FieldType("fixed_bytes", scalar="u8", count=n, spelled=t)
    if t in ("bytes[]", "str") or (t.endswith("[]") and t[:-2] in SCALARS):
        mx = spec.get("max")
        if not isinstance(mx, int) or mx < 1 or mx > 65535:
            raise SchemaError(f"{where}: {t} needs max = 1..65535")
        if t == "str":
            if mx > 255:
                raise SchemaError(f"{where}: str max must be <= 255 (u8 length prefix)")
            return FieldType("str", scalar="u8", count=mx, spelled=t)
        if t == "bytes[]":
            return FieldType("var_bytes", scalar="u8", count=mx, spelled=t)
        return FieldType("array", scalar=t[:-2], count=mx, spelled=t)
    raise SchemaError(f"{where}: unknown type {t!r}")


def _parse_fields(specs: list, enums: dict[str, Enum], where: str) -> list[Field]:
    fields: list[Field] = []
    seen: set[str] = set()
    for spec in specs:
        name = spec.get("name", "")
        fw = f"{where}.{name}"
        _check_ident(name, fw)
        if name in seen:
            raise SchemaError(f"{fw}: duplicate field")
        seen.add(name)
        if "max" in spec and spec.get("type") not in ("str", "bytes[]") and not str(spec.get("type", "")).endswith("[]"):
            raise SchemaError(f"{fw}: max only applies to variable-length types")
        fields.append(Field(name, _parse_type(spec, enums, fw), spec.get("meaning", ""), spec.get("unit", "")))
    return fields


def load(path: Path) -> Schema:
    raw_bytes = path.read_bytes()
    try:
        raw = tomllib.loads(raw_bytes.decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SchemaError(f"{path}: {exc}") from exc
    return build(raw)


def build(raw: dict) -> Schema:
    proto = raw.get("protocol", {})
    for key in ("version", "radio_version", "max_body", "max_radio"):
        if not isinstance(proto.get(key), int):
            raise SchemaError(f"[protocol] needs integer {key}")

    constants = []
    for name, spec in raw.get("constants", {}).items():
        if not re.fullmatch(r"[A-Z][A-Z0-9_]*", name):
            raise SchemaError(f"[constants] {name}: must be UPPER_SNAKE")
        v = spec.get("value") if isinstance(spec, dict) else None
        if not isinstance(v, int) or not 0 <= v <= 0xFFFFFFFF:
            raise SchemaError(f"[constants] {name}: value must be an integer 0..2^32-1")
        constants.append((name, v, spec.get("meaning", "")))

    enums: dict[str, Enum] = {}
    for name, spec in raw.get("enums", {}).items():
        _check_ident(name, f"enums.{name}")
        rep = spec.get("repr")
        if rep not in ("u8", "u16"):
            raise SchemaError(f"enums.{name}: repr must be u8 or u16")
        lo, hi = scalar_range(rep)
        values, names, nums = [], set(), set()
        for v in spec.get("values", []):
            _check_ident(v["name"], f"enums.{name}")
            if v["name"] in names or v["value"] in nums:
                raise SchemaError(f"enums.{name}.{v['name']}: duplicate name or value")
            if not lo <= v["value"] <= hi:
                raise SchemaError(f"enums.{name}.{v['name']}: value out of {rep} range")
            names.add(v["name"])
            nums.add(v["value"])
            values.append(EnumValue(v["name"], v["value"], v.get("meaning", "")))
        if not values:
            raise SchemaError(f"enums.{name}: no values")
        enums[name] = Enum(name, rep, spec.get("meaning", ""), values)
    if "status" not in enums:
        raise SchemaError("enums.status is required (it is the Status of every call)")
    if "stat" not in enums:
        raise SchemaError("enums.stat is required (it indexes the stats reply)")
    # A stat value is an index into the device's counter array, so the values
    # must be exactly 0..n-1: a gap would be a counter nobody can name.
    stat_values = sorted(v.value for v in enums["stat"].values)
    if stat_values != list(range(len(stat_values))):
        raise SchemaError(f"enums.stat: values must run 0..{len(stat_values) - 1} without gaps, got {stat_values}")

    flags: dict[str, Flags] = {}
    for name, spec in raw.get("flags", {}).items():
        _check_ident(name, f"flags.{name}")
        bits = []
        for b in spec.get("bits", []):
            _check_ident(b["name"], f"flags.{name}")
            if not 0 <= b["bit"] <= 7:
                raise SchemaError(f"flags.{name}.{b['name']}: bit must be 0..7 (flags are u8)")
            bits.append(FlagBit(b["name"], b["bit"], b.get("meaning", "")))
        if len({b.bit for b in bits}) != len(bits) or len({b.name for b in bits}) != len(bits):
            raise SchemaError(f"flags.{name}: duplicate bit or name")
        flags[name] = Flags(name, spec.get("meaning", ""), bits)

    messages: list[Message] = []
    for spec in raw.get("message", []):
        name = spec.get("name", "")
        _check_ident(name, "message")
        link = spec.get("link")
        if link not in ("serial", "radio"):
            raise SchemaError(f"message {name}: link must be serial or radio")
        mid = spec.get("id")
        if not isinstance(mid, int) or not 0 <= mid <= 255:
            raise SchemaError(f"message {name}: id must be 0..255")
        kind = spec.get("kind", "")
        if link == "serial" and kind not in ("request", "reply", "event"):
            raise SchemaError(f"message {name}: serial kind must be request, reply or event")
        fields = _parse_fields(spec.get("fields", []), enums, f"message {name}")
        idem = spec.get("idempotent", False)
        if not isinstance(idem, bool):
            raise SchemaError(f"message {name}: idempotent must be true or false")
        if idem and (link, kind) != ("serial", "request"):
            raise SchemaError(f"message {name}: only a serial request can be idempotent")
        messages.append(Message(name, mid, link, kind, spec.get("meaning", ""), fields, spec.get("reply", ""), idem))

    names = [m.name for m in messages]
    if len(set(names)) != len(names):
        raise SchemaError("duplicate message name")
    for link in ("serial", "radio"):
        ids = [m.id for m in messages if m.link == link]
        if len(set(ids)) != len(ids):
            raise SchemaError(f"duplicate {link} message id")
    type_names = [m.type_name for m in messages] + [e.type_name for e in enums.values()]
    type_names += [f.type_name for f in flags.values()]
    type_names += ["RadioHeader", "GraphTableHeader", "GraphTableEdge", "Array", "String"]
    if len(set(type_names)) != len(type_names):
        dup = sorted({t for t in type_names if type_names.count(t) > 1})
        raise SchemaError(f"type names collide: {dup}")

    for m in messages:
        if m.reply and m.reply not in names:
            raise SchemaError(f"message {m.name}: reply {m.reply!r} is not a message")
        if m.link == "radio":
            kinds = {v.name: v.value for v in enums["radio_kind"].values}
            if kinds.get(m.kind) != m.id:
                raise SchemaError(f"message {m.name}: radio id must equal radio_kind.{m.kind}")

    rh = Message("radio_header", 0, "header", "", "radio frame header",
                 _parse_fields(raw["radio_header"]["fields"], enums, "radio_header"))
    blob = raw["blob"]["graph_table"]
    th = Message("graph_table_header", 0, "blob", "", blob.get("meaning", ""),
                 _parse_fields(blob["fields"], enums, "blob.graph_table"))
    te = Message("graph_table_edge", 0, "blob", "", "one directed edge",
                 _parse_fields(blob["element"], enums, "blob.graph_table.element"))
    for s in (rh, th, te):
        if not s.fixed:
            raise SchemaError(f"{s.name}: must have a fixed layout")

    schema = Schema(raw, proto, constants, enums, flags, messages, rh, th, te, blob.get("meaning", ""))
    schema.structs = messages + [rh, th, te]
    schema.canonical = canonical_json(raw)
    schema.fingerprint = _crc32c(schema.canonical)

    # The stats reply carries one counter per stat value, so its array must hold them all.
    if "stats" in names:
        counters = {f.name: f for f in schema.message("stats").fields}.get("counters")
        if counters is None or counters.type.count < schema.stat_count:
            held = 0 if counters is None else counters.type.count
            raise SchemaError(f"message stats: counters holds {held}, enums.stat names {schema.stat_count}")
    for m in schema.serial():
        if m.max_size > schema.max_serial_payload:
            raise SchemaError(f"message {m.name}: up to {m.max_size} payload bytes, max_body allows "
                              f"{schema.max_serial_payload}")
    for m in schema.radio():
        if m.max_size > schema.max_radio_body:
            raise SchemaError(f"message {m.name}: up to {m.max_size} body bytes, max_radio allows "
                              f"{schema.max_radio_body}")
    return schema
