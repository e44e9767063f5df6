"""Fig. 6: leader-follower against the CBE-learned network when each robot is lost in turn.

Protocol (paper, last Results section): five modules, out-of-phase target; leader-follower with
robot 1 (module 0) leading and no other links, against the complete subgraphs plus the links the
onboard learner found; the same natural frequencies for both (one emulator seed); robots 1..5
deactivated in turn for 10 s, then 10 s of recovery; ten repetitions. Metrics per deactivated
robot: m_i of eq. 4 (|r_L - r_R| over 200 segments of 50 ms) and the RMSE of the phase error from
pi after a 3rd-order 1.5 Hz low-pass. Star diagrams (Fig. 6A/B) and the RMSE bars (Fig. 6C).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_lf
from syncgraph.recording.model import Recording
from syncgraph.topology import families
from . import metrics as mt
from . import procedures as pr
from .cbe import WEIGHT_DEFAULT, candidates, learn
from .common import DEFAULT_URL, Meter, Steps, print_table, rig_for, trial_seed, write_csv, write_results
from .rig import LearnerSettings, Rig


NAME = "lf-compare"
PAPER = "Fig. 6"
TARGET = np.pi
K_DEFAULT = 200.0
LF_G_DEFAULT = 200.0
"""Leader-follower g (weight g/N = 40 per edge, the CBE network's intra weight), unstated in the
paper: followers track the leader within a few tenths of a radian while it is active."""


def window_metrics(trace: Recording, t0: float, duration_s: float, lowpass_hz: float = 1.5) -> tuple[float, float]:
    """(m of eq. 4, phase-error RMSE) over [t0, t0 + duration) using active nodes only.

    A deactivated robot's angles are stale on the coordinator (it sends nothing), so they are
    left out of both order parameters, as on the robots.
    """
    w = trace.window(t0, t0 + duration_s + 1e-9)
    # eq. 4 on the active legs: drop the columns of a robot that is out for most of the window
    keep = w.active.mean(axis=0) > 0.5
    m = mt.segment_difference_metric(w.time_s, w.angles[:, 0::2][:, keep[0::2]], w.angles[:, 1::2][:, keep[1::2]],
                                     float(w.time_s[0]), duration_s=float(w.time_s[-1] - w.time_s[0]))
    delta = pr.subgraphs(w, active_only=True).delta_signed
    smooth = an.lowpass_angle(delta, lowpass_hz, an.sample_rate(w.time_s))
    return m, mt.rmse(mt.phase_error(smooth, TARGET))


def _deactivation_cycle(rig: Rig, modules: int, down_s: float, up_s: float, baseline_s: float,
                        relearn: bool = False) -> dict[str, Any]:
    """Baseline window, then each robot down for ``down_s`` and back for ``up_s``.

    With ``relearn`` the onboard learner is restarted at each loss (links and statistics kept), so
    it can add or drop links while the robot is out; it stops again by itself once it locks.
    """
    trace = rig.run(baseline_s)
    base_m, base_rmse = window_metrics(trace, float(trace.time_s[0]), baseline_s - 0.1)
    ms, rmses = [], []
    for robot in range(modules):
        rig.deactivate(robot)
        if relearn:
            rig.learner_start()
        seg = rig.run(down_s)
        trace.extend(seg)
        m, e = window_metrics(seg, float(seg.time_s[0]), down_s - 0.1)
        ms.append(m)
        rmses.append(e)
        rig.reactivate(robot)
        trace.extend(rig.run(up_s))
    return {"m": ms, "rmse": rmses, "baseline_m": base_m, "baseline_rmse": base_rmse, "trace": trace}


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/lf-compare", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, modules: int = 5, k: float = K_DEFAULT, lf_g: float = LF_G_DEFAULT,
        weight: float = WEIGHT_DEFAULT, down_s: float | None = None, up_s: float | None = None,
        settle_s: float = 8.0, learn_timeout_s: float = 90.0, verify_s: float = 5.0, relearn_each_repetition: bool = True,
        learn_during_deactivation: bool = True, frequencies: str = "plant", quiet: bool = False,
        plots: bool = True) -> dict[str, Any]:
    """``trials`` repetitions (paper: 10) of both controllers; results.json, lf_compare.csv, Fig. 6."""
    out = Path(out_dir)
    reps = trials if trials is not None else (2 if quick else 10)
    down_s = down_s if down_s is not None else (5.0 if quick else 10.0)
    up_s = up_s if up_s is not None else (5.0 if quick else 10.0)
    meter = Meter()
    s = trial_seed(seed, modules)  # one seed: the same legs (natural frequencies) for both controllers
    bases = pr.bases_for(modules, frequencies, s)
    rng = np.random.default_rng(s)
    per: dict[str, list[dict[str, Any]]] = {"leader-follower": [], "cbe": []}
    learned: list[dict[str, Any]] = []
    with Steps("lf-compare", 2 * reps, quiet) as steps:
        with rig_for(device_url, modules, s, meter) as rig:
            rig.push(pr.topology(modules, bases, families.leader_follower(modules, lf_g, leader=0, leader_sign=-1)))
            rig.run(settle_s)
            for _ in range(reps):
                per["leader-follower"].append(_deactivation_cycle(rig, modules, down_s, up_s, down_s))
                steps.advance()
        with rig_for(device_url, modules, s, meter) as rig:
            rig.push(pr.topology(modules, bases, pr.complete_both(modules, k)))
            rig.run(settle_s)
            for rep in range(reps):
                if rep == 0 or relearn_each_repetition:
                    settings = LearnerSettings(target_rad=TARGET, weight=weight)
                    _, row = learn(rig, TARGET, settings, candidates(modules, TARGET, rng), learn_timeout_s,
                                   verify_s=verify_s)
                    learned.append(row)
                    if not learn_during_deactivation:
                        rig.learner_stop()  # links stay; the network is fixed during the test
                per["cbe"].append(_deactivation_cycle(rig, modules, down_s, up_s, down_s,
                                                      relearn=learn_during_deactivation))
                steps.advance()
    controllers, details = {}, {}
    for name, runs in per.items():
        m = np.asarray([r["m"] for r in runs])
        e = np.asarray([r["rmse"] for r in runs])
        mean_e = e.mean(0)
        worst = int(np.argmax(mean_e))
        controllers[name] = {"m": m.mean(0).tolist(), "rmse": mean_e.tolist(), "worst_rmse": float(mean_e[worst]),
                             "mean_rmse": float(mean_e.mean())}
        details[name] = {"worst_robot": worst + 1, "worst_rmse_std": float(e[:, worst].std(ddof=1)) if len(runs) > 1 else None,
                         "mean_rmse_std": float(e.mean(1).std(ddof=1)) if len(runs) > 1 else None,
                         "m_std": m.std(0, ddof=1).tolist() if len(runs) > 1 else None,
                         "baseline_m": float(np.mean([r["baseline_m"] for r in runs])),
                         "baseline_rmse": float(np.mean([r["baseline_rmse"] for r in runs])),
                         "rmse_per_repetition": e.tolist(), "m_per_repetition": m.tolist()}
    results = {
        "experiment": NAME,
        "controllers": controllers,
        "details": details,
        "learned": learned,
        "traces": {name: _trace(runs[0]["trace"]) for name, runs in per.items()},
        "choices": {**meter.rig_choices(), "k": k, "lf_g": lf_g, "lf_edge_weight": lf_g / modules, "cbe_weight": weight,
                    "leader": "robot 1 (module 0)", "down_s": down_s, "up_s": up_s, "settle_s": settle_s,
                    "relearn_each_repetition": relearn_each_repetition, "verify_s": verify_s,
                    "learn_during_deactivation": learn_during_deactivation, "frequencies": frequencies,
                    "nodes": "active nodes only in m and the phase error", "lowpass_hz": 1.5,
                    "repetitions": "sequential in one session per controller, so each starts from another state",
                    "worst_and_mean": "over robots of the per-robot mean RMSE across repetitions"},
        "quick": quick, "seed": seed, "device": device_url, "device_seconds": meter.device_seconds, **meter.law_summary(),
    }
    write_results(out, results)
    write_csv(out / "lf_compare.csv", ["controller", "robot", "m", "rmse"],
              [(c, i + 1, v["m"][i], v["rmse"][i]) for c, v in controllers.items() for i in range(modules)])
    if plots:
        plot_lf(out, results)
    print_table("lf-compare (Fig. 6)", ["controller", "worst RMSE rad", "worst robot", "mean RMSE rad", "m per robot"],
                [(c, v["worst_rmse"], details[c]["worst_robot"], v["mean_rmse"], " ".join(f"{x:.2f}" for x in v["m"]))
                 for c, v in controllers.items()], quiet)
    return results


def _trace(tr: Recording) -> dict[str, Any]:
    t0 = float(tr.time_s[0])
    d = pr.subgraphs(tr, active_only=True).delta_signed
    step = max(1, len(tr) // 1500)
    return {"t_s": (tr.time_s[::step] - t0).tolist(), "phase_diff_rad": d[::step].tolist(),
            "active_modules": tr.active_modules[::step].astype(int).T.tolist()}
