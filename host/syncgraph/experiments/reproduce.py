"""``syncgraph reproduce``: every experiment on the emulator, in parallel processes, then a report.

The long experiments are cut into shards that do not change their results (trial seeds depend
only on the experiment seed and the trial's own parameters): the sweep by N, faults and sparse
by degree. Shards run longest first in a process pool (the machine has two cores; every worker
drives its own emulator process), then are merged and written as if run in one go.
"""

from __future__ import annotations

import json

import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Sequence

from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)

from syncgraph import plots
from . import MODULES, experiment
from .common import DEFAULT_URL
from .report import write_report

SHARDS: dict[str, tuple[str, list[tuple[int, ...]], str]] = {
    # experiment: (keyword to split, values per shard, key of the list to join)
    "sweep": ("modules", [(9,), (8,), (7,)], "trials"),
    "faults": ("degrees", [(7,), (6,), (5,), (4,), (3,)], "degrees"),
    "sparse": ("degrees", [(3, 4, 5, 6, 7)], "degrees"),
}
COST = {"sweep": 10.0, "faults": 6.0, "lf-compare": 4.0, "sparse": 2.0, "cbe": 1.5, "phase": 1.0, "gait": 0.5}
"""Relative device time of each experiment (largest first keeps both workers busy to the end)."""


def _task(name: str, out_dir: str, quick: bool, seed: int, url: str, kw: dict[str, Any]) -> tuple[str, dict[str, Any], float]:
    t = time.perf_counter()
    res = experiment(name).run(url, Path(out_dir), None, seed, quick, quiet=True, plots=False, **kw)
    return name, res, time.perf_counter() - t


def plan(out: Path, quick: bool, only: Sequence[str] | None = None) -> list[tuple[str, str, dict[str, Any], float]]:
    """(experiment, shard folder, keyword overrides, cost) for every shard, costliest first."""
    names = list(only) if only else list(MODULES)
    tasks = []
    for name in names:
        if name in SHARDS:
            key, values, _ = SHARDS[name]
            for v in values:
                shard = out / name / "shards" / "-".join(map(str, v))
                tasks.append((name, str(shard), {key: v}, COST[name] * len(v) / sum(len(x) for x in values)))
        else:
            tasks.append((name, str(out / name), {}, COST[name]))
    return sorted(tasks, key=lambda t: -t[3])


def merge(name: str, parts: list[dict[str, Any]]) -> dict[str, Any]:
    """Join the shards of one experiment into the results one run would have produced."""
    if len(parts) == 1 or name not in SHARDS:
        return parts[0]
    _, _, list_key = SHARDS[name]
    out = dict(parts[0])
    items = [x for p in parts for x in p[list_key]]
    if name == "sweep":
        items.sort(key=lambda r: (r["modules"], r["trial"]))
    else:
        items.sort(key=lambda e: e["d"])
    out[list_key] = items
    for key in ("traces", "censored", "unsynchronised_at_start"):
        if key in out:
            out[key] = {k: v for p in parts for k, v in p.get(key, {}).items()}
    if "rows" in out:
        out["rows"] = sorted((r for p in parts for r in p["rows"]), key=lambda r: (r[0], r[1]))
    out["device_seconds"] = sum(p["device_seconds"] for p in parts)
    laws = [p["law_comparison"] for p in parts if "law_comparison" in p]
    if laws:
        out["law_comparison"] = {"ticks": sum(x["ticks"] for x in laws),
                                 "ticks_differing": sum(x["ticks_differing"] for x in laws),
                                 "max_difference_counts": max(x["max_difference_counts"] for x in laws)}
    return out


def reproduce(out: Path, quick: bool = False, jobs: int = 2, seed: int = 1, only: Sequence[str] | None = None,
              device_url: str = DEFAULT_URL, progress: bool = True) -> dict[str, Any]:
    """Run the experiments, write every experiment folder and report.md/report.html; return a summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = plan(out, quick, only)
    t0 = time.perf_counter()
    parts: dict[str, list[dict[str, Any]]] = {}
    walls: dict[str, float] = {}
    bar = Progress(TextColumn("reproduce{task.fields[what]}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("ETA"), TimeRemainingColumn(), transient=True, disable=not progress)
    with bar, ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        task = bar.add_task("", total=len(tasks), what="")
        futs = [pool.submit(_task, name, shard, quick, seed, device_url, kw) for name, shard, kw, _ in tasks]
        for f in as_completed(futs):
            name, res, wall = f.result()
            parts.setdefault(name, []).append(res)
            walls[name] = walls.get(name, 0.0) + wall
            bar.update(task, advance=1, what=f" (done: {name})")
    results: dict[str, dict[str, Any]] = {}
    for name in [n for n in MODULES if n in parts]:
        merged = merge(name, parts[name])
        mod = experiment(name)
        folder = out / name
        if hasattr(mod, "write_outputs"):
            mod.write_outputs(folder, merged, plots=True, quiet=True)
        else:
            _write_plain(name, folder, merged)
        results[name] = merged
    wall = time.perf_counter() - t0
    device = sum(r.get("device_seconds", 0.0) for r in results.values())
    laws = {name: r["law_comparison"] for name, r in results.items() if "law_comparison" in r}

    md, html = write_report(out, results, {"quick": quick, "wall_s": wall, "device_s": device, "jobs": jobs,
                                           "seed": seed, "cpu_s": walls})
    summary = {"report_md": md, "report_html": html, "wall_s": wall, "device_s": device, "experiments": list(results),
               "cpu_s": walls}
    if laws:
        # The integer law run beside the float law in every trial (emu://?law-compare): its accuracy
        # over the whole reproduction, in comparator counts.
        summary["law_comparison"] = {"per_experiment": laws,
                                     "ticks": sum(x["ticks"] for x in laws.values()),
                                     "max_difference_counts": max(x["max_difference_counts"] for x in laws.values())}
        (out / "law_comparison.json").write_text(json.dumps(summary["law_comparison"], indent=2) + "\n")
    return summary


def _write_plain(name: str, folder: Path, results: dict[str, Any]) -> None:
    """Experiments without shards wrote their files in the worker; only the figures are left to draw."""

    draw = {"phase": plots.plot_phase, "gait": plots.plot_gait, "cbe": plots.plot_cbe, "lf-compare": plots.plot_lf}
    draw[name](folder, results)
