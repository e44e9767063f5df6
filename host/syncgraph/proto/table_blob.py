"""The graph-table blob: what table_chunk messages carry and CRC-32C hashes.

Layout (little-endian), from the schema's [blob.graph_table]:
    header   format:u8 modules:u8 reserved:u16 tick_period_us:u32 edge_count:u16
    bases    u16 x (2 * modules), node order L0 R0 L1 R1 ...
    edges    edge_count x { src:u8 dst:u8 weight:f32 }

decode_table() applies the validation rules of SPEC.md in their stated order,
so the host refuses exactly what a device would NACK, with the same status.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import crc32c as _crc32c

from . import generated as g
from .errors import ProtocolError
from .generated import Status

_HEADER = struct.Struct("<BBHIH")
# Byte offsets of the header fields: a fault in one of them names its offset as the detail.
_AT_FORMAT, _AT_MODULES, _AT_RESERVED, _AT_TICK, _AT_EDGE_COUNT = 0, 1, 2, 4, 8
_EDGE = struct.Struct("<BBf")
HEADER_SIZE = _HEADER.size
EDGE_SIZE = _EDGE.size
assert HEADER_SIZE == g.GraphTableHeader.SIZE and EDGE_SIZE == g.GraphTableEdge.SIZE


@dataclass(frozen=True)
class GraphTable:
    modules: int
    tick_period_us: int  # 0 keeps the device's current tick
    bases: tuple[int, ...]  # 2 * modules comparators
    edges: tuple[tuple[int, int, float], ...]  # (src, dst, weight) as f32 values

    @property
    def nodes(self) -> int:
        return 2 * self.modules


def table_hash(blob: bytes) -> int:
    """The table's hash: CRC-32C of the whole blob (announced in table_begin, reported in telemetry)."""
    return _crc32c.crc32c(blob)


def blob_size(modules: int, edge_count: int) -> int:
    return HEADER_SIZE + 4 * modules + EDGE_SIZE * edge_count


def encode_table(modules: int, tick_period_us: int, bases: Sequence[int],
                 edges: Iterable[tuple[int, int, float]]) -> bytes:
    """Builds a blob and checks it with the device's rules (ProtocolError if any fails).

    Weights are rounded to f32, as the device stores them.
    """
    edges = list(edges)
    if not isinstance(modules, int) or not 0 <= modules <= 255:
        raise ProtocolError(Status.table_capacity, f"modules = {modules!r} is not in 0..{g.MAX_MODULES}")
    if len(bases) != 2 * modules:
        raise ProtocolError(Status.table_bad_format, f"{len(bases)} base comparators given, {2 * modules} needed "
                            f"(two per module)")
    if len(edges) > 0xFFFF:
        raise ProtocolError(Status.table_capacity, f"{len(edges)} edges, at most {g.MAX_EDGES}")
    if not isinstance(tick_period_us, int) or not 0 <= tick_period_us <= 0xFFFFFFFF:
        raise ProtocolError(Status.bad_tick_period, f"tick_period_us = {tick_period_us!r} is not a u32")
    parts = [_HEADER.pack(g.TABLE_FORMAT, modules, 0, tick_period_us, len(edges))]
    for i, b in enumerate(bases):
        if not isinstance(b, int) or not 0 <= b <= 0xFFFF:
            raise ProtocolError(Status.table_bad_comparator, f"base of node {i} = {b!r} is not in 0..{g.TOP}", i)
    parts.append(struct.pack(f"<{len(bases)}H", *bases))
    for i, (src, dst, w) in enumerate(edges):
        if not (isinstance(src, int) and isinstance(dst, int) and 0 <= src <= 255 and 0 <= dst <= 255):
            raise ProtocolError(Status.table_bad_node, f"edge {i} ({src!r} -> {dst!r}) names no node", i)
        try:
            parts.append(_EDGE.pack(src, dst, float(w)))
        except (OverflowError, TypeError, ValueError):
            raise ProtocolError(Status.table_bad_weight, f"edge {i} weight {w!r} is not an f32 number", i) from None
    blob = b"".join(parts)
    decode_table(blob)
    return blob


def decode_table(blob: bytes) -> GraphTable:
    """Parses and validates a blob; ProtocolError (with .detail) names the first fault."""
    n = len(blob)
    if n < HEADER_SIZE:
        raise ProtocolError(Status.table_bad_format, f"blob of {n} bytes is shorter than its {HEADER_SIZE}-byte header")
    fmt, modules, reserved, tick, edge_count = _HEADER.unpack_from(blob, 0)
    if fmt != g.TABLE_FORMAT:
        raise ProtocolError(Status.table_bad_format, f"format byte {fmt}, expected {g.TABLE_FORMAT}", _AT_FORMAT)
    if modules > g.MAX_MODULES:
        raise ProtocolError(Status.table_capacity, f"{modules} modules, at most {g.MAX_MODULES}", _AT_MODULES)
    if reserved != 0:
        raise ProtocolError(Status.table_bad_format, f"reserved field is {reserved}, must be 0", _AT_RESERVED)
    if tick != 0 and not g.TICK_MIN_US <= tick <= g.TICK_MAX_US:
        raise ProtocolError(Status.bad_tick_period,
                            f"tick_period_us {tick} outside {g.TICK_MIN_US}..{g.TICK_MAX_US} (0 keeps the current)",
                            _AT_TICK)
    if edge_count > g.MAX_EDGES:
        raise ProtocolError(Status.table_capacity, f"{edge_count} edges, at most {g.MAX_EDGES}", _AT_EDGE_COUNT)
    want = blob_size(modules, edge_count)
    if n != want:
        raise ProtocolError(Status.table_bad_format,
                            f"blob of {n} bytes, {modules} modules and {edge_count} edges need {want}")
    nodes = 2 * modules
    bases = struct.unpack_from(f"<{nodes}H", blob, HEADER_SIZE)
    for i, b in enumerate(bases):
        if b > g.TOP:
            raise ProtocolError(Status.table_bad_comparator, f"base of node {i} is {b}, above TOP {g.TOP}", i)
    edges = []
    seen: set[tuple[int, int]] = set()
    off = HEADER_SIZE + 2 * nodes
    for i in range(edge_count):
        src, dst, w = _EDGE.unpack_from(blob, off + EDGE_SIZE * i)
        if src >= nodes or dst >= nodes:
            raise ProtocolError(Status.table_bad_node, f"edge {i} ({src} -> {dst}) names a node outside 0..{nodes - 1}", i)
        if src == dst:
            raise ProtocolError(Status.table_self_loop, f"edge {i} goes from node {src} to itself", i)
        if not math.isfinite(w) or abs(w) > g.MAX_ABS_WEIGHT:
            raise ProtocolError(Status.table_bad_weight,
                                f"edge {i} weight {w} is not finite or exceeds {g.MAX_ABS_WEIGHT}", i)
        if (src, dst) in seen:
            raise ProtocolError(Status.table_duplicate_edge, f"edge {i} ({src} -> {dst}) appears twice", i)
        seen.add((src, dst))
        edges.append((src, dst, w))
    return GraphTable(modules, tick, tuple(bases), tuple(edges))
