"""Topology files within the 1 MiB limit built to make a TOML parser or the loader slow.

``hostile_files()`` maps a name to the bytes of one file. The loader must parse or
refuse (TopologyError) each in at most :data:`LIMIT_S` seconds of CPU; the campaign
(tests/reliability/host_campaign.py) times them, tests/host/test_hostile_topology.py
checks what comes out.
"""

from __future__ import annotations

from syncgraph.proto import generated as g
from syncgraph.topology.loader import MAX_FILE_BYTES
from syncgraph.topology.model import Edge, Topology

LIMIT_S = 2.0
"""CPU seconds the loader may spend on any file within the size limit."""

HEAD = "modules = 64\nbase = 1000\n"


def _fill(unit: str, head: str = "", tail: str = "") -> str:
    """``head`` + as many ``unit`` as fit in the size limit + ``tail``."""
    n = (MAX_FILE_BYTES - len(head) - len(tail)) // len(unit)
    return head + unit * n + tail


def largest_canonical() -> str:
    """The canonical text of a table at the device's capacity (64 modules, every edge slot used)."""
    edges = []
    for dst in range(2 * g.MAX_MODULES):
        for src in range(2 * g.MAX_MODULES):
            if src != dst and len(edges) < g.MAX_EDGES:
                edges.append(Edge(src, dst, 0.5 + (src * 7 + dst) % 97))
    return Topology(g.MAX_MODULES, (1000,) * (2 * g.MAX_MODULES), tuple(edges)).to_toml()


def hostile_files(quick: bool = False) -> dict[str, bytes]:
    """Every hostile file; ``quick`` leaves out the slowest legitimate ones."""
    inline_edges = ",\n".join(f'{{src = "L{i % 64}", dst = "R{i % 64}", weight = 1.5}}' for i in range(64))
    files = {
        # tomllib is quadratic on these: 40 KB cost it tens of seconds before the pre-scan.
        "dotted_key_40kb": "a" + ".a" * 20_000 + " = 1\n",
        "dotted_key_1mb": _fill(".a", "a", " = 1\n"),
        "dotted_key_quoted_parts": _fill('."a"', "a", " = 1\n"),
        "dotted_key_spaced": _fill(" . a", "a", " = 1\n"),
        "dotted_table_header": _fill(".a", "[a", "]\n"),
        "dotted_inline_table": _fill(".a", "x = {a", " = 1}\n"),
        "dotted_array_of_tables": _fill(".e", HEAD + "[[e", "]]\n"),
        "dotted_keys_9_parts_each": _fill("a.b.c.d.e.f.g.h.i = 1\n", HEAD),
        # Many small items: linear for the parser, bounded by the item limit.
        "int_array_1mb": _fill("1,", "x = [", "1]\n"),
        "int_array_under_item_limit": "x = [" + "1," * 65_000 + "1]\n",
        "members_under_item_limit": HEAD + "[[complete]]\nk = 1\nmembers = [" + "0," * 65_000 + "0]\n",
        "inline_tables_1mb": _fill("{a=1},", "x = [", "{a=1}]\n"),
        "keys_1mb": "".join(f"k{i} = 1\n" for i in range(MAX_FILE_BYTES // 12)),
        "tables_1mb": "".join(f"[t{i}]\n" for i in range(MAX_FILE_BYTES // 10)),
        "edge_headers_1mb": _fill("[[edges]]\n", HEAD),
        "complete_tables_1mb": _fill("[[complete]]\nk = 1\n", HEAD),
        "nested_arrays": _fill("[", "x = ", "\n"),
        "nested_arrays_under_item_limit": "x = " + "[" * 60_000 + "]" * 60_000 + "\n",
        "nested_inline_tables": "x = " + "{a=" * 30_000 + "1" + "}" * 30_000 + "\n",
        # Big but cheap: text the parser skips or copies.
        "comment_lines_1mb": _fill("#\n", HEAD),
        "blank_lines_1mb": _fill("\n", HEAD),
        "long_string_1mb": _fill("a", HEAD + 'x = "', '"\n'),
        "long_comment_1mb": _fill("a", HEAD + "# ", "\n"),
        "long_bare_key_1mb": _fill("a", HEAD, " = 1\n"),
        "multiline_string_escapes": _fill("\\\n", HEAD + 'x = """', '"""\n'),
        "dots_in_strings_only": _fill('"a.b.c.d.e.f.g.h.i",', HEAD + "x = [", '"a"]\n'),
        "inline_edges_valid": HEAD + f"edges = [\n{inline_edges}\n]\n",
        "bom_then_valid": "\ufeff" + HEAD,
    }
    if not quick:
        files["largest_canonical_valid"] = largest_canonical()
    out = {}
    for name, text in files.items():
        data = text.encode("utf-8")
        assert len(data) <= MAX_FILE_BYTES, name
        out[name] = data
    return out
