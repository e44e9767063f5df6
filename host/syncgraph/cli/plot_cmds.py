"""``syncgraph plot``: the one offline command that needs matplotlib (the ``plots`` extra), in a
module of its own so that ``ports`` and ``replay`` work without it."""

from __future__ import annotations

from pathlib import Path

import click

from syncgraph.cli.common import emit_json, json_option, out
from syncgraph.cli.offline_cmds import load_run
from syncgraph.errors import SyncgraphError
from syncgraph.plots import plot_run


@click.command()
@click.argument("run", type=click.Path(path_type=Path))
@click.option("-o", "--out", "png", type=click.Path(dir_okay=False, path_type=Path), help="PNG (default RUN.png)")
@json_option
def plot(run: Path, png: Path | None, as_json: bool) -> None:
    """Draw phases, order parameters and the left-right phase difference of RUN to a PNG."""

    paths, _, _, rec, _ = load_run(run)
    if not len(rec):
        raise SyncgraphError(f"{paths['sglog']} holds no telemetry to plot")
    target = png or paths["csv"].with_suffix(".png")
    plot_run(rec, target, title=paths["csv"].stem)
    emit_json({"png": str(target), "samples": len(rec)}) if as_json else out.print(f"wrote {target}")


COMMANDS = [plot]
