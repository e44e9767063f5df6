"""``syncgraph experiment NAME``, ``syncgraph reproduce`` and ``syncgraph demo``: the paper's experiments from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import click

from syncgraph.cli.common import CommandFailed, emit_json, json_option, out, progress_bar
from syncgraph.demo import DEFAULT_URL, run_demo
from syncgraph.errors import SyncgraphError
from syncgraph.experiments import EXTRA, MODULES, experiment, run_experiment
from syncgraph.experiments.common import DEFAULT_URL as EXPERIMENT_URL
from syncgraph.experiments.common import jsonable
from syncgraph.experiments.protocol import coerce, parse_assignment, parse_vary
from syncgraph.experiments.reproduce import reproduce
from syncgraph.experiments.sensitivity import DEVICE_PARAMETERS, entry


@click.command("experiment")
@click.argument("name", type=click.Choice([*MODULES, *EXTRA]))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="output folder")
@click.option("--port", "port", default=None,
              help="device URL: a serial port, socket://..., or emu://... (default: the emulator)")
@click.option("--trials", type=click.IntRange(min=1), default=None, help="independent trials (default: the paper's)")
@click.option("--seed", type=int, default=1, show_default=True, help="seed of every random choice")
@click.option("--quick", is_flag=True, help="fewer trials (and points), same windows, settle times and thresholds")
@click.option("--set", "sets", multiple=True, metavar="PARAM=VALUE",
              help="override one protocol parameter (repeatable); results.json 'protocol' lists them all")
@click.option("--vary", "vary", default=None, metavar="PARAM=V1,V2,...",
              help="run once per value into OUT/PARAM=VALUE and write OUT/sensitivity.json")
@click.option("--json", "as_json", is_flag=True, help="print results.json (or the sensitivity entry) to stdout")
def experiment_cmd(name: str, out_dir: str, port: str | None, trials: int | None, seed: int, quick: bool,
                   sets: tuple[str, ...], vary: str | None, as_json: bool) -> None:
    """Run one of the paper's experiments (sweep, phase, gait, sparse, faults, cbe, lf-compare), or coordinator-loss.

    Parameters: see the experiment's results.json "protocol" (every one with its rule, reason and
    source); plant parameters dead_zone_duty and spread_scale change the emulator.
    """
    try:
        params = dict(parse_assignment(x) for x in sets)
        if vary is not None:
            res = _vary(name, port, Path(out_dir), trials, seed, quick, params, vary)
        else:
            res = run_experiment(name, port, out_dir, trials, seed, quick, params=params, quiet=as_json)
    except (SyncgraphError, ValueError, OSError) as e:
        raise CommandFailed(f"experiment {name}: {e}", type(e).__name__) from None
    if as_json:
        click.echo(json.dumps(jsonable(res)))
    elif vary is not None:
        click.echo(f"{res['parameter']}: {res['summary']} ({Path(out_dir) / 'sensitivity.json'})")
    else:
        click.echo(f"results: {Path(out_dir) / 'results.json'}")


def _vary(name: str, port: str | None, out: Path, trials: int | None, seed: int, quick: bool,
          params: dict[str, str], vary: str) -> dict:
    """--vary: one run per value, the sensitivity entry written to OUT/sensitivity.json."""
    param, raw = parse_vary(vary)
    if param in params:
        raise ValueError(f"{param} is both --set and --vary")
    mod = experiment(name)
    like = DEVICE_PARAMETERS[param][1] if param in DEVICE_PARAMETERS else \
        mod.PROTOCOL[param].value if param in mod.PROTOCOL else None
    if like is None:
        raise ValueError(f"unknown parameter {param}; this experiment's are: {', '.join(mod.PROTOCOL)}, "
                         f"and the plant's: {', '.join(DEVICE_PARAMETERS)}")
    values = [coerce(param, v, like) for v in raw]
    runs = [run_experiment(name, port, out / f"{param}={v}", trials, seed, quick, params={**params, param: v},
                           quiet=True) for v in values]
    res = entry(mod, param, values, runs)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sensitivity.json").write_text(json.dumps(jsonable(res), indent=1) + "\n", encoding="utf-8")
    return res


@click.command("reproduce")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="output folder")
@click.option("--quick", is_flag=True, help="fewer trials and points; the same windows, settle times and thresholds")
@click.option("--jobs", type=click.IntRange(min=1), default=2, show_default=True, help="parallel processes")
@click.option("--seed", type=int, default=1, show_default=True)
@click.option("--only", multiple=True, type=click.Choice(list(MODULES)), help="run only these experiments")
@click.option("--port", "device_url", default=EXPERIMENT_URL, show_default=True, metavar="URL",
              help="emulator URL whose options every trial's emulator gets; 'emu://?law-compare' also runs the "
                   "integer law beside the float law and reports their largest difference")
@click.option("--no-scans", is_flag=True, help="skip the sensitivity scans")
@json_option
def reproduce_cmd(out_dir: str, quick: bool, jobs: int, seed: int, only: tuple[str, ...], device_url: str,
                  no_scans: bool, as_json: bool) -> None:
    """Run every experiment on the realistic and the ideal emulated plant, the sensitivity scans, and
    write report.md and report.html (protocol, fitted vs predicted, verdicts, sensitivity)."""
    try:
        summary = reproduce(Path(out_dir), quick=quick, jobs=jobs, seed=seed, only=list(only) or None,
                            device_url=device_url, progress=not as_json, scans=not no_scans)
    except (SyncgraphError, ValueError, OSError) as e:
        raise CommandFailed(f"reproduce: {e}", type(e).__name__) from None
    if as_json:
        # Paths as text; the per-experiment results stay in their folders' results.json.
        emit_json({k: (str(v) if isinstance(v, Path) else v) for k, v in summary.items()})
        return
    click.echo(f"report: {summary['report_md']} ({summary['wall_s']:.1f} s wall, "
               f"{summary['device_s']:.0f} s device time)")
    if "law_comparison" in summary:
        lc = summary["law_comparison"]
        click.echo(f"integer law beside the float law: {lc['ticks']} ticks, largest difference "
                   f"{lc['max_difference_counts']} comparator count(s) ({Path(out_dir) / 'law_comparison.json'})")


@click.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), required=True)
@click.option("--port", default=None, metavar="URL", help="device (default: a 9-module emulator)")
@click.option("--seconds", type=float, default=30.0, show_default=True, help="device seconds in total")
@click.option("--k", type=float, default=300.0, show_default=True, help="intra-subgraph coupling")
@click.option("--g", "g_", type=float, default=450.0, show_default=True, help="inter-link strength")
@click.option("--experiments/--no-experiments", default=True, show_default=True,
              help="also run a quick sweep, phase programming and the edge learner, with a small report")
@json_option
def demo(out_dir: Path, port: str | None, seconds: float, k: float, g_: float, experiments: bool,
         as_json: bool) -> None:
    """Emulator + 9-module two-subgraph topology, inter links negative then positive, then quick
    sweep / phase / learner experiments with a report; writes everything to --out."""

    with progress_bar("demo", seconds) as bar:
        res = run_demo(out_dir, url=port or DEFAULT_URL, seconds=seconds, k=k, g=g_, progress=bar)
    if experiments:
        exp = reproduce(out_dir / "experiments", quick=True, only=["sweep", "phase", "cbe"], scans=False,
                        progress=not as_json)
        res["experiments"] = {"report": str(exp["report_md"]),
                              "wall_seconds": exp.get("wall_s")}
    if as_json:
        emit_json(res)
        return
    s = res["summary"]
    for phase in ("negative", "positive"):
        x = s[phase]
        out.print(f"inter links {phase}: r_left {x['r_left']:.3f}, r_right {x['r_right']:.3f}, "
                  f"|psi_L - psi_R| {x['phase_diff_rad']:.2f} rad")
    out.print(f"wrote {res['samples']} ticks ({res['device_seconds']:.1f} s device time) to {res['out']}/ "
              f"(demo.sglog, demo.csv, demo.json, demo.png)")
    if experiments:
        out.print(f"quick sweep, phase and learner experiments: {res['experiments']['report']}")


COMMANDS = [experiment_cmd, reproduce_cmd, demo]
