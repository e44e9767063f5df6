"""``syncgraph topology`` as a newcomer meets it: every family works with the defaults its --help
shows, errors name the option that was typed, and the table hash depends on the graph only, not on
the order its edges were listed in or the format it travelled through."""

from __future__ import annotations

import json
import random
import re
from pathlib import Path

import networkx as nx
import pytest
from click.testing import CliRunner

from syncgraph.cli.app import cli
from syncgraph.topology import nx_io
from syncgraph.topology.build import DEFAULTS, FAMILIES
from syncgraph.topology.loader import load_topology, loads_topology
from syncgraph.topology.model import Edge, Topology, node_name


def run(*args: str):  # noqa: ANN201
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def one_line(text: str) -> str:
    return " ".join(text.split())


# ------------------------------------------------------------ defaults
@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_family_works_with_its_defaults(family: str, tmp_path: Path) -> None:
    out = tmp_path / f"{family}.toml"
    r = run("topology", family, "-o", str(out), "--json")
    assert r.exit_code == 0, r.output
    t = load_topology(out)
    assert t.modules == DEFAULTS["modules"] and len(t.edges) == json.loads(r.stdout)["edges"] > 0


def test_regular_default_degree_fits_the_default_module_count(tmp_path: Path) -> None:
    out = tmp_path / "r.toml"
    assert run("topology", "regular", "-o", str(out)).exit_code == 0
    t = load_topology(out)
    out_degree = [sum(1 for e in t.edges if e.src == n) for n in range(t.nodes)]
    assert out_degree == [DEFAULTS["d"]] * t.nodes  # no inter links: each leg has exactly d neighbours


@pytest.mark.parametrize("family, option, default", [
    ("regular", "--d", "4"), ("regular", "--k", "150.0"), ("phase", "--g", "60.0"), ("phase", "--total", "6"),
    ("phase", "--positive", "0"), ("complete", "--modules", "9"), ("complete", "--base", "1000"),
    ("leader-follower", "--leader-sign", "-1"), ("complete", "--seed", "1"),
])
def test_help_shows_each_default(family: str, option: str, default: str) -> None:
    text = one_line(run("topology", family, "--help").stdout)
    m = re.search(re.escape(option) + r" [A-Z\[\]0-9|-]+ .*?\[(default: [^;\]]+)", text)
    assert m is not None and m.group(1) == f"default: {default}", (option, text)


def test_help_defaults_are_the_ones_used(tmp_path: Path) -> None:
    implicit, explicit = tmp_path / "a.toml", tmp_path / "b.toml"
    assert run("topology", "phase", "-o", str(implicit)).exit_code == 0
    assert run("topology", "phase", "-o", str(explicit), "--modules", "9", "--k", "150", "--g", "60", "--total", "6",
               "--positive", "0", "--base", "1000").exit_code == 0
    assert implicit.read_text() == explicit.read_text()


# ------------------------------------------------------------ errors name the typed option
@pytest.mark.parametrize("args, named, internal", [
    (["regular", "--d", "3"], "--d 3", "regular[0]"),
    (["regular", "--modules", "7", "--d", "3"], "--modules 7 --d 3", "regular[0]"),
    (["phase", "--total", "20"], "--total 20", "n_positive"),
    (["phase", "--positive", "8"], "--positive 8", "n_positive"),
    (["leader-follower", "--leader", "12"], "--leader 12", "leader_follower"),
    (["complete", "--modules", "2", "--k", "1e9"], "--k", "edges["),
])
def test_errors_name_the_option_typed(args: list[str], named: str, internal: str, tmp_path: Path) -> None:
    r = run("topology", *args, "-o", str(tmp_path / "x.toml"), "--json")
    assert r.exit_code == 1
    msg = json.loads(r.stdout)["error"]
    assert all(part in msg for part in named.split(" ")) and internal not in msg, msg
    assert msg.startswith(f"syncgraph topology {args[0]}: --") and not (tmp_path / "x.toml").exists()


def test_an_error_from_defaults_alone_says_they_are_defaults(tmp_path: Path) -> None:
    r = run("topology", "phase", "--modules", "3", "-o", str(tmp_path / "x.toml"))
    assert r.exit_code == 1 and "--modules 3" in r.stderr and "n_positive" not in r.stderr
    r = run("topology", "regular", "--modules", "4", "-o", str(tmp_path / "x.toml"))
    assert r.exit_code == 1 and "--modules 4" in r.stderr


# ------------------------------------------------------------ canonical edge order
def _shuffled_toml(t: Topology, seed: int) -> str:
    edges = list(t.edges)
    random.Random(seed).shuffle(edges)
    lines = [f"modules = {t.modules}", "[nodes]"] + [f"{node_name(i)} = {b}" for i, b in enumerate(t.bases)]
    for e in edges:
        lines += ["[[edges]]", f'src = "{node_name(e.src)}"', f'dst = "{node_name(e.dst)}"', f"weight = {e.weight!r}"]
    return "\n".join(lines) + "\n"


def _phase(tmp_path: Path) -> Topology:
    f = tmp_path / "p.toml"
    assert run("topology", "phase", "--positive", "3", "-o", str(f)).exit_code == 0
    return load_topology(f)


def test_canonical_form_sorts_edges_by_dst_then_src(tmp_path: Path) -> None:
    t = _phase(tmp_path)
    keys = [(e.dst, e.src) for e in t.edges]
    assert keys == sorted(keys) and len(set(keys)) == len(keys)
    text = t.to_toml()
    dst_src = re.findall(r'src = "([LR]\d+)"\ndst = "([LR]\d+)"', text)
    idx = {node_name(i): i for i in range(t.nodes)}
    assert [(idx[d], idx[s]) for s, d in dst_src] == keys


