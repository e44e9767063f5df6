"""Topology families, the canonical form, natural frequencies and networkx I/O."""

from __future__ import annotations

import json
import math

import networkx as nx
import numpy as np
import pytest

from syncgraph.proto import generated as g
from syncgraph.topology import build_family, families, loads_topology, node_index, node_name
from syncgraph.topology.calibration import DEFAULT_CURVE, natural_frequencies
from syncgraph.topology.model import Edge, Topology
from syncgraph.topology import nx_io
from syncgraph.topology.report import describe, subgraph


def edge_map(t: Topology) -> dict[tuple[int, int], float]:
    return {(e.src, e.dst): e.weight for e in t.edges}


@pytest.mark.parametrize("n,k", [(7, 120.0), (9, 150.0)])
def test_complete_subgraphs_have_weight_k_over_n_on_every_ordered_pair(n: int, k: float) -> None:
    t = build_family("complete", modules=n, k=k)
    em = edge_map(t)
    assert len(t.edges) == 2 * n * (n - 1)
    for side in (0, 1):
        for a in range(n):
            for b in range(n):
                if a != b:
                    assert em[(2 * a + side, 2 * b + side)] == pytest.approx(k / n)
    assert not [e for e in t.edges if e.src % 2 != e.dst % 2]


@pytest.mark.parametrize("d", [3, 4, 5])
def test_regular_subgraphs_are_connected_d_regular_and_seeded(d: int) -> None:
    t = build_family("regular", modules=8, d=d, k=80.0, seed=4)
    for side in (0, 1):
        sg = subgraph(t, side)
        assert nx.is_connected(sg)
        assert {deg for _, deg in sg.degree()} == {d}
    assert all(e.weight == pytest.approx(80.0 / 8) for e in t.edges)
    again = build_family("regular", modules=8, d=d, k=80.0, seed=4)
    assert again.edges == t.edges
    other = [build_family("regular", modules=8, d=d, k=80.0, seed=s).edges for s in range(5, 10)]
    assert any(o != t.edges for o in other)


def test_regular_rejects_impossible_degree() -> None:
    with pytest.raises(Exception, match="modules\\*d must be even"):
        build_family("regular", modules=7, d=3)


