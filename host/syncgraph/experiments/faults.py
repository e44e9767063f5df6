"""Fig. 4 and its inset: deactivations a d-regular network tolerates before it desynchronises.

Protocol (paper, Results): N = 8, random connected d-regular subgraphs, d = 3..7, twenty
graphs per d; modules deactivated one at a time in random order (a deactivated module neither
sends nor receives, the coordinator keeps its last angles, its legs run at base); angles
band-passed 1.7-3.5 Hz (3rd order), angles and order parameters rolling-averaged over 10
samples; desynchronised when r, after exceeding 0.8, falls below 0.6 in a subgraph. Scoring
(see :mod:`.fault_scoring`): graphs not synchronised before the first loss are excluded and
counted, failures count only after a deactivation and are decided from past samples only,
survivors are reported as survivors. Both per-edge weightings, k/N and k/d, are run on the same
graphs and legs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from scipy import stats

from syncgraph.plots import plot_faults
from syncgraph.topology import families
from . import fault_scoring as fsc
from . import frequencies as fq
from . import metrics as mt
from . import procedures as pr
from . import rules
from .common import DEFAULT_URL, Meter, Steps, header, print_table, rig_for, trial_seed, write_csv, write_results
from .protocol import Choice, Trials, resolve

NAME = "faults"
PAPER = "Fig. 4 and inset"
TRIALS = Trials(20, 2, rules.trial_count_reason(20, "twenty trials per d with independently generated random "
                                                    "connected d-regular graphs"))
PROTOCOL: dict[str, Choice] = {
    "modules": Choice(8, "paper: N = 8 robot modules", "paper"),
    "degrees": Choice((3, 4, 5, 6, 7), "paper: d from 3 to 7 (7 is all-to-all)", "paper"),
    "k": rules.K_RULE,
    "weightings": Choice(rules.WEIGHTINGS, "k/N is eq. 2's normalisation (the headline); k/d gives every node the "
                                           "same total coupling whatever d, so 'robustness grows with d' is not "
                                           "'more coupling'; both run on the same graphs", "paper"),
    "settle_s": Choice(8.0, "the 8 s the paper let each coupling value reach synchrony in Fig. 2A", "paper"),
    "sync_window_s": Choice(fsc.SYNC_WINDOW_S, "synchronised 'in the beginning' held over 2 s before the first loss "
                                               "(about four cycles at 2 Hz), so a passing peak does not count",
                            "default"),
    "sync_r": Choice(fsc.SYNC_R, "the paper's synchronisation threshold (Fig. 2A critical coupling, r > 0.90)",
                     "paper"),
    "interval_s": Choice(3.0, "paper, Fig. 4B: losses at 1.7, 4.2, 7.2, 9.6, 14.2 s, 3.1 s apart on average",
                         "paper"),
    "max_deactivations": Choice(6, "N - 2: with one active node left per side r is 1 by definition, so no later "
                                   "failure can be measured", "physics"),
    "arm": Choice(fsc.ARM, "paper: synchronised above r > 0.8 ...", "paper"),
    "fail": Choice(fsc.FAIL, "paper: ... then fell below r = 0.6 in at least one subgraph", "paper"),
    "band_hz": Choice(fsc.BAND_HZ, "paper, Materials and Methods: 3rd-order band-pass 1.7-3.5 Hz", "paper"),
    "rolling_samples": rules.ROLLING_RULE,
    "filter": Choice("causal", "a failure at time t is decided from samples up to t only (a zero-phase filter "
                               "would let later samples decide it)", "physics"),
    "frequencies": rules.FREQUENCIES_RULE,
    "mean_hz": rules.MEAN_HZ_RULE,
    "std_hz": rules.STD_HZ_RULE,
}
ALLOWED = {"frequencies": rules.FREQUENCY_VARIANTS}


def edges_for(modules: int, d: int, k: float, weighting: str, seed: int) -> list:
    """The trial's d-regular subgraphs with per-edge weight k/N or k/d."""
    if weighting == "k/N":
        return families.regular(modules, d, k, seed=seed)
    if weighting == "k/d":
        return families.regular(modules, d, k * modules / d, seed=seed)  # regular() divides by N
    raise ValueError(f"weighting must be one of {', '.join(rules.WEIGHTINGS)}, got {weighting!r}")


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/faults", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        degrees: Sequence[int] | None = None, quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """``trials`` graphs per degree and weighting; writes results.json, faults.csv and Fig. 4.

    ``degrees`` runs only those of the protocol's degrees (a shard of a parallel run).
    """
    p, table = resolve(PROTOCOL, params, ALLOWED)
    n_trials = TRIALS.count(quick, trials)
    run_degrees = [d for d in p["degrees"] if degrees is None or d in degrees]
    for w in p["weightings"]:
        edges_for(4, 3, 1.0, w, 0)  # refuse a bad weighting before any trial runs
    meter = Meter()
    rows: list[tuple[Any, ...]] = []
    traces: dict[str, Any] = {}
    per: dict[str, dict[int, list[dict[str, Any]]]] = {w: {} for w in p["weightings"]}
    with Steps("faults", len(run_degrees) * n_trials * len(p["weightings"]), quiet) as steps:
        for d in run_degrees:
            for trial in range(n_trials):
                s = trial_seed(seed, p["modules"], d, trial)
                for w in p["weightings"]:
                    res = one_graph(device_url, p, d, w, s, meter)
                    per[w].setdefault(d, []).append(res)
                    rows.append((w, d, trial, s, res["status"], res["count"], res["t_fail_s"],
                                 " ".join(map(str, res["order"]))))
                    key = f"d{d}"
                    if w == p["weightings"][0] and d in (3, 5) and key not in traces and res["status"] != fsc.EXCLUDED:
                        traces[key] = res["trace"]
                    steps.advance()
    weightings = {w: [summarise_degree(d, per[w][d]) for d in run_degrees] for w in p["weightings"]}
    results = header(NAME, table, n_trials, TRIALS.reason, device_url, seed, quick, meter)
    results.update({"degrees": weightings[p["weightings"][0]], "weightings": weightings,
                    "headline_weighting": p["weightings"][0], "traces": traces, "rows": rows,
                    "max_deactivations": p["max_deactivations"]})
    results["trend"] = {w: trend(e, p["max_deactivations"]) for w, e in weightings.items()}
    write_outputs(Path(out_dir), results, plots, quiet)
    return results


def summarise_degree(d: int, graphs: list[dict[str, Any]]) -> dict[str, Any]:
    """Per degree: graphs, excluded, survivors, and the failed graphs' counts with a t-interval."""
    failed = [g["count"] for g in graphs if g["status"] == fsc.FAILED]
    iv = mt.t_interval(failed) if failed else None
    scored = [g for g in graphs if g["status"] != fsc.EXCLUDED]
    return {"d": d, "n_graphs": len(graphs), "n_excluded": sum(g["status"] == fsc.EXCLUDED for g in graphs),
            "n_survivors": sum(g["status"] == fsc.SURVIVED for g in graphs), "n_failed": len(failed),
            "deactivations_to_failure": failed, "mean": None if iv is None else iv.mean,
            "ci95": [None, None] if iv is None else [iv.low, iv.high],
            "survivor_fraction": (sum(g["status"] == fsc.SURVIVED for g in scored) / len(scored)) if scored else None,
            "outcomes": [g["status"] if g["status"] != fsc.FAILED else g["count"] for g in graphs]}


