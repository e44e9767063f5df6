"""The canonical topology: modules, base comparators and weighted directed edges.

A :class:`Topology` is always valid: its constructor checks every fact the
device would check (capacities, comparator range, node names, duplicate edges,
finite weights), so an object that exists can be pushed. Nodes are numbered as
on the wire, ``node = 2 * module + side`` (side 0 = left ``L<m>``, 1 = right
``R<m>``).
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass, field
from typing import Iterable, Sequence

from syncgraph.errors import TopologyError
from syncgraph.proto.generated import (
    MAX_ABS_WEIGHT,
    MAX_EDGES,
    MAX_MODULES,
    TICK_MAX_US,
    TICK_MIN_US,
    TOP,
)
from syncgraph.proto import table_blob

FLOAT32_MIN_NORMAL = 1.1754943508222875e-38
"""Smallest normal float32: weights travel as f32, and a smaller one arrives as 0 or a subnormal."""

_NAME = re.compile(r"^([LR])(0|[1-9][0-9]{0,8})$")  # bounded: int() of a 5000-digit name would raise


def node_index(name: str, modules: int) -> int:
    """Return the wire index of node ``name`` (``L3`` -> 6, ``R3`` -> 7).

    Raises:
        ValueError: the name is malformed or names a module outside 0..modules-1.
    """
    m = _NAME.fullmatch(name) if isinstance(name, str) else None
    shown = repr(name) if len(repr(name)) <= 40 else repr(name)[:37] + "..."
    if m is None:
        raise ValueError(f"unknown node {shown}: node names are L<m> or R<m>")
    module = int(m.group(2))
    if module >= modules:
        raise ValueError(f"unknown node {shown}: the topology has modules 0..{modules - 1}")
    return 2 * module + (0 if m.group(1) == "L" else 1)


def node_name(index: int) -> str:
    """Return the name of wire node ``index`` (6 -> ``L3``, 7 -> ``R3``)."""
    return f"{'LR'[index % 2]}{index // 2}"


def node_names(modules: int, *, grouped: bool = False) -> list[str]:
    """Names of every node, in wire order, or left subgraph then right if ``grouped``."""
    if grouped:
        return [f"L{m}" for m in range(modules)] + [f"R{m}" for m in range(modules)]
    return [node_name(i) for i in range(2 * modules)]


@dataclass(frozen=True)
class Edge:
    """Directed edge: ``weight * sin(theta_src - theta_dst)`` is added to dst's comparator."""

    src: int
    dst: int
    weight: float


def canonical_edge_order(e: Edge) -> tuple[int, int]:
    """Sort key of the canonical form: by destination, then source.

    One order for one graph, so the table hash (a CRC of the blob) does not depend on the order in
    which a file, a family or a GraphML reader happened to list the edges. Destination first because
    the device groups edges by destination, and keeps the blob's order within a group, so the terms
    of each leg's coupling sum are also added in one fixed order.
    """
    return (e.dst, e.src)


