"""Fig. 2B: the left-right phase difference programmed by n positive links out of six.

Protocol (paper, Results): N = 9, all-to-all subgraphs, six fixed inter links between
predefined left-right pairs, switched from all negative (n = 0) to all positive (n = 6) one by
one in the same run; the steady-state phase difference after a rolling average of 10 samples.
Every trial is its own fresh emulator with its own frequency draw.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from scipy import stats

from syncgraph.plots import plot_phase
from syncgraph.topology import families
from . import frequencies as fq
from . import metrics as mt
from . import procedures as pr
from . import rules
from .common import DEFAULT_URL, Meter, Steps, header, print_table, rig_for, trial_seed, write_csv, write_results
from .protocol import Choice, Trials, resolve

NAME = "phase"
PAPER = "Fig. 2B"
TRIALS = Trials(10, 2, "the paper gives no count for Fig. 2B; 10, its count for the other stationary experiments "
                       "(Fig. 2A, S3)")
END_TOLERANCE_RAD = 0.5
"""How near pi (n = 0) and 0 (n = 6) the ends must be: the learner's epsilon, the paper's own phase tolerance."""
PROTOCOL: dict[str, Choice] = {
    "modules": Choice(9, "paper: the plot is shown for N = 9", "paper"),
    "links": Choice(6, "paper: total number of inter links fixed at six", "paper"),
    "k": rules.K_RULE,
    "g": rules.G_RULE,
    "settle_s": Choice(8.0, "the 8 s the paper gave each setting to settle in Fig. 2A", "paper"),
    "measure_s": Choice(8.0, "a steady window as long as the settle", "default"),
    "rolling_samples": rules.ROLLING_RULE,
    "frequencies": rules.FREQUENCIES_RULE,
    "mean_hz": rules.MEAN_HZ_RULE,
    "std_hz": rules.STD_HZ_RULE,
}
ALLOWED = {"frequencies": rules.FREQUENCY_VARIANTS}


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/phase", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """Run the n = 0..links sequence on ``trials`` fresh emulators; results.json, phase.csv and Fig. 2B."""
    p, table = resolve(PROTOCOL, params, ALLOWED)
    n_trials = TRIALS.count(quick, trials)
    modules, links = p["modules"], p["links"]
    meter = Meter()
    members = families.spread_modules(modules, links)
    per_trial: list[dict[str, Any]] = []
    with Steps("phase", n_trials * (links + 1), quiet) as steps:
        for trial in range(n_trials):
            s = trial_seed(seed, modules, trial)
            intra = pr.complete_both(modules, p["k"])
            with rig_for(device_url, modules, s, meter) as rig:
                bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], s).bases
                for n in range(links + 1):
                    edges = intra + families.n_positive(modules, links, n, p["g"], members)
                    rig.push(pr.topology(modules, bases, edges))
                    rig.run(p["settle_s"])
                    tr = rig.run(p["measure_s"])
                    mag, signed, std = pr.steady_phase(tr, p["rolling_samples"])
                    per_trial.append({"trial": trial, "seed": s, "n_positive": n, "phase_diff_rad": mag,
                                      "signed_rad": signed, "std_rad": std})
                    steps.advance(rec=tr)
    points = []
    for n in range(links + 1):
        vals = np.asarray([q["phase_diff_rad"] for q in per_trial if q["n_positive"] == n])
        sd = float(vals.std(ddof=1)) if len(vals) > 1 else None
        points.append({"n_positive": n, "phase_diff_rad": float(vals.mean()), "phase_diff_std_rad": sd,
                       "n": int(len(vals))})
    results = header(NAME, table, n_trials, TRIALS.reason, device_url, seed, quick, meter)
    results.update({"points": points, "per_trial": per_trial, "link_modules": members,
                    "inter_link_weight": p["g"] / modules})
    results["trend"] = trend(per_trial)
    write_outputs(Path(out_dir), results, plots, quiet)
    return results


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, phase.csv, Fig. 2B (error bars: standard deviation over trials) and the summary."""
    points = results["points"]
    write_results(out, results)
    write_csv(out / "phase.csv", ["n_positive", "phase_diff_rad", "phase_diff_std_rad", "trials"],
              [(q["n_positive"], q["phase_diff_rad"], q["phase_diff_std_rad"], q["n"]) for q in points])
    if plots:
        plot_phase(out, {**results, "points": [{**q, "phase_diff_std_rad": q["phase_diff_std_rad"] or 0.0}
                                               for q in points]})
    print_table(f"phase (Fig. 2B), {results['plant']} plant", ["n positive", "phase diff rad", "sd over trials rad"],
                [(q["n_positive"], q["phase_diff_rad"], q["phase_diff_std_rad"]) for q in points], quiet)


def trend(per_trial: list[dict[str, Any]]) -> dict[str, Any]:
    """Spearman rank correlation of n with |phase difference| over every trial's points."""
    xs = [q["n_positive"] for q in per_trial]
    ys = [q["phase_diff_rad"] for q in per_trial]
    if len(set(xs)) < 2 or len(set(ys)) < 2:
        return {"rho": None, "p": None, "n": len(xs)}
    res = stats.spearmanr(xs, ys)
    return {"rho": float(res.statistic), "p": float(res.pvalue), "n": len(xs)}


def headline(results: Mapping[str, Any]) -> tuple[str, float | None]:
    return "Spearman rho of n vs phase difference", results["trend"]["rho"]


def end_test(values: Sequence[float], in_phase: bool) -> tuple[bool, tuple[float, float, float, int]]:
    """Whether an end of the range is where the paper puts it: the 95 % t-interval of the trials'
    phase differences overlaps [pi - tol, pi] (n = 0) or [0, tol] (n = links). Returns (ok, (mean, low, high, n))."""
    iv = mt.t_interval(values)
    lo, hi = (iv.low, iv.high) if np.isfinite(iv.low) else (iv.mean, iv.mean)
    band = (0.0, END_TOLERANCE_RAD) if in_phase else (np.pi - END_TOLERANCE_RAD, np.pi)
    return bool(lo <= band[1] and hi >= band[0]), (iv.mean, lo, hi, iv.n)


def end_values(results: Mapping[str, Any], n: int) -> list[float]:
    return [q["phase_diff_rad"] for q in results["per_trial"] if q["n_positive"] == n]


def holds(results: Mapping[str, Any]) -> bool:
    """The paper's conclusion: n = 0 out of phase, n = links in phase (95 % t-intervals within 0.5 rad of pi and 0),
    falling with n (rank test, p < 0.05)."""
    top = max(q["n_positive"] for q in results["points"])
    t = results["trend"]
    return bool(end_test(end_values(results, 0), False)[0] and end_test(end_values(results, top), True)[0]
                and t["rho"] is not None and t["rho"] < 0 and t["p"] < 0.05)
