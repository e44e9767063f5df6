"""Topology families of the paper, as edge lists in the canonical form.

The firmware knows only weighted directed edges; these builders are the one
place where k, g, signs and normalisation live. N is always the number of
modules, which is also the number of nodes in each subgraph, so

* a complete subgraph with coupling k has weight k/N on every directed edge
  (the paper's eq. 2; the j = i term of its sum is sin 0 = 0),
* a signed inter-subgraph link with strength g has weight +-g/N (eq. 3),
* an undirected link is two directed edges of the same weight.
"""

from __future__ import annotations

import random
from typing import Iterable, Literal, Sequence

import networkx as nx

from syncgraph.errors import TopologyError
from syncgraph.topology.model import Edge

Side = Literal["left", "right", "both"]
_SIDE_BITS = {"left": (0,), "right": (1,), "both": (0, 1)}


def _sides(side: str) -> tuple[int, ...]:
    try:
        return _SIDE_BITS[side]
    except KeyError:
        raise TopologyError(f"side must be left, right or both, got {side!r}") from None


def _undirected(a: int, b: int, w: float) -> list[Edge]:
    return [Edge(a, b, w), Edge(b, a, w)]


def complete(modules: int, k: float, side: Side = "both",
             members: Sequence[int] | None = None) -> list[Edge]:
    """All-to-all coupling inside a subgraph, weight k/N (eq. 2).

    Args:
        modules: N, the modules of the collective (the normaliser).
        k: intra-subgraph coupling strength in comparator units.
        side: which subgraph(s).
        members: modules taking part (default all).
    """
    mods = list(range(modules)) if members is None else list(members)
    w = k / modules
    return [Edge(2 * a + s, 2 * b + s, w) for s in _sides(side) for a in mods for b in mods if a != b]


def random_regular(modules: int, d: int, seed: int) -> nx.Graph:
    """A random connected d-regular graph on the modules, seeded, regenerated until connected.

    Raises:
        TopologyError: no such graph exists (d >= N, or N*d odd) or none was connected.
    """
    if not 0 < d < modules:
        raise TopologyError(f"d-regular needs 0 < d < modules, got d={d}, modules={modules}")
    if (modules * d) % 2:
        raise TopologyError(f"no {d}-regular graph on {modules} nodes: modules*d must be even")
    rng = random.Random(seed)
    for _ in range(1000):
        g = nx.random_regular_graph(d, modules, seed=rng.randrange(2**32))
        if nx.is_connected(g):
            return g
    raise TopologyError(f"no connected {d}-regular graph on {modules} nodes after 1000 draws")


def regular(modules: int, d: int, k: float, seed: int, side: Side = "both") -> list[Edge]:
    """Connected random d-regular subgraphs with weight k/N per directed edge.

    Each side draws its own graph (seeds ``seed`` and ``seed + 1``), as the paper
    initialised the left and right subgraphs independently.
    """
    edges: list[Edge] = []
    w = k / modules
    for s in _sides(side):
        g = random_regular(modules, d, seed + s)
        for a, b in sorted(g.edges()):
            edges += _undirected(2 * a + s, 2 * b + s, w)
    return edges


def graph_subgraph(modules: int, graph: nx.Graph, k: float, side: Side = "both") -> list[Edge]:
    """Couple each side along an arbitrary undirected graph on module indices, weight k/N."""
    edges: list[Edge] = []
    for s in _sides(side):
        for a, b in sorted((min(u, v), max(u, v)) for u, v in graph.edges()):
            edges += _undirected(2 * a + s, 2 * b + s, k / modules)
    return edges


def inter_links(modules: int, pairs: Iterable[tuple[int, int]], g: float,
                signs: Sequence[int] | int = 1) -> list[Edge]:
    """Signed undirected links L<a> <-> R<b> for each (a, b) in pairs, weight sign*g/N (eq. 3)."""
    pairs = list(pairs)
    sign_list = [signs] * len(pairs) if isinstance(signs, int) else list(signs)
    if len(sign_list) != len(pairs):
        raise TopologyError(f"{len(sign_list)} signs for {len(pairs)} inter links")
    edges: list[Edge] = []
    for (a, b), s in zip(pairs, sign_list):
        if s not in (1, -1):
            raise TopologyError(f"inter-link sign must be +1 or -1, got {s!r}")
        edges += _undirected(2 * a, 2 * b + 1, s * g / modules)
    return edges


def spread_modules(modules: int, count: int) -> list[int]:
    """``count`` distinct modules spread evenly over 0..modules-1 (deterministic)."""
    if not 0 <= count <= modules:
        raise TopologyError(f"cannot pick {count} inter links among {modules} modules (one per module)")
    return [int(i * modules // count) for i in range(count)] if count else []


def n_positive(modules: int, total: int, positive: int, g: float,
               members: Sequence[int] | None = None) -> list[Edge]:
    """``total`` corresponding-leg links L<m> <-> R<m>, the first ``positive`` of them positive.

    This is the paper's Fig. 2B: six links fixed, their signs switched one by one.
    Modules default to ``total`` spread evenly over the collective.
    """
    if not 0 <= positive <= total:
        raise TopologyError(f"positive must be in 0..{total}, got {positive}")
    mods = spread_modules(modules, total) if members is None else list(members)
    if len(mods) != total:
        raise TopologyError(f"{len(mods)} modules given for {total} inter links")
    signs = [1] * positive + [-1] * (total - positive)
    return inter_links(modules, [(m, m) for m in mods], g, signs)


def leader_follower(modules: int, g: float, leader: int = 0, leader_sign: int = -1) -> list[Edge]:
    """The paper's leader-follower comparison structure (last Results section).

    The leader's left leg couples +g/N to every follower's left leg and -g/N to its
    right leg; the leader's right leg +g/N to every right leg and -g/N to every
    left leg. Those edges point only towards the followers. The leader's own legs
    share one undirected inter link of sign ``leader_sign`` (-1: out of phase, the
    paper's target). No other links.
    """
    if not 0 <= leader < modules:
        raise TopologyError(f"leader {leader} is not a module (0..{modules - 1})")
    w = g / modules
    lead_l, lead_r = 2 * leader, 2 * leader + 1
    edges = _undirected(lead_l, lead_r, leader_sign * w)
    for f in range(modules):
        if f == leader:
            continue
        edges += [Edge(lead_l, 2 * f, w), Edge(lead_l, 2 * f + 1, -w),
                  Edge(lead_r, 2 * f + 1, w), Edge(lead_r, 2 * f, -w)]
    return edges
