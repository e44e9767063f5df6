"""Write protocol/vectors/tables.json: graph-table blobs with the verdict every validator must reach.

The device (firmware/core graph_table.cpp) and the host (proto/table_blob.py)
validate tables separately, so the host can refuse a table before sending it.
This file is what keeps the two equal: both test suites read it, and each
vector is checked here against the Python validator before it is written, so
a vector cannot record a Python bug as the expected answer.

Valid vectors give the fields, the blob and its hash. Invalid vectors give the
blob, the status of the first broken rule and `detail`: the offending node or
edge index, the header byte offset of a bad header field, or null where the
rule names no item (a device sends 0xFFFF then).
"""
from __future__ import annotations

import struct
from typing import Any


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _next_f32_up(x: float) -> float:
    (bits,) = struct.unpack("<I", struct.pack("<f", x))
    return struct.unpack("<f", struct.pack("<I", bits + 1))[0]


def _valid(g, tb, rng) -> list[dict[str, Any]]:
    # (name, modules, tick, bases, edges); random tables first, then the boundaries of each rule.
    tables: list[tuple[str, int, int, list[int], list[tuple[int, int, float]]]] = []
    for modules, n_edges, tick in ((1, 2, 0), (2, 5, 75000), (8, 40, 5000), (64, 500, 100000)):
        nodes = 2 * modules
        bases = [rng.randrange(g.TOP + 1) for _ in range(nodes)]
        pairs = rng.sample([(s, d) for s in range(nodes) for d in range(nodes) if s != d], n_edges)
        edges = [(s, d, _f32(rng.uniform(-500, 500))) for s, d in pairs]
        tables.append((f"random_{modules}_modules", modules, tick, bases, edges))
    tables += [
        ("no_modules_no_edges", 0, 0, [], []),
        ("no_edges", 1, 0, [0, 0], []),
        ("bases_at_zero_and_top", 1, 0, [0, g.TOP], [(0, 1, 1.0)]),
        ("tick_at_min", 1, g.TICK_MIN_US, [10, 20], []),
        ("tick_at_max", 1, g.TICK_MAX_US, [10, 20], []),
        ("weight_at_plus_and_minus_max", 1, 0, [5, 6], [(0, 1, float(g.MAX_ABS_WEIGHT)),
                                                        (1, 0, -float(g.MAX_ABS_WEIGHT))]),
        ("weight_negative_zero_and_subnormal", 1, 0, [5, 6], [(0, 1, -0.0), (1, 0, _f32(1e-45))]),
        ("edge_and_its_reverse_are_distinct", 2, 0, [1, 2, 3, 4], [(0, 3, 2.0), (3, 0, 2.0)]),
        ("last_node_of_max_table", g.MAX_MODULES, 0, [g.TOP] * (2 * g.MAX_MODULES),
         [(2 * g.MAX_MODULES - 1, 0, 1.0), (0, 2 * g.MAX_MODULES - 1, -1.0)]),
    ]
    out = []
    for name, modules, tick, bases, edges in tables:
        blob = tb.encode_table(modules, tick, bases, edges)
        out.append({"name": name, "modules": modules, "tick_period_us": tick, "bases": bases,
                    "edges": [list(e) for e in edges], "blob": blob.hex(), "hash": tb.table_hash(blob)})
    return out


