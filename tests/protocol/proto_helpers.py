"""Shared helpers of the Python protocol tests."""
from __future__ import annotations

import json
import struct
from pathlib import Path

from hypothesis import strategies as st

from syncgraph.proto import generated as g

ROOT = Path(__file__).resolve().parents[2]
VECTORS = ROOT / "protocol" / "vectors"

RANGES = {"u8": (0, 0xFF), "u16": (0, 0xFFFF), "u32": (0, 0xFFFFFFFF), "u64": (0, 2**64 - 1),
          "i8": (-128, 127), "i16": (-32768, 32767), "i32": (-2**31, 2**31 - 1)}


def load(name: str) -> dict:
    return json.loads((VECTORS / name).read_text(encoding="utf-8"))


def f32s() -> st.SearchStrategy[float]:
    return st.floats(width=32, allow_nan=False)


def _field(cls: type, name: str, spelled: str) -> st.SearchStrategy:
    if spelled in g.ENUMS:
        return st.sampled_from(list(g.ENUMS[spelled]))
    if spelled in RANGES:
        return st.integers(*RANGES[spelled])
    if spelled == "f32":
        return f32s()
    if spelled.startswith("bytes[") and spelled != "bytes[]":
        n = int(spelled[6:-1])
        return st.binary(min_size=n, max_size=n)
    mx = g.FIELD_MAX[cls.NAME][name]
    if spelled == "bytes[]":
        return st.binary(max_size=mx)
    if spelled == "str":
        return st.text(max_size=mx // 4)
    elem = spelled[:-2]
    inner = f32s() if elem == "f32" else st.integers(*RANGES[elem])
    return st.lists(inner, max_size=mx).map(tuple)


def messages(cls: type) -> st.SearchStrategy:
    return st.builds(cls, **{n: _field(cls, n, s) for n, s in cls.FIELD_TYPES.items()})


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]
