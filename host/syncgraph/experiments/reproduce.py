"""``syncgraph reproduce``: every experiment on both emulated plants, the sensitivity scans, a report.

Every experiment runs on the realistic plant (the DC-motor legs whose dead zone and spread were
fitted to Fig. 2A) and on the ideal linear leg, so the report shows which effects come from the
motor model; the sensitivity scans (:mod:`.sensitivity`) run on the realistic plant. The long
runs are cut into shards that do not change their results (trial seeds depend only on the
experiment seed and the trial's own parameters): the sweep by N, faults and sparse by degree.
Shards run costliest first in a process pool (every worker drives its own emulators), then are
merged and written as if run in one go.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence
from urllib.parse import urlsplit

from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)

from . import MODULES, experiment
from . import sensitivity as sens
from . import faults as faults_mod
from . import sweep as sweep_mod
from .common import DEFAULT_URL, with_query, write_results
from .report import write_report
from .rules import PLANTS
from .sensitivity_plot import plot_sensitivity

SHARDS: dict[str, tuple[str, list[tuple[int, ...]]]] = {
    # experiment: (keyword to split, values per shard)
    "sweep": ("modules", [(9,), (8,), (7,)]),
    "faults": ("degrees", [(7,), (6,), (5,), (4,), (3,)]),
    "sparse": ("degrees", [(3, 4), (5, 6, 7)]),
}
COST = {"sweep": 10.0, "faults": 8.0, "lf-compare": 4.0, "sparse": 2.0, "cbe": 1.0, "phase": 1.5, "gait": 1.0}
"""Relative CPU time of each experiment (largest first keeps both workers busy to the end)."""


@dataclass(frozen=True)
class Task:
    """One shard of one run: which group it belongs to, where it writes, with which settings."""

    group: tuple[Any, ...]
    """(experiment, plant) for a main run, (experiment, "scan", parameter, value) for a scan point."""
    name: str
    folder: str
    url: str
    params: dict[str, Any] = field(default_factory=dict)
    shard: dict[str, Any] = field(default_factory=dict)
    trials: int | None = None
    cost: float = 1.0
    plots: bool = False
    """Draw the figures in the worker (a main run in one piece); merged shards are drawn afterwards."""


def plant_url(url: str, plant: str) -> str:
    """The emulator URL for a plant: the ideal leg gets the realistic plant's 12-bit encoder, so only
    the motor model differs between the two."""
    if plant == "ideal":
        return with_query(url, plant="ideal", encoder="abs12")
    return with_query(url, plant=plant)


def _run_task(t: Task, quick: bool, seed: int) -> tuple[Task, dict[str, Any], float]:
    t0 = time.perf_counter()
    mod = experiment(t.name)
    # An experiment without a PROTOCOL table takes no protocol overrides (and has no scans).
    extra = {"params": t.params} if hasattr(mod, "PROTOCOL") else {}
    res = mod.run(t.url, Path(t.folder), t.trials, seed, quick, quiet=True, plots=t.plots, **extra, **t.shard)
    return t, res, time.perf_counter() - t0


def _shards(group: tuple[Any, ...], name: str, folder: Path, url: str, params: dict[str, Any],
            trials: int | None, weight: float) -> list[Task]:
    if name not in SHARDS:
        return [Task(group, name, str(folder), url, params, {}, trials, COST.get(name, 2.0) * weight,
                     plots=len(group) == 2)]
    key, values = SHARDS[name]
    total = sum(len(v) for v in values)
    return [Task(group, name, str(folder / "shards" / "-".join(map(str, v))), url, params, {key: v}, trials,
                 COST[name] * weight * len(v) / total) for v in values]


def plan(out: Path, quick: bool, only: Sequence[str] | None = None, device_url: str = DEFAULT_URL,
         scans: bool = True) -> list[Task]:
    """Every shard of every main run and scan point, costliest first."""
    names = list(only) if only else list(MODULES)
    tasks: list[Task] = []
    emulated = urlsplit(device_url).scheme == "emu"
    for plant in (PLANTS if emulated else ("robots",)):
        url = plant_url(device_url, plant) if emulated else device_url
        for name in names:
            tasks += _shards((name, plant), name, out / plant / name, url, {}, None, 1.0)
    if scans and emulated:
        base = plant_url(device_url, "realistic")
        for sc in sens.SCANS:
            if sc.experiment not in names:
                continue
            for v in (sens.quick_values(sc.values) if quick else sc.values):
                if reuses_main(sc, v):
                    continue  # the main realistic run is this point: same rule values, trials and seeds
                url, over = sens.split(sc.parameter, v, base)
                params = {**sens.SCAN_FIXED.get((sc.experiment, sc.parameter), {}), **over}
                folder = out / "sensitivity" / sc.experiment / f"{sc.parameter}={v}"
                trials = None if quick else sc.trials
                tasks += _shards((sc.experiment, "scan", sc.parameter, v), sc.experiment, folder, url, params, trials,
                                 0.5)
    return sorted(tasks, key=lambda t: -t.cost)


def reuses_main(sc: sens.Scan, value: Any) -> bool:
    """Whether a scan point is the main realistic run itself (the rule's value, no other change)."""
    mod = experiment(sc.experiment)
    if sc.trials is not None or (sc.experiment, sc.parameter) in sens.SCAN_FIXED or sc.parameter not in getattr(
            mod, "PROTOCOL", {}):
        return False
    return bool(mod.PROTOCOL[sc.parameter].value == value)


def merge(name: str, parts: list[dict[str, Any]]) -> dict[str, Any]:
    """Join the shards of one run into the results one run would have produced."""
    if len(parts) == 1:
        return parts[0]
    out = dict(parts[0])
    if name == "sweep":
        out["trials_rows"] = sorted((r for p in parts for r in p["trials_rows"]), key=lambda r: (r["modules"], r["trial"]))
        out["trend"] = sweep_mod.trend(out["trials_rows"])
    elif name in ("faults", "sparse"):
        out["rows"] = sorted((r for p in parts for r in p["rows"]), key=lambda r: tuple(map(str, r[:3])))
        if name == "faults":
            out["weightings"] = {w: sorted((e for p in parts for e in p["weightings"][w]), key=lambda e: e["d"])
                                 for w in parts[0]["weightings"]}
            out["degrees"] = out["weightings"][out["headline_weighting"]]
            out["traces"] = {k: v for p in parts for k, v in p.get("traces", {}).items()}
            out["trend"] = {w: faults_mod.trend(e, out["max_deactivations"]) for w, e in out["weightings"].items()}
        else:
            out["degrees"] = sorted((e for p in parts for e in p["degrees"]), key=lambda e: e["d"])
    out["device_seconds"] = sum(p["device_seconds"] for p in parts)
    laws = [p["law_comparison"] for p in parts if "law_comparison" in p]
    if laws:
        out["law_comparison"] = {"ticks": sum(x["ticks"] for x in laws),
                                 "ticks_differing": sum(x["ticks_differing"] for x in laws),
                                 "max_difference_counts": max(x["max_difference_counts"] for x in laws)}
    return out


def sensitivity_entries(name: str, main: dict[str, Any], scans: dict[tuple[Any, ...], dict[str, Any]],
                        quick: bool) -> list[dict[str, Any]]:
    """The ``sensitivity`` list of one experiment: its scans, plus the weightings faults ran side by side."""
    mod = experiment(name)
    out = []
    for sc in sens.SCANS:
        if sc.experiment != name:
            continue
        values = sens.quick_values(sc.values) if quick else sc.values
        runs = [main if reuses_main(sc, v) else scans[(name, "scan", sc.parameter, v)] for v in values
                if reuses_main(sc, v) or (name, "scan", sc.parameter, v) in scans]
        if len(runs) == len(values):
            out.append(sens.entry(mod, sc.parameter, values, runs, "" if quick else sc.note))
    if name == "faults":
        ws = list(main["weightings"])
        holds = [bool(main["trend"][w]["holds"]) for w in ws]
        out.append({"parameter": "weighting", "values": ws, "metric": "Spearman rho of d vs deactivations to failure",
                    "results": [main["trend"][w]["rho"] for w in ws], "conclusion_holds": holds,
                    "trials": [main["trials"]] * len(ws), "default": ws[0], "note": "the same graphs and legs",
                    "summary": sens.describe("weighting", ws, holds, ws[0])})
    return out


def reproduce(out: Path, quick: bool = False, jobs: int = 2, seed: int = 1, only: Sequence[str] | None = None,
              device_url: str = DEFAULT_URL, progress: bool = True, scans: bool = True) -> dict[str, Any]:
    """Run the experiments and scans, write every folder and report.md/report.html; return a summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = plan(out, quick, only, device_url, scans)
    t0 = time.perf_counter()
    parts: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    folders: dict[tuple[Any, ...], Path] = {}
    drawn: set[tuple[Any, ...]] = set()
    cpu: dict[str, float] = {}
    bar = Progress(TextColumn("reproduce{task.fields[what]}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("ETA"), TimeRemainingColumn(), transient=True, disable=not progress)
    with bar, ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        task = bar.add_task("", total=len(tasks), what="")
        futs = [pool.submit(_run_task, t, quick, seed) for t in tasks]
        for f in as_completed(futs):
            t, res, wall = f.result()
            parts.setdefault(t.group, []).append(res)
            folders[t.group] = Path(t.folder).parent.parent if t.shard else Path(t.folder)
            if t.plots:
                drawn.add(t.group)
            cpu[t.name] = cpu.get(t.name, 0.0) + wall
            bar.update(task, advance=1, what=f" (done: {t.name})")
    merged = {g: merge(g[0], p) for g, p in parts.items()}
    by_plant: dict[str, dict[str, dict[str, Any]]] = {}
    scan_runs = {g: r for g, r in merged.items() if len(g) == 4}
    for g, res in merged.items():
        if len(g) == 4:
            write_results(folders[g], res)
            continue
        name, plant = g
        res["sensitivity"] = sensitivity_entries(name, res, scan_runs, quick) if plant != "ideal" else []
        res["sensitivity_note"] = ("scans run on the realistic plant (see ../../realistic/" + name + ")"
                                   if plant == "ideal" else "this reproduction's scans, others at their rules; "
                                   "empty where no scanned parameter can change this experiment's headline")
        mod = experiment(name)
        if hasattr(mod, "write_outputs"):
            mod.write_outputs(folders[g], res, plots=g not in drawn, quiet=True)
        else:
            write_results(folders[g], res)
        if res["sensitivity"]:
            plot_sensitivity(folders[g], name, res["sensitivity"])
        by_plant.setdefault(plant, {})[name] = res
    order = {n: i for i, n in enumerate(MODULES)}
    rank = {p: i for i, p in enumerate((*PLANTS, "robots"))}
    by_plant = {p: dict(sorted(v.items(), key=lambda kv: order[kv[0]]))
                for p, v in sorted(by_plant.items(), key=lambda kv: rank[kv[0]])}
    wall = time.perf_counter() - t0
    device = sum(r.get("device_seconds", 0.0) for r in merged.values())
    md, html = write_report(out, by_plant, {"quick": quick, "wall_s": wall, "device_s": device, "jobs": jobs,
                                            "seed": seed, "cpu_s": cpu})
    summary: dict[str, Any] = {"report_md": md, "report_html": html, "wall_s": wall, "device_s": device,
                               "experiments": sorted({g[0] for g in merged}), "plants": list(by_plant), "cpu_s": cpu}
    laws = {f"{p}/{n}": r["law_comparison"] for p, rs in by_plant.items() for n, r in rs.items()
            if "law_comparison" in r}
    if laws:
        # The integer law run beside the float law in every trial (emu://?law-compare): its accuracy
        # over the whole reproduction, in comparator counts.
        summary["law_comparison"] = {"per_experiment": laws, "ticks": sum(x["ticks"] for x in laws.values()),
                                     "max_difference_counts": max(x["max_difference_counts"] for x in laws.values())}
        (out / "law_comparison.json").write_text(json.dumps(summary["law_comparison"], indent=2) + "\n")
    return summary