@pytest.mark.parametrize("positive", [0, 2, 6])
def test_n_positive_links_are_undirected_signed_g_over_n(positive: int) -> None:
    t = build_family("phase", modules=9, k=150.0, g=90.0, total=6, positive=positive)
    inter = [e for e in t.edges if e.src % 2 != e.dst % 2]
    assert len(inter) == 12
    em = edge_map(t)
    for e in inter:
        assert em[(e.dst, e.src)] == e.weight
        assert abs(e.weight) == pytest.approx(90.0 / 9)
        assert e.src // 2 == e.dst // 2  # corresponding legs
    assert sum(1 for e in inter if e.weight > 0) == 2 * positive
    assert len({e.src // 2 for e in inter}) == 6


def test_leader_follower_structure() -> None:
    n, gg, leader = 5, 100.0, 0
    t = build_family("leader-follower", modules=n, g=gg, leader=leader)
    em = edge_map(t)
    w = gg / n
    ll, lr = 2 * leader, 2 * leader + 1
    assert em[(ll, lr)] == em[(lr, ll)] == pytest.approx(-w)
    for f in range(1, n):
        assert em[(ll, 2 * f)] == pytest.approx(w)
        assert em[(ll, 2 * f + 1)] == pytest.approx(-w)
        assert em[(lr, 2 * f + 1)] == pytest.approx(w)
        assert em[(lr, 2 * f)] == pytest.approx(-w)
    # Only the leader's legs are sources, and nothing points back at the leader except its own link.
    assert {e.src for e in t.edges} == {ll, lr}
    assert {e.dst for e in t.edges if e.dst in (ll, lr)} == {ll, lr}
    assert len(t.edges) == 2 + 4 * (n - 1)


def test_inter_shorthand_with_explicit_links_and_signs() -> None:
    t = loads_topology('modules = 3\nbase = 900\n[[inter]]\ng = 30\nlinks = [["L0", "R2"], ["R1", "L1"]]\n'
                       'signs = [1, -1]\n')
    em = edge_map(t)
    assert em[(node_index("L0", 3), node_index("R2", 3))] == pytest.approx(10.0)
    assert em[(node_index("R2", 3), node_index("L0", 3))] == pytest.approx(10.0)
    assert em[(node_index("L1", 3), node_index("R1", 3))] == pytest.approx(-10.0)
    assert len(t.edges) == 4


def test_canonical_form_round_trips_and_is_what_expand_prints() -> None:
    t = build_family("phase", modules=4, k=100.0, g=40.0, total=2, positive=1, tick_ms=50)
    text = t.to_toml()
    back = loads_topology(text)
    assert back == t
    assert back.tick_ms == 50
    assert back.to_toml() == text
    assert text.splitlines()[0] == "modules = 4"
    assert "tick_ms = 50" in text and "[nodes]" in text and "[[edges]]" in text
    d = t.to_dict()
    assert set(d["nodes"]) == {f"{s}{m}" for s in "LR" for m in range(4)}
    assert d["edges"][0].keys() == {"src", "dst", "weight"}


def test_shorthand_file_equals_family() -> None:
    text = "modules = 5\nbase = 1000\n[[complete]]\nk = 150\n[[n_positive]]\ntotal = 3\npositive = 1\ng = 60\n"
    assert loads_topology(text).edges == build_family("phase", modules=5, k=150.0, g=60.0, total=3,
                                                      positive=1).edges


def test_natural_frequencies_become_bases_through_the_curve(tmp_path) -> None:
    t = loads_topology("modules = 6\n[frequencies]\nmean_hz = 2.0\nstd_hz = 0.2\nseed = 3\n")
    f = natural_frequencies(12, 2.0, 0.2, 3)
    for i, b in enumerate(t.bases):
        assert abs(DEFAULT_CURVE.freq_hz(b) - f[i]) <= DEFAULT_CURVE.c1 / 2 + 1e-9
    # A calibration file per leg (a curve twice as steep for L0) changes only that leg.
    cal = {"legs": {"L0": {"c0": -4.0, "c1": 0.008, "c2": 0.0, "cmp_min": 500, "cmp_max": 2000}}}
    (tmp_path / "cal.json").write_text(json.dumps(cal))
    (tmp_path / "t.toml").write_text('modules = 6\n[frequencies]\nmean_hz = 2.0\nstd_hz = 0.2\nseed = 3\n'
                                     'calibration = "cal.json"\n')
    from syncgraph.topology import load_topology

    t2 = load_topology(tmp_path / "t.toml")
    assert t2.bases[1:] == t.bases[1:]
    assert abs((-4.0 + 0.008 * t2.bases[0]) - f[0]) <= 0.004 + 1e-9
    assert t2.bases[0] != t.bases[0]


def test_node_names_follow_the_wire_order() -> None:
    assert [node_name(i) for i in range(4)] == ["L0", "R0", "L1", "R1"]
    assert node_index("R3", 4) == 7
    with pytest.raises(ValueError, match="modules 0..3"):
        node_index("L4", 4)


def test_networkx_graphml_and_edgelist_round_trip(tmp_path) -> None:
    t = build_family("regular", modules=6, d=3, k=60.0, seed=2, tick_ms=40)
    nx_io.write_graphml(t, tmp_path / "t.graphml")
    gm = nx_io.read_graphml(tmp_path / "t.graphml")
    assert (gm.modules, gm.bases, gm.tick_ms, edge_map(gm)) == (t.modules, t.bases, t.tick_ms, edge_map(t))
    nx_io.write_edgelist(t, tmp_path / "t.edges")
    back = nx_io.read_edgelist(tmp_path / "t.edges", modules=6, base=1000)
    assert {(e.src, e.dst): round(e.weight, 9) for e in back.edges} == \
        {(e.src, e.dst): round(e.weight, 9) for e in t.edges}


def test_an_undirected_networkx_design_becomes_two_edges_per_link() -> None:
    ug = nx.Graph()
    ug.add_edge("L0", "L1", weight=5.0)
    ug.add_edge("L1", "R1", weight=-2.0)
    t = nx_io.from_networkx(ug, modules=2, base=800)
    assert edge_map(t) == {(0, 2): 5.0, (2, 0): 5.0, (2, 3): -2.0, (3, 2): -2.0}
    assert t.bases == (800,) * 4


def test_describe_reports_degrees_and_node_connectivity() -> None:
    t = build_family("complete", modules=5, k=100.0)
    d = describe(t)
    assert d["subgraphs"]["left"]["node_connectivity"] == 4
    assert d["subgraphs"]["right"]["degrees"] == [4]
    assert d["inter_edges"] == 0 and not d["weakly_connected"]
    assert all(n["in_degree"] == 4 and n["out_degree"] == 4 for n in d["node_list"])


def test_weights_keep_f32_precision_on_the_wire() -> None:
    t = Topology(1, (1000, 1000), (Edge(0, 1, 1.0 / 3.0),))
    from syncgraph.proto.table_blob import decode_table

    w = decode_table(t.to_blob()).edges[0][2]
    assert w == pytest.approx(1.0 / 3.0, rel=1e-7) and not math.isnan(w)
    assert t.table_hash() == t.table_hash()
    assert g.MAX_EDGES >= len(t.edges)
