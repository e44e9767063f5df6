"""The paper's experiments, runnable on robots or on the emulator with one command each.

Every experiment module has ``NAME``, ``PAPER`` (the figure it reproduces) and
``run(device_url, out_dir, trials, seed, quick) -> dict``, which writes ``out_dir/results.json``,
CSV tables and PNG figures and prints a short summary. :func:`register` adds the
``experiment`` group and the ``reproduce`` command to the ``syncgraph`` CLI.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from types import ModuleType
from typing import Any

MODULES = {
    "sweep": "sweep",
    "phase": "phase",
    "gait": "gait",
    "sparse": "sparse",
    "faults": "faults",
    "cbe": "cbe",
    "lf-compare": "lf_compare",
}
"""Experiment name (as on the command line) -> module in this package."""


def experiment(name: str) -> ModuleType:
    """The module of experiment ``name``.

    Raises:
        KeyError: no such experiment (the message lists the known ones).
    """
    try:
        return importlib.import_module(f"{__name__}.{MODULES[name]}")
    except KeyError:
        raise KeyError(f"unknown experiment {name!r}; known: {', '.join(MODULES)}") from None


def run_experiment(name: str, device_url: str | None = None, out_dir: str | Path = "out", trials: int | None = None,
                   seed: int = 1, quick: bool = False, **kw: Any) -> dict[str, Any]:
    """Run one experiment by name (``device_url`` None: the emulator)."""
    from .common import DEFAULT_URL

    return experiment(name).run(device_url or DEFAULT_URL, Path(out_dir), trials, seed, quick, **kw)


def register(cli_group: Any) -> None:
    """Add ``experiment NAME ...`` and ``reproduce ...`` to a click group."""
    import click

    from syncgraph.errors import SyncgraphError

    @cli_group.command("experiment")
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
            from .common import jsonable

            click.echo(json.dumps(jsonable(res)))
        else:
            click.echo(f"results: {Path(out_dir) / 'results.json'}")

    @cli_group.command("reproduce")
    @click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="output folder")
    @click.option("--quick", is_flag=True, help="fewer trials and shorter holds, same protocols")
    @click.option("--jobs", type=click.IntRange(min=1), default=2, show_default=True, help="parallel processes")
    @click.option("--seed", type=int, default=1, show_default=True)
    @click.option("--only", multiple=True, type=click.Choice(list(MODULES)), help="run only these experiments")
    def reproduce_cmd(out_dir: str, quick: bool, jobs: int, seed: int, only: tuple[str, ...]) -> None:
        """Run every experiment on the emulator and write report.md and report.html."""
        from .reproduce import reproduce

        try:
            summary = reproduce(Path(out_dir), quick=quick, jobs=jobs, seed=seed, only=list(only) or None)
        except (SyncgraphError, ValueError, OSError) as e:
            raise click.ClickException(f"reproduce: {e}") from None
        click.echo(f"report: {summary['report_md']} ({summary['wall_s']:.1f} s wall, "
                   f"{summary['device_s']:.0f} s device time)")
