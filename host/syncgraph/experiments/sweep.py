"""Fig. 2A and Fig. S1: order parameter against intra-subgraph coupling k, and critical coupling.

Protocol (paper, Results): all-to-all subgraphs, no inter links; k from 0 to 200 in steps of
5, 8 s at each k, then 0.4 s at k = 0 to clear history; r from the steady-state window after a
rolling average of 10 samples; critical coupling = first k with r > 0.90; N = 7, 8, 9 with 10
trials each, every trial on its own fresh emulator with its own frequency draw. The realised
frequency spread is measured from the k = 0 step (legs uncoupled).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from scipy import stats

from syncgraph import analysis as an
from syncgraph.plots import plot_sweep
from . import frequencies as fq
from . import metrics as mt
from . import procedures as pr
from . import rules
from .common import DEFAULT_URL, Meter, Steps, header, print_table, rig_for, trial_seed, write_csv, write_results
from .protocol import Choice, Trials, resolve

NAME = "sweep"
PAPER = "Fig. 2A, Fig. S1"
TRIALS = Trials(10, 2, rules.trial_count_reason(10, "across 10 trials for each network size"))
QUICK_K_STEP = 10.0
"""--quick samples every other k (fewer points); windows and thresholds stay the protocol's."""
PROTOCOL: dict[str, Choice] = {
    "modules": Choice((7, 8, 9), "paper: networks of N = 7, 8 and 9 modules", "paper"),
    "k_max": Choice(200.0, "paper: k increased from 0 to 200", "paper"),
    "k_step": Choice(5.0, "paper: in steps of 5", "paper"),
    "hold_s": Choice(8.0, "paper: the network ran for 8 s at each nonzero k", "paper"),
    "reset_s": Choice(0.4, "paper: k reset to 0 for 0.4 s to clear history effects", "paper"),
    "steady_s": Choice(4.0, "the paper's 'steady-state window after transients had decayed' is unstated; the "
                            "second half of the hold", "default"),
    "threshold": Choice(0.90, "paper: critical coupling where r exceeded 0.90", "paper"),
    "rolling_samples": rules.ROLLING_RULE,
    "frequencies": rules.FREQUENCIES_RULE,
    "mean_hz": rules.MEAN_HZ_RULE,
    "std_hz": rules.STD_HZ_RULE,
}
ALLOWED = {"frequencies": rules.FREQUENCY_VARIANTS}


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/sweep", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        modules: Sequence[int] | None = None, quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """Run the sweep and write results.json, sweep.csv, critical.csv and the figures.

    ``modules`` runs only those of the protocol's network sizes (a shard of a parallel run).
    """
    p, table = resolve(PROTOCOL, params, ALLOWED)
    if not 0 < p["steady_s"] <= p["hold_s"]:
        raise ValueError(f"steady window {p['steady_s']} s must be inside the {p['hold_s']} s hold")
    n_trials = TRIALS.count(quick, trials)
    k_step = max(p["k_step"], QUICK_K_STEP) if quick else p["k_step"]
    ks = np.arange(0.0, p["k_max"] + k_step / 2, k_step)
    sizes = [n for n in p["modules"] if modules is None or n in modules]
    meter = Meter()
    rows: list[dict[str, Any]] = []
    with Steps("sweep", len(sizes) * n_trials * len(ks), quiet) as steps:
        for n in sizes:
            for trial in range(n_trials):
                s = trial_seed(seed, n, trial)
                with rig_for(device_url, n, s, meter) as rig:
                    rows.append(_one_trial(rig, n, trial, s, ks, p, steps))
    results = header(NAME, table, n_trials, TRIALS.reason, device_url, seed, quick, meter)
    results.update({"trials_rows": rows, "k_step_run": k_step})
    results["trend"] = trend(rows)
    write_outputs(Path(out_dir), results, plots, quiet)
    return results


def trend(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Fig. S1: Spearman rank correlation of the realised spread with the critical coupling over
    trials that synchronised; the paper's 'increased with the spread' holds when rho > 0, p < 0.05."""
    pts = [(r["freq_std_hz"], r["k_critical"]) for r in rows if r["k_critical"] is not None]
    if len(pts) < 4 or len({q[1] for q in pts}) < 2:
        return {"rho": None, "p": None, "n": len(pts), "holds": False}
    res = stats.spearmanr([q[0] for q in pts], [q[1] for q in pts])
    return {"rho": float(res.statistic), "p": float(res.pvalue), "n": len(pts),
            "holds": bool(res.statistic > 0 and res.pvalue < 0.05)}


