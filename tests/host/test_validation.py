"""Every topology validation error names file, line/path, field and problem; nothing reaches a device."""

from __future__ import annotations

from pathlib import Path

import pytest

from syncgraph.errors import TopologyError
from syncgraph.proto import generated as g
from syncgraph.topology import load_topology
from syncgraph.topology.loader import MAX_FILE_BYTES

OK_HEAD = "modules = 2\nbase = 1000\n"
EDGE = '[[edges]]\nsrc = "{s}"\ndst = "{d}"\nweight = {w}\n'

CASES = [
    # (name, text, path in message, line or None, words of the problem)
    ("unknown node", OK_HEAD + EDGE.format(s="L0", d="R5", w=1), "edges[0].dst", 5, "unknown node 'R5'"),
    ("malformed node", OK_HEAD + EDGE.format(s="X0", d="R1", w=1), "edges[0].src", 4, "unknown node 'X0'"),
    ("duplicate edge", OK_HEAD + EDGE.format(s="L0", d="L1", w=1) + EDGE.format(s="L0", d="L1", w=2),
     "edges[1]", 7, "duplicate edge L0 -> L1"),
    ("duplicate across shorthand", OK_HEAD + EDGE.format(s="L0", d="L1", w=1) + "[[complete]]\nk = 10\n",
     "complete[0]", 7, "duplicate edge L0 -> L1"),
    ("nan weight", OK_HEAD + EDGE.format(s="L0", d="L1", w="nan"), "edges[0].weight", 6, "non-finite"),
    ("inf weight", OK_HEAD + EDGE.format(s="L0", d="L1", w="inf"), "edges[0].weight", 6, "non-finite"),
    ("huge weight", OK_HEAD + EDGE.format(s="L0", d="L1", w="1e9"), "edges[0].weight", 6,
     f"exceeds {g.MAX_ABS_WEIGHT}"),
    ("self loop", OK_HEAD + EDGE.format(s="L1", d="L1", w=1), "edges[0]", 3, "self-loop"),
    ("comparator too big", "modules = 1\n[nodes]\nL0 = 1000\nR0 = 2001\n", "nodes.R0", 4, f"outside 0..{g.TOP}"),
    ("comparator negative", "modules = 1\n[nodes]\nL0 = -1\nR0 = 5\n", "nodes.L0", 3, f"outside 0..{g.TOP}"),
    ("comparator float", "modules = 1\n[nodes]\nL0 = 10.5\nR0 = 5\n", "nodes.L0", 3, "must be an integer"),
    ("node of no module", "modules = 1\n[nodes]\nL0 = 1\nR0 = 5\nL1 = 3\n", "nodes.L1", 5, "unknown node 'L1'"),
    ("missing node", "modules = 2\n[nodes]\nL0 = 1\nR0 = 5\nL1 = 3\n", "nodes", 2, "missing base comparator for R1"),
    ("missing modules", "base = 3\n", "modules", None, "missing field 'modules'"),
    ("modules wrong type", 'modules = "nine"\nbase = 3\n', "modules", 1, "must be an integer"),
    ("too many modules", f"modules = {g.MAX_MODULES + 1}\nbase = 3\n", "modules", 1, "capacity exceeded"),
    ("zero modules", "modules = 0\nbase = 3\n", "modules", 1, "capacity exceeded"),
    ("missing weight", OK_HEAD + '[[edges]]\nsrc = "L0"\ndst = "L1"\n', "edges[0]", 3, "missing field 'weight'"),
    ("weight wrong type", OK_HEAD + EDGE.format(s="L0", d="L1", w='"big"'), "edges[0].weight", 6,
     "must be a number"),
    ("src wrong type", OK_HEAD + '[[edges]]\nsrc = 0\ndst = "L1"\nweight = 1\n', "edges[0].src", 4,
     "must be a string"),
    ("unknown edge field", OK_HEAD + '[[edges]]\nsrc = "L0"\ndst = "L1"\nweight = 1\nwieght = 2\n',
     "edges[0].wieght", 7, "unknown field"),
    ("unknown top field", OK_HEAD + "modulez = 3\n", "modulez", 3, "unknown field"),
    ("tick out of range", OK_HEAD + "tick_ms = 1\n", "tick_ms", 3, "outside 5..100 ms"),
    ("nodes and frequencies", "modules = 1\n[nodes]\nL0 = 1\nR0 = 1\n[frequencies]\nmean_hz = 2\nstd_hz = 0.2\n"
     "seed = 1\n", "frequencies", 5, "not both"),
    ("frequency unreachable", "modules = 1\n[frequencies]\nmean_hz = 50\nstd_hz = 0\nseed = 1\n", "frequencies", 2,
     "outside this leg's calibrated range"),
    ("bad regular", OK_HEAD + "[[regular]]\nd = 5\nk = 1\nseed = 1\n", "regular[0]", 3, "0 < d < modules"),
    ("inter same side", OK_HEAD + '[[inter]]\ng = 1\nlinks = [["L0", "L1"]]\n', "inter[0].links[0]", None,
     "must join a left and a right node"),
    ("not toml", "modules = = 3\n", None, None, "not valid TOML"),
]


