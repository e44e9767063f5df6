"""Facts about a topology for ``syncgraph topology show``: degrees and connectivity."""

from __future__ import annotations

from typing import Any

import networkx as nx

from syncgraph.topology.model import Topology, node_name


def subgraph(t: Topology, side: int) -> nx.Graph:
    """Undirected graph of the edges inside one side (0 left, 1 right), on module indices."""
    g = nx.Graph()
    g.add_nodes_from(range(t.modules))
    for e in t.edges:
        if e.src % 2 == side and e.dst % 2 == side:
            g.add_edge(e.src // 2, e.dst // 2)
    return g


def describe(t: Topology) -> dict[str, Any]:
    """Nodes, edges, per-node in/out degree, and connectivity of each subgraph and the whole."""
    d = nx.DiGraph()
    d.add_nodes_from(range(t.nodes))
    for e in t.edges:
        d.add_edge(e.src, e.dst, weight=e.weight)
    nodes = [{"node": node_name(i), "base": int(t.bases[i]), "in_degree": d.in_degree(i),
              "out_degree": d.out_degree(i)} for i in range(t.nodes)]
    subs: dict[str, Any] = {}
    for side, name in ((0, "left"), (1, "right")):
        g = subgraph(t, side)
        connected = t.modules == 1 or nx.is_connected(g)
        subs[name] = {
            "edges": sum(1 for e in t.edges if e.src % 2 == side and e.dst % 2 == side),
            "connected": connected,
            "node_connectivity": int(nx.node_connectivity(g)) if t.modules > 1 else 0,
            "degrees": sorted({int(x) for _, x in g.degree()}),
        }
    inter = [e for e in t.edges if e.src % 2 != e.dst % 2]
    return {
        "modules": t.modules,
        "nodes": t.nodes,
        "tick_ms": t.tick_ms,
        "edges": len(t.edges),
        "inter_edges": len(inter),
        "inter_positive": sum(1 for e in inter if e.weight > 0),
        "inter_negative": sum(1 for e in inter if e.weight < 0),
        "weakly_connected": nx.is_weakly_connected(d),
        "strongly_connected": nx.is_strongly_connected(d),
        "subgraphs": subs,
        "node_list": nodes,
    }