def headline(results: Mapping[str, Any]) -> tuple[str, float | None]:
    rows = results["trials_rows"]
    return "fraction of trials synchronised within k <= 200", sum(r["k_critical"] is not None for r in rows) / len(rows)


def holds(results: Mapping[str, Any]) -> bool:
    """The paper's conclusion: every network size synchronises (r > 0.90) within the k range (every trial)."""
    return all(r["k_critical"] is not None for r in results["trials_rows"])


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, sweep.csv, critical.csv, Fig. 2A and S1, and the summary table."""
    rows = results["trials_rows"]
    write_results(out, results)
    _tables(out, rows)
    if plots:
        plot_sweep(out, {**results, "trials": rows})
    print_table(f"sweep (Fig. 2A / S1), {results['plant']} plant",
                ["N", "trials", "synced", "mean k_c", "freq std Hz", "r at k max"], summarize(results), quiet)


def _one_trial(rig: Any, n: int, trial: int, seed: int, ks: np.ndarray, p: Mapping[str, Any],
               steps: Steps) -> dict[str, Any]:
    bases = fq.assign(rig, n, p["frequencies"], p["mean_hz"], p["std_hz"], seed).bases
    r_left: list[float] = []
    r_right: list[float] = []
    freq_std = float("nan")
    for k in ks:
        rig.push(pr.topology(n, bases, pr.complete_both(n, float(k))))
        tr = rig.run(p["hold_s"])
        rl, rr = pr.steady_r(pr.tail(tr, p["steady_s"]), p["rolling_samples"])
        r_left.append(rl)
        r_right.append(rr)
        if k == 0:
            freq_std = float(np.std(an.natural_frequencies(tr.time_s, tr.angles), ddof=1))
        rig.push(pr.topology(n, bases, []))
        rig.run(p["reset_s"])
        steps.advance(rec=tr)
    kc = mt.critical_coupling(ks, np.stack([r_left, r_right], 1), p["threshold"])
    return {"modules": n, "trial": trial, "seed": seed, "freq_std_hz": freq_std, "k": ks.tolist(),
            "r_left": r_left, "r_right": r_right, "k_critical": kc}


def _tables(out: Path, rows: list[dict[str, Any]]) -> None:
    write_csv(out / "sweep.csv", ["modules", "trial", "k", "r_left", "r_right"],
              [(r["modules"], r["trial"], k, a, b) for r in rows for k, a, b in zip(r["k"], r["r_left"], r["r_right"])])
    write_csv(out / "critical.csv", ["modules", "trial", "seed", "freq_std_hz", "k_critical"],
              [(r["modules"], r["trial"], r["seed"], r["freq_std_hz"], r["k_critical"]) for r in rows])


def summarize(results: Mapping[str, Any]) -> list[tuple[Any, ...]]:
    """Per N: trials, how many synchronised, mean critical k, mean realised spread, r at k max."""
    out = []
    rows = results["trials_rows"]
    for n in sorted({r["modules"] for r in rows}):
        rs = [r for r in rows if r["modules"] == n]
        kcs = [r["k_critical"] for r in rs if r["k_critical"] is not None]
        out.append((n, len(rs), len(kcs), float(np.mean(kcs)) if kcs else None,
                    float(np.mean([r["freq_std_hz"] for r in rs])),
                    float(np.mean([min(r["r_left"][-1], r["r_right"][-1]) for r in rs]))))
    return out