@pytest.mark.parametrize("name,text,path,line,problem", CASES, ids=[c[0] for c in CASES])
def test_error_names_file_line_path_and_problem(tmp_path: Path, name: str, text: str, path: str | None,
                                                line: int | None, problem: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(TopologyError) as ei:
        load_topology(f)
    msg = str(ei.value)
    assert msg.startswith(str(f)), msg
    assert problem in msg, msg
    if path:
        assert ei.value.path == path and path in msg, msg
    if line is not None:
        assert ei.value.line == line and f"{f}:{line}:" in msg, msg


def test_edge_capacity_is_checked_after_expansion(tmp_path: Path) -> None:
    # 64 complete subgraphs give 2*64*63 = 8064 edges, 64 corresponding inter links add 128: exactly MAX_EDGES.
    full = f"modules = {g.MAX_MODULES}\nbase = 1000\n[[complete]]\nk = 64\n[[n_positive]]\ntotal = 64\npositive = 0\ng = 1\n"
    assert 2 * 64 * 63 + 128 == g.MAX_EDGES
    (tmp_path / "full.toml").write_text(full)
    assert len(load_topology(tmp_path / "full.toml").edges) == g.MAX_EDGES
    (tmp_path / "over.toml").write_text(full + EDGE.format(s="L0", d="R1", w=1))
    with pytest.raises(TopologyError, match=f"capacity exceeded: {g.MAX_EDGES + 1} edges"):
        load_topology(tmp_path / "over.toml")


def test_oversize_file_is_refused_without_parsing(tmp_path: Path) -> None:
    f = tmp_path / "big.toml"
    f.write_text(OK_HEAD + "#" * MAX_FILE_BYTES + "\n")
    with pytest.raises(TopologyError, match=f"larger than {MAX_FILE_BYTES} bytes") as ei:
        load_topology(f)
    assert str(f) in str(ei.value)


def test_non_utf8_file_names_the_line(tmp_path: Path) -> None:
    f = tmp_path / "latin1.toml"
    f.write_bytes(b"modules = 1\nbase = 1000\n# caf\xe9\n")
    with pytest.raises(TopologyError, match="not UTF-8") as ei:
        load_topology(f)
    assert ei.value.line == 3


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(TopologyError, match="cannot read file"):
        load_topology(tmp_path / "nope.toml")


def test_invalid_file_sends_nothing_to_the_device(fake_dev, fake, tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(OK_HEAD + EDGE.format(s="L0", d="R9", w=1))
    before = len(fake.written)
    with pytest.raises(TopologyError, match="unknown node 'R9'"):
        fake_dev.push(f)
    assert len(fake.written) == before


def test_cli_push_validates_before_opening_the_port(tmp_path: Path, monkeypatch) -> None:
    """`syncgraph push` of a bad file fails with one line and never opens (or writes to) a loop:// port."""
    import serial
    from click.testing import CliRunner

    from syncgraph.cli.app import cli
    import syncgraph.session.device as device

    opened = []
    real = serial.serial_for_url

    def spy(url, *a, **k):  # noqa: ANN001, ANN202
        port = real(url, *a, **k)
        opened.append(port)
        return port

    monkeypatch.setattr(serial, "serial_for_url", spy)
    f = tmp_path / "bad.toml"
    f.write_text("modules = 1\n[nodes]\nL0 = 1\nR0 = 99999\n")
    r = CliRunner().invoke(cli, ["push", str(f), "--port", "loop://"])
    assert r.exit_code == 1
    assert r.output.strip().count("\n") == 0 and "nodes.R0" in r.output and "outside 0..2000" in r.output
    assert "Traceback" not in r.output
    assert opened == []
    assert device  # the session module was importable; it simply was never reached
