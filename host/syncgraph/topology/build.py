"""Named topology families for ``syncgraph topology NAME`` and for Python callers.

Each family is written as a shorthand document and expanded by the loader, so a
family and the same shorthand typed into a file give the identical table.
"""

from __future__ import annotations

from typing import Any, Callable

from syncgraph.errors import TopologyError
from syncgraph.topology.loader import from_dict
from syncgraph.topology.model import Topology


def _complete(o: dict[str, Any]) -> dict[str, Any]:
    return {"complete": [{"k": o["k"]}]}


def _regular(o: dict[str, Any]) -> dict[str, Any]:
    return {"regular": [{"d": o["d"], "k": o["k"], "seed": o["seed"]}]}


def _phase(o: dict[str, Any]) -> dict[str, Any]:
    return {"complete": [{"k": o["k"]}],
            "n_positive": [{"total": o["total"], "positive": o["positive"], "g": o["g"]}]}


def _leader_follower(o: dict[str, Any]) -> dict[str, Any]:
    return {"leader_follower": {"g": o["g"], "leader": o["leader"], "leader_sign": o["leader_sign"]}}


FAMILIES: dict[str, tuple[str, Callable[[dict[str, Any]], dict[str, Any]]]] = {
    "complete": ("all-to-all left and right subgraphs, weight k/N (eq. 2)", _complete),
    "regular": ("random connected d-regular subgraphs, weight k/N", _regular),
    "phase": ("complete subgraphs plus `total` signed L<m>-R<m> links, `positive` of them positive "
              "(eq. 3, Fig. 2B)", _phase),
    "leader-follower": ("robot `leader` drives the others through directed signed links", _leader_follower),
}

DEFAULTS: dict[str, Any] = {"modules": 9, "k": 150.0, "g": 60.0, "d": 4, "seed": 1, "total": 6,
                            "positive": 0, "leader": 0, "leader_sign": -1, "base": 1000, "std_hz": 0.2}
"""What every family uses for an option not given. ``d`` is 4, not the paper's 3: a d-regular graph
needs modules * d even, so an odd degree fails on the default 9 modules (and on every odd count),
while 4 works for any count from 5 up."""


def family_document(name: str, **options: Any) -> dict[str, Any]:
    """The shorthand document of family ``name`` with ``options`` over :data:`DEFAULTS`.

    Options: modules, k, g, d, seed, total, positive, leader, leader_sign, base,
    tick_ms, and mean_hz/std_hz/freq_seed/calibration for natural frequencies.
    """

    if name not in FAMILIES:
        raise TopologyError(f"unknown family {name!r} (known: {', '.join(FAMILIES)})")
    o = dict(DEFAULTS)
    o.update({k: v for k, v in options.items() if v is not None})
    doc: dict[str, Any] = {"modules": o["modules"]}
    if o.get("tick_ms") is not None:
        doc["tick_ms"] = o["tick_ms"]
    if o.get("mean_hz") is not None:
        freq = {"mean_hz": o["mean_hz"], "std_hz": o["std_hz"], "seed": o.get("freq_seed", o["seed"])}
        if o.get("calibration"):
            freq["calibration"] = str(o["calibration"])
        doc["frequencies"] = freq
    else:
        doc["base"] = o["base"]
    doc.update(FAMILIES[name][1](o))
    return doc


def build_family(name: str, **options: Any) -> Topology:
    """Build family ``name`` (see :data:`FAMILIES`) as a canonical :class:`Topology`."""
    return from_dict(family_document(name, **options), source=f"<family {name}>")
