"""networkx import and export, so a graph designed in networkx can be pushed.

A topology becomes a ``networkx.DiGraph`` whose nodes are the names ``L0``..``R{N-1}``
with attributes ``base`` (comparator), ``module`` and ``side``, and whose edges
carry ``weight``; the graph attribute ``modules`` (and ``tick_ms`` if set) keeps
the rest. The same layout is read back, from a graph object, an edge list file
(``src dst weight`` lines, as ``networkx.write_edgelist(g, path, data=["weight"])`` writes), GraphML or
networkx node-link JSON (``networkx.node_link_data``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import networkx as nx

from syncgraph.errors import TopologyError
from syncgraph.topology.loader import read_limited
from syncgraph.proto.generated import MAX_EDGES
from syncgraph.topology.model import Edge, Topology, node_index, node_name

MAX_JSON_BYTES = 256 * (MAX_EDGES + 1) + (1 << 20)
"""Node-link JSON is wordy (about 80 bytes an edge, more when indented); this is far above a full
table and still small enough that a wrong file cannot exhaust memory."""


def to_networkx(t: Topology) -> nx.DiGraph:
    """The topology as a directed graph with ``base`` on nodes and ``weight`` on edges."""
    g = nx.DiGraph(modules=t.modules)
    if t.tick_ms is not None:
        g.graph["tick_ms"] = t.tick_ms
    for i, b in enumerate(t.bases):
        g.add_node(node_name(i), base=int(b), module=i // 2, side="left" if i % 2 == 0 else "right")
    for e in t.edges:
        g.add_edge(node_name(e.src), node_name(e.dst), weight=float(e.weight))
    return g


def from_networkx(g: nx.Graph, modules: int | None = None, base: int | None = None,
                  source: str = "<networkx>") -> Topology:
    """Build a topology from a graph whose nodes are named L<m>/R<m>.

    An undirected graph gives two directed edges per link. Node attribute ``base``
    sets comparators; nodes without it use ``base``. ``modules`` defaults to the
    graph attribute, else to one more than the highest module named.
    """
    if modules is None:
        modules = g.graph.get("modules")
    if modules is None:
        idx = [_index(n, 10**6, source) for n in g.nodes]
        modules = max(idx) // 2 + 1 if idx else 0
    modules = int(modules)
    bases: list[int | None] = [base] * (2 * modules)
    for n, data in g.nodes(data=True):
        i = _index(n, modules, source)
        if "base" in data:
            bases[i] = int(data["base"])
    missing = [node_name(i) for i, b in enumerate(bases) if b is None]
    if missing:
        raise TopologyError(f"no base comparator for {', '.join(missing[:8])} (give a node attribute "
                            "'base' or a default base)", source=source, path="nodes")
    edges = []
    pairs = list(g.edges(data=True))
    for u, v, data in pairs:
        if "weight" not in data:
            raise TopologyError(f"edge {u} -> {v} has no 'weight' attribute", source=source, path="edges")
        w = float(data["weight"])
        a, b = _index(u, modules, source), _index(v, modules, source)
        edges.append(Edge(a, b, w))
        if not g.is_directed():
            edges.append(Edge(b, a, w))
    tick = g.graph.get("tick_ms")
    return Topology(modules, tuple(int(b) for b in bases), tuple(edges),  # type: ignore[arg-type]
                    None if tick is None else float(tick), source)


def _index(name: object, modules: int, source: str) -> int:
    try:
        return node_index(str(name), modules)
    except ValueError as e:
        raise TopologyError(str(e), source=source, path="nodes") from None


def write_edgelist(t: Topology, path: str | Path) -> None:
    """Write the edges as a networkx edge list (bases are not part of this format)."""
    nx.write_edgelist(to_networkx(t), str(path), data=["weight"])


def read_edgelist(path: str | Path, modules: int, base: int) -> Topology:
    """Read a networkx edge list of ``src dst weight`` lines into a topology."""
    try:
        g = nx.read_edgelist(str(path), create_using=nx.DiGraph, data=[("weight", float)])
    except (OSError, TypeError, ValueError, IndexError) as e:
        raise TopologyError(f"not a 'src dst weight' edge list: {e}", source=str(path)) from None
    return from_networkx(g, modules=modules, base=base, source=str(path))


def write_graphml(t: Topology, path: str | Path) -> None:
    """Write the whole topology (bases, weights, modules, tick) as GraphML."""
    nx.write_graphml(to_networkx(t), str(path))


def read_graphml(path: str | Path, base: int | None = None) -> Topology:
    """Read GraphML written by :func:`write_graphml` or by any networkx user."""
    try:
        g = nx.read_graphml(str(path))
    except Exception as e:  # networkx raises many types for malformed XML
        raise TopologyError(f"not readable GraphML: {e}", source=str(path)) from None
    return from_networkx(g, base=base, source=str(path))


def _node_link_key(call: Any, *args: Any, key: str) -> Any:
    """Call a networkx node-link function naming the edge list ``key``.

    networkx 3.4 renamed that argument from ``link`` to ``edges`` (and 3.6 made ``"edges"`` the
    default), so the spelling the installed version knows is tried first.
    """
    try:
        return call(*args, edges=key)
    except TypeError:
        return call(*args, link=key)


def write_node_link(t: Topology, path: str | Path) -> None:
    """Write the whole topology as networkx node-link JSON (edge list under ``"edges"``)."""
    data = _node_link_key(nx.node_link_data, to_networkx(t), key="edges")
    Path(path).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")


def read_node_link(path: str | Path, base: int | None = None) -> Topology:
    """Read networkx node-link JSON; the edge list may be under ``"edges"`` or (older networkx) ``"links"``."""
    p = Path(path)
    raw = read_limited(p, MAX_JSON_BYTES, TopologyError)
    try:
        data = json.loads(raw)
    except (ValueError, UnicodeDecodeError) as e:
        raise TopologyError(f"not JSON: {e}", source=str(p)) from None
    if not isinstance(data, dict) or not isinstance(data.get("nodes"), list):
        raise TopologyError("not networkx node-link JSON: expected an object with a 'nodes' list", source=str(p))
    key = "edges" if "edges" in data else "links" if "links" in data else None
    if key is None:
        raise TopologyError("not networkx node-link JSON: no 'edges' (or 'links') list", source=str(p))
    try:
        g = _node_link_key(nx.node_link_graph, data, key=key)
    except (KeyError, TypeError, ValueError, nx.NetworkXError) as e:
        raise TopologyError(f"not networkx node-link JSON: {type(e).__name__} {e}", source=str(p)) from None
    return from_networkx(g, base=base, source=str(p))
