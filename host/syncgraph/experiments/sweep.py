"""Fig. 2A and Fig. S1: order parameter against intra-subgraph coupling k, and critical coupling.

Protocol (paper, Results): all-to-all subgraphs, no inter links; k from 0 to 200 in steps of
5, 8 s at each k, then 0.4 s at k = 0 to clear history; r from the steady-state window after a
rolling average of 10 samples; critical coupling = first k with r > 0.90; N = 7, 8, 9 with 10
trials each. The realised frequency spread is measured from the k = 0 step (legs uncoupled).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_sweep
from . import metrics as mt
from . import procedures as pr
from .common import DEFAULT_URL, Meter, Steps, print_table, rig_for, trial_seed, write_csv, write_results

NAME = "sweep"
PAPER = "Fig. 2A, Fig. S1"


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/sweep", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, modules: Sequence[int] = (7, 8, 9),
        k_max: float = 200.0, k_step: float = 5.0, hold_s: float | None = None, reset_s: float = 0.4,
        steady_s: float | None = None, threshold: float = 0.90, frequencies: str = "plant",
        quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """Run the sweep and write results.json, sweep.csv, critical.csv and the figures."""
    out = Path(out_dir)
    trials = trials if trials is not None else (2 if quick else 10)
    hold_s = hold_s if hold_s is not None else (3.0 if quick else 8.0)
    steady_s = steady_s if steady_s is not None else hold_s / 2
    if not 0 < steady_s <= hold_s:
        raise ValueError(f"steady window {steady_s} s must be inside the {hold_s} s hold")
    ks = np.arange(0.0, k_max + k_step / 2, k_step)
    meter = Meter()
    rows: list[dict[str, Any]] = []
    with Steps("sweep", len(modules) * trials * len(ks), quiet) as steps:
        for n in modules:
            for trial in range(trials):
                s = trial_seed(seed, n, trial)
                with rig_for(device_url, n, s, meter) as rig:
                    rows.append(_one_trial(rig, n, trial, s, ks, hold_s, reset_s, steady_s, threshold,
                                           frequencies, steps))
    results = {
        "experiment": NAME,
        "trials": rows,
        "choices": {
            **meter.rig_choices(),
            "frequencies": frequencies,
            "mean_hz": pr.MEAN_HZ, "std_hz": pr.STD_HZ, "tick_ms": pr.TICK_MS,
            "hold_s": hold_s, "reset_s": reset_s, "steady_window_s": steady_s, "rolling_samples": 10,
            "critical_rule": f"first k where r_left and r_right both exceed {threshold}",
            "freq_std_hz": "std over all legs of the frequencies measured in the k = 0 step",
        },
        "quick": quick, "seed": seed, "device": device_url,
        "device_seconds": meter.device_seconds, **meter.law_summary(),
    }
    write_outputs(out, results, plots, quiet)
    return results


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, sweep.csv, critical.csv, Fig. 2A and S1, and the summary table."""
    rows = results["trials"]
    write_results(out, results)
    _tables(out, rows)
    if plots:
        plot_sweep(out, results)
    _summary(rows, quiet)


def _one_trial(rig: Any, n: int, trial: int, seed: int, ks: np.ndarray, hold_s: float, reset_s: float,
               steady_s: float, threshold: float, frequencies: str, steps: Steps) -> dict[str, Any]:
    bases = pr.bases_for(n, frequencies, seed)
    r_left: list[float] = []
    r_right: list[float] = []
    freq_std = float("nan")
    for k in ks:
        rig.push(pr.topology(n, bases, pr.complete_both(n, float(k))))
        tr = rig.run(hold_s)
        rl, rr = pr.steady_r(pr.tail(tr, steady_s))
        r_left.append(rl)
        r_right.append(rr)
        if k == 0:
            freq_std = float(np.std(an.natural_frequencies(tr.time_s, tr.angles), ddof=1))
        rig.push(pr.topology(n, bases, []))
        rig.run(reset_s)
        steps.advance(rec=tr)
    kc = mt.critical_coupling(ks, np.stack([r_left, r_right], 1), threshold)
    return {"modules": n, "trial": trial, "freq_std_hz": freq_std, "k": ks.tolist(),
            "r_left": r_left, "r_right": r_right, "k_critical": kc}


def _tables(out: Path, rows: list[dict[str, Any]]) -> None:
    write_csv(out / "sweep.csv", ["modules", "trial", "k", "r_left", "r_right"],
              [(r["modules"], r["trial"], k, a, b) for r in rows for k, a, b in zip(r["k"], r["r_left"], r["r_right"])])
    write_csv(out / "critical.csv", ["modules", "trial", "freq_std_hz", "k_critical"],
              [(r["modules"], r["trial"], r["freq_std_hz"], r["k_critical"]) for r in rows])


def summarize(results: dict[str, Any]) -> list[tuple[Any, ...]]:
    """Per N: trials, how many synchronised, mean critical k, mean realised spread, r at k max."""
    out = []
    for n in sorted({r["modules"] for r in results["trials"]}):
        rs = [r for r in results["trials"] if r["modules"] == n]
        kcs = [r["k_critical"] for r in rs if r["k_critical"] is not None]
        out.append((n, len(rs), len(kcs), float(np.mean(kcs)) if kcs else None,
                    float(np.mean([r["freq_std_hz"] for r in rs])),
                    float(np.mean([min(r["r_left"][-1], r["r_right"][-1]) for r in rs]))))
    return out


def _summary(rows: list[dict[str, Any]], quiet: bool) -> None:
    print_table("sweep (Fig. 2A / S1)", ["N", "trials", "synced", "mean k_c", "freq std Hz", "r at k max"],
                summarize({"trials": rows}), quiet)