def _invalid(g, tb) -> list[tuple[str, bytes, str, int | None]]:
    base = tb.encode_table(2, 0, [100, 200, 300, 400], [(0, 1, 1.5), (2, 3, -2.0), (1, 0, 0.25)])
    bases0 = tb.HEADER_SIZE
    edge0 = tb.HEADER_SIZE + 8  # 2 modules: 4 bases of 2 bytes

    def patch(off: int, data: bytes, blob: bytes = base) -> bytes:
        return blob[:off] + data + blob[off + len(data):]

    def weight(i: int, w: float, blob: bytes = base) -> bytes:
        return patch(edge0 + 6 * i + 2, struct.pack("<f", w), blob)

    return [
        # Header rules, in the order they are checked; detail is the header byte offset.
        ("empty_blob", b"", "table_bad_format", None),
        ("shorter_than_header", base[:9], "table_bad_format", None),
        ("bad_format_byte", patch(0, b"\x02"), "table_bad_format", 0),
        ("format_zero", patch(0, b"\x00"), "table_bad_format", 0),
        ("too_many_modules", patch(1, bytes([g.MAX_MODULES + 1])), "table_capacity", 1),
        ("modules_255", patch(1, b"\xff"), "table_capacity", 1),
        ("reserved_not_zero", patch(2, b"\x01\x00"), "table_bad_format", 2),
        ("reserved_high_byte_not_zero", patch(2, b"\x00\x80"), "table_bad_format", 2),
        ("tick_below_min", patch(4, struct.pack("<I", g.TICK_MIN_US - 1)), "bad_tick_period", 4),
        ("tick_above_max", patch(4, struct.pack("<I", g.TICK_MAX_US + 1)), "bad_tick_period", 4),
        ("tick_u32_max", patch(4, b"\xff\xff\xff\xff"), "bad_tick_period", 4),
        ("too_many_edges", patch(8, struct.pack("<H", g.MAX_EDGES + 1)), "table_capacity", 8),
        ("edge_count_u16_max", patch(8, b"\xff\xff"), "table_capacity", 8),
        ("length_mismatch_extra_byte", base + b"\x00", "table_bad_format", None),
        ("length_mismatch_missing_edge", base[:-6], "table_bad_format", None),
        ("length_mismatch_missing_byte", base[:-1], "table_bad_format", None),
        ("edge_count_says_one_more", patch(8, struct.pack("<H", 4)), "table_bad_format", None),
        # The first broken header rule wins over later ones.
        ("format_before_capacity", patch(0, b"\x02", patch(1, b"\xff")), "table_bad_format", 0),
        ("capacity_before_reserved", patch(1, b"\xff", patch(2, b"\x01\x00")), "table_capacity", 1),
        ("tick_before_edge_capacity", patch(4, b"\x01\x00\x00\x00", patch(8, b"\xff\xff")), "bad_tick_period", 4),
        ("edge_capacity_before_length", patch(8, b"\xff\xff") + b"\x00", "table_capacity", 8),
        # Bases: detail is the node.
        ("base_above_top", patch(bases0 + 4, struct.pack("<H", g.TOP + 1)), "table_bad_comparator", 2),
        ("base_u16_max_first_node", patch(bases0, b"\xff\xff"), "table_bad_comparator", 0),
        ("base_before_bad_edge", patch(bases0 + 6, struct.pack("<H", g.TOP + 1), patch(edge0, b"\x09")),
         "table_bad_comparator", 3),
        # Edges: detail is the edge index; within an edge, nodes, then self loop, then weight, then duplicate.
        ("edge_node_outside", patch(edge0 + 6, b"\x04"), "table_bad_node", 1),
        ("edge_src_outside", patch(edge0 + 12, b"\x04"), "table_bad_node", 2),
        ("edge_node_255", patch(edge0 + 1, b"\xff"), "table_bad_node", 0),
        ("self_loop", patch(edge0 + 7, b"\x02"), "table_self_loop", 1),
        ("self_loop_outside_is_bad_node", patch(edge0, b"\x07\x07"), "table_bad_node", 0),
        ("weight_nan", weight(0, float("nan")), "table_bad_weight", 0),
        ("weight_inf", weight(0, float("-inf")), "table_bad_weight", 0),
        ("weight_above_max", weight(2, g.MAX_ABS_WEIGHT * 1.01), "table_bad_weight", 2),
        ("weight_one_ulp_above_max", weight(1, -_next_f32_up(float(g.MAX_ABS_WEIGHT))), "table_bad_weight", 1),
        ("self_loop_before_weight", patch(edge0 + 1, b"\x00", weight(0, float("nan"))), "table_self_loop", 0),
        ("duplicate_edge", patch(edge0 + 12, b"\x00\x01"), "table_duplicate_edge", 2),
        ("bad_weight_on_duplicate_is_weight", weight(2, float("inf"), patch(edge0 + 12, b"\x00\x01")),
         "table_bad_weight", 2),
        ("duplicate_with_other_weight", patch(edge0 + 12, b"\x02\x03"), "table_duplicate_edge", 2),
    ]


def tables(g, tb, rng) -> dict[str, Any]:
    from syncgraph.proto.errors import ProtocolError  # noqa: PLC0415  (the host package is put on sys.path at run time)

    inv = []
    for name, blob, want, detail in _invalid(g, tb):
        try:
            tb.decode_table(blob)
            got, got_detail = "ok", None
        except ProtocolError as exc:
            got, got_detail = exc.status.name, exc.detail
        assert (got, got_detail) == (want, detail), \
            f"table vector {name}: Python gives {got}/{got_detail}, vector says {want}/{detail}"
        inv.append({"name": name, "blob": blob.hex(), "status": want, "detail": detail})
    return {"about": "graph-table blobs (SPEC.md 'Graph-table blob') that the device and the host validators must "
                     "judge alike: valid ones with their CRC-32C hash; invalid ones with the status of the first "
                     "broken rule and detail (node or edge index, header byte offset, or null: no item, 0xFFFF on "
                     "the wire)",
            "valid": _valid(g, tb, rng), "invalid": inv}
