"""Fig. 4 and its inset: deactivations a d-regular network tolerates before it desynchronises.

Protocol (paper, Results): N = 8, random connected d-regular subgraphs, d = 3..7, twenty
graphs per d; modules deactivated one at a time in random order (a deactivated module neither
sends nor receives, the coordinator keeps its last angles, its legs run at base); angles
band-passed 1.7-3.5 Hz (3rd order), order parameters of the active nodes rolling-averaged over
10 samples; desynchronised when r, after exceeding 0.8, falls below 0.6 in a subgraph. The
inset is the mean count with a 95 % t-interval.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_faults
from syncgraph.recording.model import Recording
from syncgraph.topology import families
from . import metrics as mt
from . import procedures as pr
from .common import DEFAULT_URL, Meter, Steps, print_table, rig_for, trial_seed, write_csv, write_results


NAME = "faults"
PAPER = "Fig. 4 and inset"
K_DEFAULT = 400.0
"""Intra coupling (weight k/N per edge), unstated in the paper; the same as sparse (Fig. S3), the
smallest k at which 3-regular graphs start synchronised (at k = 200 none of twenty did)."""
BAND_HZ = (1.7, 3.5)
ARM, FAIL = 0.8, 0.6


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/faults", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, modules: int = 8, degrees: Sequence[int] = (3, 4, 5, 6, 7),
        k: float = K_DEFAULT, settle_s: float | None = None, interval_s: float | None = None,
        max_deactivations: int | None = None, frequencies: str = "plant", quiet: bool = False,
        plots: bool = True) -> dict[str, Any]:
    """``trials`` graphs per degree (paper: 20); writes results.json, faults.csv and Fig. 4."""
    out = Path(out_dir)
    trials = trials if trials is not None else (3 if quick else 20)
    settle_s = settle_s if settle_s is not None else (5.0 if quick else 8.0)
    interval_s = interval_s if interval_s is not None else 3.0
    max_deact = max_deactivations if max_deactivations is not None else modules - 2
    meter = Meter()
    entries, rows, traces, censored, unsynced = [], [], {}, {}, {}
    with Steps("faults", len(degrees) * trials, quiet) as steps:
        for d in degrees:
            counts = []
            for trial in range(trials):
                s = trial_seed(seed, modules, d, trial)
                res = _one_graph(device_url, modules, d, k, s, settle_s, interval_s, max_deact, frequencies, meter)
                counts.append(res["count"])
                rows.append((d, trial, s, res["count"], res["t_fail"], " ".join(map(str, res["order"]))))
                censored[d] = censored.get(d, 0) + int(res["t_fail"] is None)
                unsynced[d] = unsynced.get(d, 0) + int(not res["synchronised"])
                if d in (3, 5) and f"d{d}" not in traces and res["synchronised"]:
                    traces[f"d{d}"] = res["trace"]
                steps.advance()
            iv = mt.t_interval(counts)
            entries.append({"d": d, "deactivations_to_failure": counts, "mean": iv.mean, "ci95": [iv.low, iv.high]})
    results = {
        "experiment": NAME,
        "degrees": entries,
        "traces": traces,
        "censored": {str(d): c for d, c in censored.items()},
        "unsynchronised_at_start": {str(d): c for d, c in unsynced.items()},
        "choices": {**meter.rig_choices(), "k": k, "edge_weight": k / modules, "settle_s": settle_s, "interval_s": interval_s,
                    "max_deactivations": max_deact, "frequencies": frequencies, "band_hz": list(BAND_HZ),
                    "rolling_samples": 10, "arm": ARM, "fail": FAIL,
                    "r_nodes": "active nodes only (a deactivated node's angle is stale, not measured)",
                    "count": "deactivations made when the failure happened; a graph that survived "
                             f"max_deactivations counts max_deactivations + 1 (censored)"},
        "quick": quick, "seed": seed, "device": device_url, "device_seconds": meter.device_seconds, **meter.law_summary(),
    }
    results["rows"] = rows
    write_outputs(out, results, plots, quiet)
    return results


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, faults.csv, Fig. 4A/B and the inset, and the summary table."""
    entries, censored = results["degrees"], results["censored"]
    write_results(out, results)
    write_csv(out / "faults.csv", ["d", "trial", "graph_seed", "deactivations_to_failure", "t_fail_s", "order"],
              results["rows"])
    if plots:
        plot_faults(out, results)
    print_table("faults (Fig. 4 inset)", ["d", "graphs", "mean", "ci95 low", "ci95 high", "survived all"],
                [(e["d"], len(e["deactivations_to_failure"]), e["mean"], e["ci95"][0], e["ci95"][1],
                  censored.get(str(e["d"]), 0)) for e in entries], quiet)


