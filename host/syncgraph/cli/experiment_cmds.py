"""``syncgraph experiment NAME`` and ``syncgraph reproduce``: the paper's experiments from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import click

from syncgraph.errors import SyncgraphError
from syncgraph.experiments import MODULES, run_experiment
from syncgraph.experiments.common import jsonable
from syncgraph.experiments.reproduce import reproduce


@click.command("experiment")
@click.argument("name", type=click.Choice(list(MODULES)))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="output folder")
@click.option("--port", "port", default=None,
              help="device URL: a serial port, socket://..., or emu://... (default: the emulator)")
@click.option("--trials", type=click.IntRange(min=1), default=None, help="trials (default: the paper's)")
@click.option("--seed", type=int, default=1, show_default=True, help="seed of every random choice")
@click.option("--quick", is_flag=True, help="fewer trials and shorter holds, same protocol")
@click.option("--json", "as_json", is_flag=True, help="print results.json to stdout")
def experiment_cmd(name: str, out_dir: str, port: str | None, trials: int | None, seed: int, quick: bool,
                   as_json: bool) -> None:
    """Run one of the paper's experiments (sweep, phase, gait, sparse, faults, cbe, lf-compare)."""
    try:
        res = run_experiment(name, port, out_dir, trials, seed, quick, quiet=as_json)
    except (SyncgraphError, ValueError, OSError) as e:
        raise click.ClickException(f"experiment {name}: {e}") from None
    if as_json:
        click.echo(json.dumps(jsonable(res)))
    else:
        click.echo(f"results: {Path(out_dir) / 'results.json'}")


@click.command("reproduce")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="output folder")
@click.option("--quick", is_flag=True, help="fewer trials and shorter holds, same protocols")
@click.option("--jobs", type=click.IntRange(min=1), default=2, show_default=True, help="parallel processes")
@click.option("--seed", type=int, default=1, show_default=True)
@click.option("--only", multiple=True, type=click.Choice(list(MODULES)), help="run only these experiments")
def reproduce_cmd(out_dir: str, quick: bool, jobs: int, seed: int, only: tuple[str, ...]) -> None:
    """Run every experiment on the emulator and write report.md and report.html."""
    try:
        summary = reproduce(Path(out_dir), quick=quick, jobs=jobs, seed=seed, only=list(only) or None)
    except (SyncgraphError, ValueError, OSError) as e:
        raise click.ClickException(f"reproduce: {e}") from None
    click.echo(f"report: {summary['report_md']} ({summary['wall_s']:.1f} s wall, "
               f"{summary['device_s']:.0f} s device time)")


COMMANDS = [experiment_cmd, reproduce_cmd]
