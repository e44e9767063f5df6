"""``syncgraph topology``: write family files, expand shorthands, show facts, networkx I/O."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from syncgraph.cli.common import emit_json, json_option, out
from syncgraph.proto import generated as g
from syncgraph.topology import nx_io
from syncgraph.topology.build import FAMILIES, build_family
from syncgraph.topology.loader import load_topology
from syncgraph.topology.model import node_name
from syncgraph.topology.report import describe


@click.group()
def topology() -> None:
    """Write, expand, inspect and convert topology files (offline).

    `syncgraph topology NAME [options] -o FILE` writes family NAME in canonical form.
    """


def _family_command(name: str, doc: str, extra: list[str]) -> click.Command:
    opts = {
        "k": click.option("--k", type=float, help="intra-subgraph coupling (weights k/N)"),
        "g": click.option("--g", "g_", type=float, help="inter-link strength (weights g/N)"),
        "d": click.option("--d", type=int, help="degree of each subgraph"),
        "total": click.option("--total", type=int, help="inter links (one per module, L<m>-R<m>)"),
        "positive": click.option("--positive", type=int, help="how many of them positive"),
        "leader": click.option("--leader", type=int, help="leader module"),
        "leader_sign": click.option("--leader-sign", type=click.Choice(["1", "-1"]),
                                    help="sign of the leader's own inter link"),
    }

    def cmd(**o: Any) -> None:
        target: Path = o.pop("out_file")
        as_json = o.pop("as_json")
        if "g_" in o:
            o["g"] = o.pop("g_")
        if o.get("leader_sign") is not None:
            o["leader_sign"] = int(o["leader_sign"])
        t = build_family(name, **o)
        target.write_text(f"# syncgraph topology: family {name}\n" + t.to_toml(), encoding="utf-8")
        res = {"file": str(target), "family": name, "modules": t.modules, "edges": len(t.edges)}
        emit_json(res) if as_json else out.print(f"wrote {target}: {t.modules} modules, {len(t.edges)} edges")

    cmd.__doc__ = doc
    f: Any = cmd
    for key in reversed(extra):
        f = opts[key](f)
    f = click.option("--modules", type=click.IntRange(1, g.MAX_MODULES), help="modules N (default 9)")(f)
    f = click.option("--seed", type=int, help="seed of random choices (default 1)")(f)
    f = click.option("--base", type=click.IntRange(0, g.TOP), help="base comparator of every node (default 1000)")(f)
    f = click.option("--mean-hz", type=float, help="natural frequencies: mean (instead of --base)")(f)
    f = click.option("--std-hz", type=float, help="natural frequencies: standard deviation (default 0.2)")(f)
    f = click.option("--freq-seed", type=int, help="natural frequencies: seed (default --seed)")(f)
    f = click.option("--calibration", type=click.Path(dir_okay=False), help="host calibration file for frequencies")(f)
    f = click.option("--tick-ms", type=float, help="control tick applied with the table")(f)
    f = click.option("-o", "--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), required=True)(f)
    f = json_option(f)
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
@click.option("--edgelist", type=click.Path(dir_okay=False, path_type=Path), help="write a networkx edge list")
def export_cmd(file: Path, graphml: Path | None, edgelist: Path | None) -> None:
    """Write FILE as GraphML and/or a networkx edge list."""

    if not graphml and not edgelist:
        raise click.UsageError("give --graphml and/or --edgelist")
    t = load_topology(file)
    if graphml:
        nx_io.write_graphml(t, graphml)
        out.print(f"wrote {graphml}")
    if edgelist:
        nx_io.write_edgelist(t, edgelist)
        out.print(f"wrote {edgelist}")


@topology.command("import")
@click.argument("source", type=click.Path(dir_okay=False, exists=True, path_type=Path))
@click.option("-o", "--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), required=True)
@click.option("--modules", type=click.IntRange(1, g.MAX_MODULES), help="modules (edge lists: required)")
@click.option("--base", type=click.IntRange(0, g.TOP), default=None, help="base comparator for nodes without one")
def import_cmd(source: Path, out_file: Path, modules: int | None, base: int | None) -> None:
    """Convert a GraphML file or a networkx edge list (nodes L<m>/R<m>, edge weights) to a topology file."""

    if source.suffix.lower() in (".graphml", ".xml"):
        t = nx_io.read_graphml(source, base=base)
    else:
        if modules is None or base is None:
            raise click.UsageError("an edge list needs --modules and --base")
        t = nx_io.read_edgelist(source, modules, base)
    out_file.write_text(t.to_toml(), encoding="utf-8")
    out.print(f"wrote {out_file}: {t.modules} modules, {len(t.edges)} edges")