@dataclass(frozen=True)
class Topology:
    """A validated graph table ready to push.

    Attributes:
        modules: modules in the collective (nodes = 2 * modules).
        bases: base comparator per node, in wire order.
        edges: directed weighted edges, kept sorted by (dst, src) whatever order they were given in.
        tick_ms: control tick applied together with the table, or None to keep the device's.
        source: where it came from (file name), used in messages.
    """

    modules: int
    bases: tuple[int, ...]
    edges: tuple[Edge, ...] = ()
    tick_ms: float | None = None
    source: str = field(default="<topology>", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bases", tuple(self.bases))
        object.__setattr__(self, "edges", tuple(self.edges))
        _check(self)  # before sorting, so a message's edges[k] is the k-th edge as given
        object.__setattr__(self, "edges", tuple(sorted(self.edges, key=canonical_edge_order)))

    # ------------------------------------------------------------ derived facts
    @property
    def nodes(self) -> int:
        """Number of nodes (legs)."""
        return 2 * self.modules

    @property
    def tick_period_us(self) -> int:
        """Tick period for the table blob; 0 means keep the device's current one."""
        return 0 if self.tick_ms is None else int(round(self.tick_ms * 1000.0))

    def with_edges(self, edges: Iterable[Edge]) -> "Topology":
        """Copy with another edge set (validated)."""
        return Topology(self.modules, self.bases, tuple(edges), self.tick_ms, self.source)

    def with_bases(self, bases: Sequence[int]) -> "Topology":
        """Copy with other base comparators (validated)."""
        return Topology(self.modules, tuple(bases), self.edges, self.tick_ms, self.source)

    def to_blob(self) -> bytes:
        """Encode as the graph-table blob the device receives."""

        return table_blob.encode_table(self.modules, self.tick_period_us, list(self.bases),
                            [(e.src, e.dst, float(e.weight)) for e in self.edges])

    def table_hash(self) -> int:
        """CRC-32C of :meth:`to_blob`, as reported by the device in telemetry."""

        return int(table_blob.table_hash(self.to_blob()))

    def to_dict(self) -> dict:
        """The canonical form as plain data (what the TOML file holds)."""
        out: dict = {"modules": self.modules}
        if self.tick_ms is not None:
            out["tick_ms"] = self.tick_ms
        out["nodes"] = {node_name(i): int(b) for i, b in enumerate(self.bases)}
        out["edges"] = [{"src": node_name(e.src), "dst": node_name(e.dst), "weight": float(e.weight)}
                        for e in self.edges]
        return out

    def to_toml(self) -> str:
        """The canonical TOML text that ``syncgraph topology expand`` prints."""
        lines = [f"modules = {self.modules}"]
        if self.tick_ms is not None:
            lines.append(f"tick_ms = {_num(self.tick_ms)}")
        lines += ["", "[nodes]"]
        lines += [f"{node_name(i)} = {int(b)}" for i, b in enumerate(self.bases)]
        for e in self.edges:
            lines += ["", "[[edges]]", f'src = "{node_name(e.src)}"', f'dst = "{node_name(e.dst)}"',
                      f"weight = {_num(e.weight)}"]
        return "\n".join(lines) + "\n"


def _num(x: float) -> str:
    """TOML number that round-trips exactly (repr of a float, ints kept as ints)."""
    if float(x).is_integer() and abs(x) < 2**53:
        return f"{float(x):.1f}"
    return repr(float(x))


def finite_float(v: object) -> float | None:
    """``float(v)`` for a finite int/float (not bool); None otherwise, also for ints beyond float range."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        f = float(v)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _brief(v: object) -> str:
    """A short repr for messages (huge ints and long strings clipped)."""
    try:
        r = repr(v)
    except ValueError:  # int with more than 4300 digits
        return "<huge integer>"
    return r if len(r) <= 40 else r[:37] + "..."


def _check(t: Topology) -> None:
    """Raise TopologyError for anything the device would reject."""
    src = t.source
    if isinstance(t.modules, bool) or not isinstance(t.modules, int):
        raise TopologyError(f"must be an integer, got {type(t.modules).__name__}", source=src, path="modules")
    if not 1 <= t.modules <= MAX_MODULES:
        raise TopologyError(f"capacity exceeded: {_brief(t.modules)} modules, the device holds 1..{MAX_MODULES}",
                            source=src, path="modules")
    if t.tick_ms is not None:
        ms = finite_float(t.tick_ms)
        if ms is None:
            raise TopologyError(f"must be a finite number of milliseconds, got {_brief(t.tick_ms)}",
                                source=src, path="tick_ms")
        us_f = ms * 1000.0  # compared before rounding: round(inf) would raise
        if not (math.isfinite(us_f) and TICK_MIN_US <= round(us_f) <= TICK_MAX_US):
            raise TopologyError(f"{_brief(t.tick_ms)} ms is outside {TICK_MIN_US / 1000:g}..{TICK_MAX_US / 1000:g} ms",
                                source=src, path="tick_ms")
    if len(t.bases) != t.nodes:
        raise TopologyError(f"{len(t.bases)} base comparators for {t.nodes} nodes", source=src, path="nodes")
    for i, b in enumerate(t.bases):
        path = f"nodes.{node_name(i)}"
        if isinstance(b, bool) or not isinstance(b, int):
            raise TopologyError(f"comparator must be an integer, got {_brief(b)}", source=src, path=path)
        if not 0 <= b <= TOP:
            b = _brief(b)  # type: ignore[assignment]
            raise TopologyError(f"comparator {b} outside 0..{TOP}", source=src, path=path)
    if len(t.edges) > MAX_EDGES:
        raise TopologyError(f"capacity exceeded: {len(t.edges)} edges, the device holds {MAX_EDGES}",
                            source=src, path="edges")
    seen: dict[tuple[int, int], int] = {}
    for k, e in enumerate(t.edges):
        path = f"edges[{k}]"
        for end in ("src", "dst"):
            v = getattr(e, end)
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < t.nodes:
                raise TopologyError(f"unknown node {v!r} (nodes are 0..{t.nodes - 1})", source=src,
                                    path=f"{path}.{end}")
        if e.src == e.dst:
            raise TopologyError(f"self-loop {node_name(e.src)} -> {node_name(e.dst)}", source=src, path=path)
        w = finite_float(e.weight)
        if w is None:
            raise TopologyError(f"weight must be a finite number, got {_brief(e.weight)}", source=src,
                                path=f"{path}.weight")
        if abs(w) > MAX_ABS_WEIGHT:  # repr: the exact value, so 100000.001 is not shown as 100000
            raise TopologyError(f"|weight| {abs(w)!r} exceeds {MAX_ABS_WEIGHT}", source=src, path=f"{path}.weight")
        if w != 0 and abs(w) < FLOAT32_MIN_NORMAL:
            wire = struct.unpack("<f", struct.pack("<f", w))[0]
            raise TopologyError(f"weight {w!r} is too small for the wire's 32-bit float: it would arrive as "
                                f"{wire!r}; write 0 for no coupling, or at least {FLOAT32_MIN_NORMAL:.3g}",
                                source=src, path=f"{path}.weight")
        key = (e.src, e.dst)
        if key in seen:
            raise TopologyError(f"duplicate edge {node_name(e.src)} -> {node_name(e.dst)} "
                                f"(also edges[{seen[key]}])", source=src, path=path)
        seen[key] = k
