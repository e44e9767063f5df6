"""Topology files built to be slow or to provoke ugly messages, through the real loader.

Time is bounded structurally: the shapes that make tomllib quadratic are refused by
the pre-scan (its own message, so the parser never saw them), and what the pre-scan
lets through is small in the quantities the parser's time grows with. The campaign
script times every file of tests/host/hostile_topologies.py.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from hostile_topologies import HEAD, hostile_files, largest_canonical  # noqa: E402

from syncgraph.errors import TopologyError  # noqa: E402
from syncgraph.proto import generated as g  # noqa: E402
from syncgraph.topology.loader import MAX_FILE_BYTES, load_topology, loads_topology  # noqa: E402
from syncgraph.topology.prescan import MAX_ITEMS, MAX_KEY_PARTS, prescan  # noqa: E402

EDGE = '[[edges]]\nsrc = "L0"\ndst = "L1"\nweight = {w}\n'


def _problem(text: str | bytes) -> str:
    with pytest.raises(TopologyError) as e:
        loads_topology(text if isinstance(text, bytes) else text.encode(), source="f.toml")
    return str(e.value)


@pytest.mark.parametrize("name", [n for n in hostile_files(quick=True) if n.startswith("dotted")])
def test_long_dotted_keys_are_refused_before_the_parser_sees_them(name: str) -> None:
    msg = _problem(hostile_files(quick=True)[name])
    assert f"more than {MAX_KEY_PARTS} parts" in msg and "f.toml:" in msg


def test_the_dotted_key_refusal_names_its_line() -> None:
    assert _problem(HEAD + "x = 1\n" + "a" + ".b" * 9 + " = 1\n").startswith("f.toml:4:")


def test_dots_and_equals_signs_inside_strings_and_comments_count_for_nothing() -> None:
    quoted = '"' + ".".join("abcdefghijklmnop") + '"'
    prescan(f'x = {quoted}\ny = \'{"." * 50}\'\n# {"a." * 50} = , , [\nz = """{"a." * 50}\n"""\n')
    prescan("x = [" + ", ".join([quoted] * (MAX_ITEMS // 2)) + "]\n")  # half the commas: fine
    with pytest.raises(TopologyError, match=f"more than {MAX_ITEMS} keys"):
        prescan("x = [" + "1," * MAX_ITEMS + "1]\n", "f.toml")


def test_a_table_at_full_device_capacity_passes_the_prescan_and_loads() -> None:
    text = largest_canonical()
    t = loads_topology(text.encode(), source="big.toml")
    assert len(t.edges) == g.MAX_EDGES and len(text.encode()) < MAX_FILE_BYTES


@pytest.mark.parametrize("name,data", sorted(hostile_files(quick=True).items()))
def test_every_hostile_file_loads_or_fails_with_a_topology_error(name: str, data: bytes) -> None:
    try:
        loads_topology(data, source=f"{name}.toml")
    except TopologyError as e:
        assert len(str(e)) < 400, "a one-line message, not a dump"


def test_a_utf8_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + (HEAD + EDGE.format(w=2)).encode())
    t = load_topology(f)
    assert t.modules == 64 and t.edges[0].weight == 2.0
    assert _problem("\ufeff" + HEAD + "bogus = 1\n").startswith("f.toml:3:")  # lines still count from the top


def test_a_weight_just_over_the_limit_is_shown_exactly() -> None:
    msg = _problem(HEAD + EDGE.format(w="100000.001"))
    assert "|weight| 100000.001 exceeds 100000" in msg


@pytest.mark.parametrize("text,field", [
    (HEAD.replace("64", "1" + "0" * 308), "modules"),
    (HEAD + "[leader_follower]\ng = 1\nleader_sign = 1" + "0" * 308 + "\n", "leader_follower.leader_sign"),
    (HEAD + "[[n_positive]]\ntotal = 1" + "0" * 308 + "\npositive = 1\ng = 1\n", "n_positive[0].total"),
    (HEAD + "[[complete]]\nk = 1\nmembers = [1" + "0" * 308 + "]\n", "complete[0].members"),
    ("modules = 1\n[nodes]\nL0 = 1" + "0" * 308 + "\nR0 = 1\n", "nodes.L0"),
    ("modules = 1\nbase = 1\n[frequencies]\nmean_hz = 1" + "0" * 308 + "\nstd_hz = 0\nseed = 1\n",
     "frequencies.mean_hz"),
    (HEAD + EDGE.format(w="1" + "0" * 308), "edges[0].weight"),
])
def test_huge_numbers_are_named_by_size_not_printed_in_full(text: str, field: str) -> None:
    msg = _problem(text)
    assert field in msg and "0" * 30 not in msg


@pytest.mark.parametrize("w,arrives", [("1e-50", "0.0"), ("-1e-40", "-9.99994610111476e-41")])
def test_a_weight_the_wire_float_cannot_hold_is_refused(w: str, arrives: str) -> None:
    msg = _problem(HEAD + EDGE.format(w=w))
    assert "edges[0].weight" in msg and f"would arrive as {arrives}" in msg


def test_zero_and_the_smallest_normal_float32_weight_are_accepted() -> None:
    for w in ("0", "0.0", "1.2e-38"):
        assert loads_topology((HEAD + EDGE.format(w=w)).encode()).edges[0].weight == float(w)


def test_a_shorthand_that_yields_a_tiny_weight_is_refused_too() -> None:
    assert "too small for the wire" in _problem(HEAD + "[[complete]]\nk = 1e-300\n")


@pytest.mark.parametrize("tick,shown", [(None, "tick left as the device has it"), ("75", "tick 75 ms"),
                                        ("12.5", "tick 12.5 ms")])
def test_topology_show_says_what_happens_to_the_tick(tmp_path: Path, tick: str | None, shown: str) -> None:
    from click.testing import CliRunner

    from syncgraph.cli.app import cli

    f = tmp_path / "t.toml"
    f.write_text(HEAD.replace("64", "2") + (f"tick_ms = {tick}\n" if tick else "") + EDGE.format(w=1))
    r = CliRunner().invoke(cli, ["topology", "show", str(f)])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())  # the console wraps long lines
    assert shown in text and "unchanged ms" not in text
