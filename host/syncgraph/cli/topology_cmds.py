"""``syncgraph topology``: write family files, expand shorthands, show facts, networkx I/O."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import click
from click.core import ParameterSource

from syncgraph.cli.common import emit_json, json_option, out
from syncgraph.proto import generated as g
from syncgraph.topology import nx_io
from syncgraph.errors import TopologyError
from syncgraph.topology.build import DEFAULTS, FAMILIES, build_family
from syncgraph.topology.loader import load_topology
from syncgraph.topology.model import node_name
from syncgraph.topology.report import describe


@click.group()
def topology() -> None:
    """Write, expand, inspect and convert topology files (offline).

    `syncgraph topology NAME [options] -o FILE` writes family NAME in canonical form.
    """


# Which options feed each part of a family's shorthand document, so an error found while expanding
# it names what the user typed (--total) rather than where it landed (n_positive[0]).
_OPTIONS_OF_PART: dict[str, tuple[str, ...]] = {
    "modules": ("modules",), "tick_ms": ("tick_ms",), "base": ("base",), "nodes": ("base", "mean_hz"),
    "frequencies": ("mean_hz", "std_hz", "freq_seed", "calibration"),
    "complete": ("k", "modules"), "regular": ("d", "modules"), "n_positive": ("total", "positive", "modules"),
    "leader_follower": ("leader", "modules"), "edges": ("k", "g", "modules"),
}
_FIELD_OPTION = {"seed": "seed", "d": "d", "k": "k", "g": "g", "total": "total", "positive": "positive",
                 "leader": "leader", "leader_sign": "leader_sign", "mean_hz": "mean_hz", "std_hz": "std_hz",
                 "calibration": "calibration"}


def _flag(key: str) -> str:
    return "--" + key.replace("_", "-")


def _options_named(error: TopologyError, given: dict[str, Any], used: dict[str, Any]) -> str:
    """``--d 3 --modules 7``: the options behind the part of the document ``error`` points at.

    Those the user typed; if none of them was typed, the defaults that caused it, marked so.
    """
    path = error.path or ""
    part = re.split(r"[\[.]", path, maxsplit=1)[0]
    field = path.rsplit(".", 1)[-1] if "." in path else ""
    keys = (_FIELD_OPTION[field],) if field in _FIELD_OPTION else _OPTIONS_OF_PART.get(part, ())
    keys = tuple(k for k in keys if used.get(k) is not None)
    typed = [k for k in keys if k in given]
    if typed:
        return " ".join(f"{_flag(k)} {used[k]}" for k in typed)
    return " ".join(f"{_flag(k)} {used[k]} (default)" for k in keys)


def _family_command(name: str, doc: str, extra: list[str]) -> click.Command:
    d = DEFAULTS
    opts = {
        "k": click.option("--k", type=float, default=d["k"], show_default=True,
                          help="intra-subgraph coupling (weights k/N)"),
        "g": click.option("--g", "g_", type=float, default=d["g"], show_default=True,
                          help="inter-link strength (weights g/N)"),
        "d": click.option("--d", type=int, default=d["d"], show_default=True,
                          help="degree of each subgraph; modules * d must be even (the paper's 3 fits an even "
                               "module count, 4 fits any count from 5)"),
        "total": click.option("--total", type=int, default=d["total"], show_default=True,
                              help="inter links (one per module, L<m>-R<m>)"),
        "positive": click.option("--positive", type=int, default=d["positive"], show_default=True,
                                 help="how many of them positive"),
        "leader": click.option("--leader", type=int, default=d["leader"], show_default=True, help="leader module"),
        "leader_sign": click.option("--leader-sign", type=click.Choice(["1", "-1"]), default=str(d["leader_sign"]),
                                    show_default=True, help="sign of the leader's own inter link"),
    }

    def cmd(**o: Any) -> None:
        ctx = click.get_current_context()
        target: Path = o.pop("out_file")
        as_json = o.pop("as_json")
        if "g_" in o:
            o["g"] = o.pop("g_")
        if o.get("leader_sign") is not None:
            o["leader_sign"] = int(o["leader_sign"])
        given = {k for k in o if ctx.get_parameter_source("g_" if k == "g" else k) == ParameterSource.COMMANDLINE}
        try:
            t = build_family(name, **o)
        except TopologyError as e:
            named = _options_named(e, given, {**o, "freq_seed": o.get("freq_seed")})
            raise TopologyError(f"{named}: {e.problem}" if named else e.problem,
                                source=f"syncgraph topology {name}") from None
        target.write_text(f"# syncgraph topology: family {name}\n" + t.to_toml(), encoding="utf-8")
        res = {"file": str(target), "family": name, "modules": t.modules, "edges": len(t.edges)}
        emit_json(res) if as_json else out.print(f"wrote {target}: {t.modules} modules, {len(t.edges)} edges")

    cmd.__doc__ = doc
    shown = [  # --help lists them in this order
        click.option("-o", "--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), required=True,
                     help="topology file to write"),
        click.option("--modules", type=click.IntRange(1, g.MAX_MODULES), default=d["modules"], show_default=True,
                     help="modules N"),
        *(opts[key] for key in extra),
        click.option("--seed", type=int, default=d["seed"], show_default=True, help="seed of random choices"),
        click.option("--base", type=click.IntRange(0, g.TOP), default=d["base"], show_default=True,
                     help="base comparator of every node (unused with --mean-hz)"),
        click.option("--mean-hz", type=float, help="natural frequencies: mean (instead of --base)"),
        click.option("--std-hz", type=float, default=d["std_hz"], show_default=True,
                     help="natural frequencies: standard deviation"),
        click.option("--freq-seed", type=int, show_default="--seed", help="natural frequencies: seed"),
        click.option("--calibration", type=click.Path(dir_okay=False), help="host calibration file for frequencies"),
        click.option("--tick-ms", type=float, show_default="keep the device's", help="control tick applied with the table"),
        json_option,
    ]
    f: Any = cmd
    for option in reversed(shown):
        f = option(f)
    return click.command(name)(f)


def _register() -> None:
    extra = {"complete": ["k"], "regular": ["d", "k"], "phase": ["k", "g", "total", "positive"],
             "leader-follower": ["g", "leader", "leader_sign"]}
    for name, (doc, _) in FAMILIES.items():
        topology.add_command(_family_command(name, f"Write family {name}: {doc}.", extra[name]))


_register()


@topology.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), help="write instead of print")
def expand(file: Path, out_file: Path | None) -> None:
    """Validate FILE and print its canonical form (every shorthand expanded)."""

    text = load_topology(file).to_toml()
    if out_file:
        out_file.write_text(text, encoding="utf-8")
    else:
        click.echo(text, nl=False)


@topology.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--edges/--no-edges", default=False, help="also list every edge")
@json_option
def show(file: Path, edges: bool, as_json: bool) -> None:
    """Nodes, edges, degrees, connectivity and node connectivity of each subgraph of FILE."""

    t = load_topology(file)
    d = describe(t)
    d["table_hash"] = f"0x{t.table_hash():08X}"
    d["edge_list"] = [{"src": node_name(e.src), "dst": node_name(e.dst), "weight": e.weight} for e in t.edges]
    if as_json:
        emit_json(d)
        return
    tick = ("tick left as the device has it" if t.tick_ms is None
            else f"tick {repr(float(t.tick_ms)).removesuffix('.0')} ms")
    out.print(f"{file}: {t.modules} modules, {t.nodes} nodes, {len(t.edges)} directed edges, {tick}, "
              f"table hash {d['table_hash']}")
    out.print(f"inter-subgraph edges: {d['inter_edges']} ({d['inter_positive']} positive, "
              f"{d['inter_negative']} negative); weakly connected: {d['weakly_connected']}, "
              f"strongly connected: {d['strongly_connected']}")
    for side, s in d["subgraphs"].items():
        out.print(f"{side:5} subgraph: {s['edges']} edges, degrees {s['degrees']}, connected {s['connected']}, "
                  f"node connectivity {s['node_connectivity']}")
    out.print("node  base  in  out")
    for n in d["node_list"]:
        out.print(f"{n['node']:4} {n['base']:5} {n['in_degree']:3} {n['out_degree']:4}")
    if edges:
        for e in d["edge_list"]:
            out.print(f"{e['src']} -> {e['dst']}  {e['weight']:+.6g}")


@topology.command("export")
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--graphml", type=click.Path(dir_okay=False, path_type=Path), help="write GraphML")
@click.option("--node-link", "node_link", type=click.Path(dir_okay=False, path_type=Path),
              help="write networkx node-link JSON, FILE.json (networkx.node_link_graph reads it)")
@click.option("--edgelist", type=click.Path(dir_okay=False, path_type=Path),
              help="write a networkx edge list (edges and weights only: no bases, no module count)")
@json_option
def export_cmd(file: Path, graphml: Path | None, node_link: Path | None, edgelist: Path | None,
               as_json: bool) -> None:
    """Write FILE as GraphML, networkx node-link JSON and/or a networkx edge list.

    GraphML and node-link JSON keep everything (bases, modules, tick) and import back to the
    same table hash; an edge list keeps only the edges.
    """

    if not graphml and not node_link and not edgelist:
        raise click.UsageError("give --graphml, --node-link and/or --edgelist")
    t = load_topology(file)
    written = []
    for target, write in ((graphml, nx_io.write_graphml), (node_link, nx_io.write_node_link),
                          (edgelist, nx_io.write_edgelist)):
        if target:
            write(t, target)
            written.append(str(target))
            if not as_json:
                out.print(f"wrote {target}")
    if as_json:
        emit_json({"files": written, "table_hash": f"0x{t.table_hash():08X}"})


@topology.command("import")
@click.argument("source", type=click.Path(dir_okay=False, exists=True, path_type=Path))
@click.option("-o", "--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="topology file to write")
@click.option("--modules", type=click.IntRange(1, g.MAX_MODULES),
              help="modules; required for an edge list, which does not record it")
@click.option("--base", type=click.IntRange(0, g.TOP), default=None,
              help="base comparator of nodes without one; required for an edge list, which has no node data")
@json_option
def import_cmd(source: Path, out_file: Path, modules: int | None, base: int | None, as_json: bool) -> None:
    """Convert SOURCE to a topology file, by its extension.

    \b
    .graphml / .xml   GraphML (what `topology export --graphml` writes)
    .json             networkx node-link JSON (`topology export --node-link`)
    anything else     a networkx edge list of "src dst weight" lines (what
                      `topology export --edgelist` writes): it holds no
                      module count and no bases, so it needs --modules and --base
    Nodes are named L<m>/R<m>; every edge needs a weight.
    """

    suffix = source.suffix.lower()
    if suffix in (".graphml", ".xml"):
        t = nx_io.read_graphml(source, base=base)
    elif suffix == ".json":
        t = nx_io.read_node_link(source, base=base)
    else:
        missing = [flag for flag, v in (("--modules", modules), ("--base", base)) if v is None]
        if missing:
            raise click.UsageError(f"{source} is read as an edge list (it is not .graphml, .xml or .json), which "
                                   f"holds no module count or base comparators: give {' and '.join(missing)}")
        t = nx_io.read_edgelist(source, modules, base)
    out_file.write_text(t.to_toml(), encoding="utf-8")
    res = {"file": str(out_file), "modules": t.modules, "edges": len(t.edges), "table_hash": f"0x{t.table_hash():08X}"}
    emit_json(res) if as_json else out.print(
        f"wrote {out_file}: {t.modules} modules, {len(t.edges)} edges, table hash {res['table_hash']}")