def rank_values(entries: list[dict[str, Any]], max_deactivations: int) -> tuple[list[int], list[int]]:
    """(d, outcome) pairs of scored graphs; a survivor ranks above every failure (max + 1)."""
    xs, ys = [], []
    for e in entries:
        for o in e["outcomes"]:
            if o == fsc.EXCLUDED:
                continue
            xs.append(e["d"])
            ys.append(max_deactivations + 1 if o == fsc.SURVIVED else int(o))
    return xs, ys


def trend(entries: list[dict[str, Any]], max_deactivations: int) -> dict[str, Any]:
    """Spearman rank correlation of d with deactivations to failure (survivors ranked highest),
    over scored graphs; the paper's 'grows with d' holds when rho > 0 with p < 0.05."""
    xs, ys = rank_values(entries, max_deactivations)
    if len(set(xs)) < 2 or len(set(ys)) < 2:
        return {"rho": None, "p": None, "n": len(xs), "holds": False}
    res = stats.spearmanr(xs, ys)
    rho, pval = float(res.statistic), float(res.pvalue)
    return {"rho": rho, "p": pval, "n": len(xs), "holds": bool(rho > 0 and pval < 0.05)}


def median_outcome(entry: dict[str, Any], max_deactivations: int) -> float | None:
    """Median deactivations to failure over scored graphs, survivors ranked above every failure
    (a median that lands on a survivor is reported as max + 1, i.e. 'more than max')."""
    _, ys = rank_values([entry], max_deactivations)
    return float(np.median(ys)) if ys else None