def filtered_order(trace: Recording) -> tuple[np.ndarray, np.ndarray]:
    """Fig. 4's processing: band-passed angles -> active-node r per side -> 10-sample rolling mean."""
    fs = an.sample_rate(trace.time_s)
    theta = an.bandpass_angle(trace.angles, BAND_HZ[0], BAND_HZ[1], fs)
    sg = pr.subgraphs(trace, active_only=True, theta=theta)
    return an.rolling_mean(sg.r_left, 10), an.rolling_mean(sg.r_right, 10)


def failure_time(trace: Recording) -> float | None:
    """Device time of the first desynchronisation in the trace, or None."""
    rl, rr = filtered_order(trace)
    i = mt.desync_index(np.stack([rl, rr], 1), ARM, FAIL)
    return None if i is None else float(trace.time_s[i])


def _armed(trace: Recording) -> bool:
    """Both subgraphs above the arming level at the end of a window (filtered as in Fig. 4)."""
    rl, rr = filtered_order(trace)
    tail = max(1, len(trace) // 4)
    return bool(np.all(rl[-tail:] > ARM) and np.all(rr[-tail:] > ARM))


def _one_graph(url: str, modules: int, d: int, k: float, seed: int, settle_s: float, interval_s: float,
               max_deact: int, frequencies: str, meter: Meter) -> dict[str, Any]:
    order = [int(m) for m in np.random.default_rng(seed).permutation(modules)[:max_deact]]
    with rig_for(url, modules, seed, meter) as rig:
        rig.push(pr.topology(modules, pr.bases_for(modules, frequencies, seed), families.regular(modules, d, k, seed=seed)))
        # The transient from random phases is not a failure: analysis starts 2 s before the first loss.
        # The paper deactivated synchronised networks, so settle (up to three times) until both
        # subgraphs are above the arming level; a graph that never gets there fails with no loss.
        rig.run(max(settle_s - 2.0, 0.0))
        trace = rig.run(min(2.0, settle_s))
        for _ in range(2):
            if _armed(trace):
                break
            rig.run(max(settle_s - 2.0, 0.0))
            trace = rig.run(min(2.0, settle_s))
        if not _armed(trace):
            return {"count": 0, "t_fail": 0.0, "order": [], "synchronised": False,
                    "trace": {"d": d, "t_s": [], "r_left": [], "r_right": [], "deactivation_s": [], "modules": [],
                              "failure_s": 0.0, "edges_left": []}}
        times: list[float] = []
        for m in order:
            rig.deactivate(m)
            times.append(float(trace.time_s[-1]))
            trace.extend(rig.run(interval_s))
            if failure_time(trace) is not None:
                trace.extend(rig.run(1.5))  # a tail so the zero-phase filter sees past the failure
                break
    t_fail = failure_time(trace)
    count = mt.deactivations_before(t_fail, times, len(order))
    t0 = float(trace.time_s[0])
    rl, rr = filtered_order(trace)
    step = max(1, len(trace) // 400)
    return {
        "count": count, "t_fail": None if t_fail is None else t_fail - t0, "order": order, "synchronised": True,
        "trace": {"d": d, "t_s": (trace.time_s[::step] - t0).tolist(), "r_left": rl[::step].tolist(),
                  "r_right": rr[::step].tolist(), "deactivation_s": [t - t0 for t in times],
                  "modules": order[:len(times)], "failure_s": None if t_fail is None else t_fail - t0,
                  "edges_left": sorted({(e.src // 2, e.dst // 2) for e in families.regular(modules, d, k, seed=seed)
                                        if e.src % 2 == 0 and e.src < e.dst})},
    }