def test_table_hash_does_not_depend_on_edge_order(tmp_path: Path) -> None:
    t = _phase(tmp_path)
    for seed in range(5):
        again = loads_topology(_shuffled_toml(t, seed))
        assert again.table_hash() == t.table_hash() and again.to_toml() == t.to_toml()
    reversed_edges = Topology(t.modules, t.bases, tuple(reversed(t.edges)))
    assert reversed_edges.table_hash() == t.table_hash() and reversed_edges == t


def test_a_different_graph_still_has_a_different_hash(tmp_path: Path) -> None:
    t = _phase(tmp_path)
    e = t.edges[0]
    changed = t.with_edges([Edge(e.src, e.dst, e.weight + 1.0), *t.edges[1:]])
    assert changed.table_hash() != t.table_hash()


def test_graphml_round_trip_keeps_the_hash(tmp_path: Path) -> None:
    src = tmp_path / "p.toml"
    assert run("topology", "phase", "--positive", "2", "--tick-ms", "50", "-o", str(src)).exit_code == 0
    assert run("topology", "export", str(src), "--graphml", str(tmp_path / "p.graphml")).exit_code == 0
    assert run("topology", "import", str(tmp_path / "p.graphml"), "-o", str(tmp_path / "back.toml")).exit_code == 0
    a, b = load_topology(src), load_topology(tmp_path / "back.toml")
    assert b.table_hash() == a.table_hash() and b.tick_ms == 50.0


def test_graphml_from_networkx_in_any_edge_order_gives_one_hash(tmp_path: Path) -> None:
    t = _phase(tmp_path)
    g = nx_io.to_networkx(t)
    shuffled = nx.DiGraph(**g.graph)
    shuffled.add_nodes_from(reversed(list(g.nodes(data=True))))
    shuffled.add_edges_from(reversed(list(g.edges(data=True))))
    nx.write_graphml(shuffled, tmp_path / "s.graphml")
    assert nx_io.read_graphml(tmp_path / "s.graphml").table_hash() == t.table_hash()


# ------------------------------------------------------------ node-link JSON
def test_node_link_json_round_trip_keeps_the_hash(tmp_path: Path) -> None:
    src = tmp_path / "p.toml"
    assert run("topology", "leader-follower", "--leader", "2", "-o", str(src)).exit_code == 0
    js = tmp_path / "p.json"
    assert run("topology", "export", str(src), "--node-link", str(js)).exit_code == 0
    g = nx.node_link_graph(json.loads(js.read_text()), edges="edges")  # networkx reads what we wrote
    assert g.is_directed() and g.number_of_edges() == len(load_topology(src).edges)
    r = run("topology", "import", str(js), "-o", str(tmp_path / "back.toml"))
    assert r.exit_code == 0, r.output
    assert load_topology(tmp_path / "back.toml").table_hash() == load_topology(src).table_hash()


def test_node_link_json_designed_in_networkx_imports(tmp_path: Path) -> None:
    g = nx.Graph(modules=3)  # undirected: each link becomes two directed edges
    g.add_edge("L0", "L1", weight=10.0)
    g.add_edge("R1", "R2", weight=-5.0)
    data = nx.node_link_data(g, edges="links")  # the key older networkx wrote
    (tmp_path / "g.json").write_text(json.dumps(data))
    r = run("topology", "import", str(tmp_path / "g.json"), "--base", "900", "-o", str(tmp_path / "g.toml"))
    assert r.exit_code == 0, r.output
    t = load_topology(tmp_path / "g.toml")
    assert t.modules == 3 and set(t.bases) == {900}
    assert sorted((node_name(e.src), node_name(e.dst), e.weight) for e in t.edges) == [
        ("L0", "L1", 10.0), ("L1", "L0", 10.0), ("R1", "R2", -5.0), ("R2", "R1", -5.0)]


@pytest.mark.parametrize("text, problem", [
    ("{not json", "not JSON"), ('{"nodes": []}', "no 'edges'"), ("[1, 2]", "expected an object"),
    ('{"nodes": [{"id": "X9"}], "edges": []}', "unknown node"),
])
def test_bad_node_link_json_is_a_one_line_error(tmp_path: Path, text: str, problem: str) -> None:
    (tmp_path / "bad.json").write_text(text)
    r = run("topology", "import", str(tmp_path / "bad.json"), "--base", "1000", "-o", str(tmp_path / "o.toml"),
            "--json")
    assert r.exit_code == 1 and problem in json.loads(r.stdout)["error"], r.output
    assert not (tmp_path / "o.toml").exists()


# ------------------------------------------------------------ edge lists need --modules and --base
def test_edge_list_import_documents_and_names_base(tmp_path: Path) -> None:
    help_text = one_line(run("topology", "import", "--help").stdout)
    assert "--base" in help_text and "required for an edge list" in help_text
    src = tmp_path / "c.toml"
    assert run("topology", "complete", "--modules", "3", "-o", str(src)).exit_code == 0
    assert run("topology", "export", str(src), "--edgelist", str(tmp_path / "c.edges")).exit_code == 0
    r = run("topology", "import", str(tmp_path / "c.edges"), "--modules", "3", "-o", str(tmp_path / "x.toml"))
    assert r.exit_code == 2 and "give --base" in r.stderr and "--modules" not in r.stderr.split("give")[-1]
    r = run("topology", "import", str(tmp_path / "c.edges"), "--modules", "3", "--base", "1000",
            "-o", str(tmp_path / "x.toml"))
    assert r.exit_code == 0 and load_topology(tmp_path / "x.toml").table_hash() == load_topology(src).table_hash()