def headline(results: Mapping[str, Any]) -> tuple[str, float | None]:
    t = results["trend"][results["headline_weighting"]]
    return "Spearman rho of d vs deactivations to failure", t["rho"]


def holds(results: Mapping[str, Any]) -> bool:
    """The paper's conclusion: failure tolerance grows with d (rank test, p < 0.05)."""
    return bool(results["trend"][results["headline_weighting"]]["holds"])


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, faults.csv, Fig. 4A/B and the inset, and the summary table."""
    write_results(out, results)
    write_csv(out / "faults.csv", ["weighting", "d", "trial", "graph_seed", "status", "deactivations_to_failure",
                                   "t_fail_s", "order"], results["rows"])
    if plots:
        plot_faults(out, results)
    print_table(f"faults (Fig. 4 inset), {results['plant']} plant",
                ["weighting", "d", "graphs", "excluded", "survivors", "failed", "mean of failed", "ci95"],
                [(w, e["d"], e["n_graphs"], e["n_excluded"], e["n_survivors"], e["n_failed"], e["mean"],
                  f"{e['ci95'][0]}..{e['ci95'][1]}") for w, es in results["weightings"].items() for e in es], quiet)


def one_graph(url: str, p: Mapping[str, Any], d: int, weighting: str, seed: int, meter: Meter) -> dict[str, Any]:
    """One graph on a fresh emulator: settle, lose modules one by one until a failure or the last."""
    modules = p["modules"]
    order = [int(m) for m in np.random.default_rng(seed).permutation(modules)[:p["max_deactivations"]]]
    edges = edges_for(modules, d, p["k"], weighting, seed)

    def order_r(tr: Any) -> np.ndarray:
        return fsc.causal_order(tr.time_s, tr.angles, tr.active, tuple(p["band_hz"]), p["rolling_samples"])

    with rig_for(url, modules, seed, meter) as rig:
        bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], seed).bases
        rig.push(pr.topology(modules, bases, edges))
        trace = rig.run(p["settle_s"])
        t_first = float(trace.time_s[-1]) + 1e-6
        times: list[float] = []
        if fsc.synchronised_before(trace.time_s, order_r(trace), t_first, p["sync_window_s"], p["sync_r"]):
            for m in order:
                times.append(float(trace.time_s[-1]) + 1e-6)
                rig.deactivate(m)
                trace.extend(rig.run(p["interval_s"]))
                if fsc.failure_time(trace.time_s, order_r(trace), times[0], p["arm"], p["fail"]) is not None:
                    break
    r = order_r(trace)
    sc = fsc.score(trace.time_s, r, times or [t_first], p["sync_window_s"], p["sync_r"], p["arm"], p["fail"])
    t0 = float(trace.time_s[0])
    step = max(1, len(trace) // 400)
    return {
        "status": sc.status, "count": sc.count, "t_fail_s": None if sc.t_fail_s is None else sc.t_fail_s - t0,
        "order": order[:len(times)],
        "trace": {"d": d, "weighting": weighting, "t_s": (trace.time_s[::step] - t0).tolist(),
                  "r_left": r[::step, 0].tolist(), "r_right": r[::step, 1].tolist(),
                  "deactivation_s": [t - t0 for t in times], "modules": order[:len(times)],
                  "failure_s": None if sc.t_fail_s is None else sc.t_fail_s - t0,
                  "edges_left": sorted({(e.src // 2, e.dst // 2) for e in edges if e.src % 2 == 0 and e.src < e.dst})},
    }
