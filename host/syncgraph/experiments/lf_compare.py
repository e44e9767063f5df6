"""Fig. 6: leader-follower against the CBE-learned network when each robot is lost in turn.

Protocol (paper, last Results section): five modules, out-of-phase target; leader-follower with
robot 1 (module 0) leading and no other links, against the complete subgraphs plus the links the
onboard learner found. The CBE network is learned once and the same structure is kept for every
trial, frozen while robots are out (relearning is a named variant); natural frequencies are the
same for every trial and both controllers. Each trial is a fresh start: its own emulator seed,
the same for both controllers so they meet matched conditions. Robots 1..5 are deactivated in
turn for 10 s, then 10 s of recovery; ten trials. Metrics per deactivated robot: m_i of eq. 4
(|r_L - r_R| over 200 segments of 50 ms) and the RMSE of the phase error from pi after a
3rd-order 1.5 Hz low-pass.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_lf
from syncgraph.recording.model import Recording
from syncgraph.topology import families
from . import frequencies as fq
from . import metrics as mt
from . import procedures as pr
from . import rules
from .cbe import LEARNED_WEIGHT_RULE, PROTOCOL as CBE_PROTOCOL, candidates, learn, learned_links, settings_from
from .common import DEFAULT_URL, Meter, Steps, header, print_table, rig_for, trial_seed, write_csv, write_results
from .protocol import Choice, Trials, resolve
from .rig import Candidate, Rig

NAME = "lf-compare"
PAPER = "Fig. 6"
TARGET = np.pi
CONTROLLERS = ("leader-follower", "cbe")
TRIALS = Trials(10, 2, rules.trial_count_reason(10, "both control algorithms were tested ten times"))
PROTOCOL: dict[str, Choice] = {
    "modules": Choice(5, "paper: five robots", "paper"),
    "k": rules.K_RULE,
    "lf_g": Choice(rules.G_RULE.value, "paper: leader-follower 'coupling strength was kept the same for each "
                                       "connection'; the one inter strength g = k of every experiment, weight g/N",
                   "paper"),
    "cbe_weight": LEARNED_WEIGHT_RULE,
    "learner_during_deactivation": Choice("frozen", "paper: 'for the deactivation tests with CBE algorithm, the same "
                                                    "network structure was kept'; 'relearning' restarts the learner "
                                                    "while a robot is out", "paper"),
    "network": Choice("once", "paper: the same network structure for every test: learned once (its own fresh start, "
                              "the same frequencies) and pushed as a fixed table; 'per-trial' learns it anew", "paper"),
    "frequencies_across_trials": Choice("same", "paper: 'these frequencies were kept the same for each trial (both "
                                                "for CBE and Leader-Follower)'; 'drawn' gives each trial its own",
                                        "paper"),
    "down_s": Choice(10.0, "paper: a deactivated unit was kept disabled for ten seconds", "paper"),
    "up_s": Choice(10.0, "paper: another ten seconds to recover", "paper"),
    "settle_s": Choice(8.0, "the 8 s the paper gave each setting to settle in Fig. 2A", "paper"),
    "baseline_s": Choice(10.0, "baseline m_i 'from steady-state runs with all units active' over a window as long "
                               "as a deactivation", "default"),
    "learn_timeout_s": Choice(90.0, "as Fig. 5's episodes", "default"),
    "verify_s": Choice(10.0, "the tested network must hold the target with every robot active (paper: the system "
                             "recovers 'back to the steady state at its target gait'): a lock must keep the "
                             "low-passed error within epsilon for 10 s, else the learner resumes with its links",
                       "paper"),
    "lowpass_hz": Choice(1.5, "paper, Materials and Methods: Fig. 6 phase difference low-passed at 1.5 Hz "
                              "(3rd order)", "paper"),
    "segment_s": Choice(0.05, "paper, eq. 4: 50 ms segments", "paper"),
    "frequencies": rules.FREQUENCIES_RULE,
    "mean_hz": rules.MEAN_HZ_RULE,
    "std_hz": rules.STD_HZ_RULE,
}
ALLOWED = {"learner_during_deactivation": ("frozen", "relearning"), "network": ("once", "per-trial"),
           "frequencies_across_trials": ("same", "drawn"), "frequencies": rules.FREQUENCY_VARIANTS}


def window_metrics(trace: Recording, t0: float, duration_s: float, lowpass_hz: float = 1.5,
                   segment_s: float = 0.05) -> tuple[float, float]:
    """(m of eq. 4, phase-error RMSE) over [t0, t0 + duration) using active nodes only.

    A deactivated robot's angles are stale on the coordinator (it sends nothing), so they are
    left out of both order parameters, as on the robots.
    """
    w = trace.window(t0, t0 + duration_s + 1e-9)
    keep = w.active.mean(axis=0) > 0.5
    m = mt.segment_difference_metric(w.time_s, w.angles[:, 0::2][:, keep[0::2]], w.angles[:, 1::2][:, keep[1::2]],
                                     float(w.time_s[0]), duration_s=float(w.time_s[-1] - w.time_s[0]),
                                     segment_s=segment_s)
    delta = pr.subgraphs(w, active_only=True).delta_signed
    smooth = an.lowpass_angle(delta, lowpass_hz, an.sample_rate(w.time_s))
    return m, mt.rmse(mt.phase_error(smooth, TARGET))


def _learner(p: Mapping[str, Any]) -> Any:
    """The learner's settings: Fig. 5's (the paper's) with this experiment's learned-link weight."""
    return settings_from({**{k: c.value for k, c in CBE_PROTOCOL.items()}, **p, "weight": p["cbe_weight"]}, TARGET)


def _deactivation_cycle(rig: Rig, p: Mapping[str, Any], relearn: Sequence[Candidate] | None) -> dict[str, Any]:
    """Baseline window, then each robot down for ``down_s`` and back for ``up_s``.

    With ``relearn`` (candidates) the onboard learner searches again while each robot is out, on top
    of the fixed network, and its links are cleared when the robot returns.
    """
    trace = rig.run(p["baseline_s"])
    base_m, base_rmse = window_metrics(trace, float(trace.time_s[0]), p["baseline_s"] - 0.1, p["lowpass_hz"],
                                       p["segment_s"])
    ms, rmses, decisions, after_lock = [], [], 0, 0
    for robot in range(p["modules"]):
        rig.deactivate(robot)
        if relearn is not None:
            rig.learner_stop()
            rig.learner_clear()
            rig.learner_configure(_learner(p), relearn)
            rig.learner_start()
        seg = rig.run(p["down_s"]) if relearn is None else _relearning(rig, p["down_s"])
        trace.extend(seg)
        m, e = window_metrics(seg, float(seg.time_s[0]), p["down_s"] - 0.1, p["lowpass_hz"], p["segment_s"])
        ms.append(m)
        rmses.append(e)
        decisions += len(seg.learner_events)
        acts = [e["action"] for e in seg.learner_events]
        after_lock += len(acts) - acts.index("lock") - 1 if "lock" in acts else 0
        if relearn is not None:
            rig.learner_stop()
            rig.learner_clear()
        rig.reactivate(robot)
        trace.extend(rig.run(p["up_s"]))
    return {"m": ms, "rmse": rmses, "baseline_m": base_m, "baseline_rmse": base_rmse, "trace": trace,
            "learner_decisions": decisions, "learner_decisions_after_lock": after_lock}


def _relearning(rig: Rig, seconds: float) -> Recording:
    """Run ``seconds`` with the learner kept searching: the learner stops at a lock, and the loss of a
    robot often leaves the error inside epsilon for the first checks, so it is started again (links and
    statistics kept) after every decision period in which it locked."""
    period_s = CBE_PROTOCOL["period_ms"].value / 1000.0
    done = min(period_s, seconds)
    seg = rig.run(done)
    seen = 0
    while done < seconds - 1e-9:
        if any(e["action"] == "lock" for e in seg.learner_events[seen:]):
            rig.learner_start()
        seen = len(seg.learner_events)
        step = min(period_s, seconds - done)
        seg.extend(rig.run(step))
        done += step
    return seg


def learn_network(rig: Rig, p: Mapping[str, Any], bases: list[int], rng: np.random.Generator) -> dict[str, Any]:
    """Learn the out-of-phase links on ``rig`` (complete subgraphs, learner from empty); the links kept."""
    modules = p["modules"]
    rig.push(pr.topology(modules, bases, pr.complete_both(modules, p["k"])))
    rig.run(p["settle_s"])
    cands = candidates(modules, TARGET, rng)
    tr, row = learn(rig, TARGET, _learner(p), cands,
                    p["learn_timeout_s"], verify_s=p["verify_s"])
    upto = [e for e in tr.learner_events if row["time_to_lock_s"] is None
            or e["t_s"] <= float(tr.time_s[0]) + row["time_to_lock_s"] + 1e-9]
    links = learned_links(upto, cands)
    rig.learner_stop()
    return {**row, "links": [(c.left, c.right, c.sign) for c in links]}


def cbe_edges(p: Mapping[str, Any], links: Sequence[Sequence[int]]) -> list:
    """Complete subgraphs plus the learned links as fixed edges of weight +-cbe_weight.

    A pair learned with both signs acts on the device as the sum of the two links (nothing); a
    table holds one edge per pair, so links of the same pair are summed and zeros dropped.
    """
    modules = p["modules"]
    net: dict[tuple[int, int], int] = {}
    for a, b, sign in links:
        net[(int(a), int(b))] = net.get((int(a), int(b)), 0) + int(sign)
    edges = pr.complete_both(modules, p["k"])
    for (a, b), total in sorted(net.items()):
        if total:
            edges += families.inter_links(modules, [(a, b)], abs(total) * p["cbe_weight"] * modules,
                                          1 if total > 0 else -1)
    return edges


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/lf-compare", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """``trials`` fresh starts of both controllers; results.json, lf_compare.csv, Fig. 6."""
    p, table = resolve(PROTOCOL, params, ALLOWED)
    n_trials = TRIALS.count(quick, trials)
    modules = p["modules"]
    meter = Meter()
    freq_seed = trial_seed(seed, modules)
    per: dict[str, list[dict[str, Any]]] = {c: [] for c in CONTROLLERS}
    learned: list[dict[str, Any]] = []
    seeds: list[int] = []
    relearn = p["learner_during_deactivation"] == "relearning"
    with Steps("lf-compare", 2 * n_trials + 1, quiet) as steps:
        network = None
        if p["network"] == "once":
            s_learn = trial_seed(seed, modules, 999_999)
            with rig_for(device_url, modules, s_learn, meter) as rig:
                bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], freq_seed).bases
                network = learn_network(rig, p, bases, np.random.default_rng(s_learn))
            learned.append(network)
        steps.advance()
        for trial in range(n_trials):
            s = trial_seed(seed, modules, trial)
            seeds.append(s)
            fseed = freq_seed if p["frequencies_across_trials"] == "same" else s
            with rig_for(device_url, modules, s, meter) as rig:
                bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], fseed).bases
                rig.push(pr.topology(modules, bases, families.leader_follower(modules, p["lf_g"], leader=0,
                                                                               leader_sign=-1)))
                rig.run(p["settle_s"])
                per["leader-follower"].append(_deactivation_cycle(rig, p, None))
            steps.advance()
            with rig_for(device_url, modules, s, meter) as rig:
                bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], fseed).bases
                net = network
                if net is None:
                    net = learn_network(rig, p, bases, np.random.default_rng(s))
                    learned.append(net)
                rig.push(pr.topology(modules, bases, cbe_edges(p, net["links"])))
                rig.run(p["settle_s"])
                rng = np.random.default_rng(s)
                per["cbe"].append(_deactivation_cycle(rig, p, candidates(modules, TARGET, rng) if relearn else None))
            steps.advance()
    controllers, details = summarise(per)
    results = header(NAME, table, n_trials, TRIALS.reason, device_url, seed, quick, meter)
    results.update({"controllers": controllers, "details": details, "learned": learned, "trial_seeds": seeds,
                    "comparison": paired(details),
                    "traces": {name: _trace(runs[0]["trace"]) for name, runs in per.items()}})
    write_outputs(Path(out_dir), results, plots, quiet)
    return results


def summarise(per: Mapping[str, list[dict[str, Any]]]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Per controller: per-robot means, worst robot and mean over robots, with spreads and t-intervals
    over independent trials."""
    controllers, details = {}, {}
    for name, runs in per.items():
        m = np.asarray([r["m"] for r in runs])
        e = np.asarray([r["rmse"] for r in runs])
        mean_e = e.mean(0)
        worst = int(np.argmax(mean_e))
        worst_iv = mt.t_interval(e[:, worst])
        mean_iv = mt.t_interval(e.mean(1))
        controllers[name] = {"m": m.mean(0).tolist(), "rmse": mean_e.tolist(), "worst_rmse": float(mean_e[worst]),
                             "mean_rmse": float(mean_e.mean())}
        details[name] = {"worst_robot": worst + 1,
                         "worst_rmse_std": float(e[:, worst].std(ddof=1)) if len(runs) > 1 else None,
                         "worst_rmse_ci95": [worst_iv.low, worst_iv.high],
                         "mean_rmse_std": float(e.mean(1).std(ddof=1)) if len(runs) > 1 else None,
                         "mean_rmse_ci95": [mean_iv.low, mean_iv.high],
                         "m_std": m.std(0, ddof=1).tolist() if len(runs) > 1 else None,
                         "baseline_m": float(np.mean([r["baseline_m"] for r in runs])),
                         "baseline_rmse": float(np.mean([r["baseline_rmse"] for r in runs])),
                         "rmse_per_trial": e.tolist(), "m_per_trial": m.tolist(),
                         "learner_decisions_while_out": int(sum(r.get("learner_decisions", 0) for r in runs)),
                         "learner_decisions_after_a_lock": int(sum(r.get("learner_decisions_after_lock", 0)
                                                                   for r in runs))}
    return controllers, details


def paired(details: Mapping[str, Any]) -> dict[str, Any]:
    """Leader-follower minus CBE, trial by trial (same seed, same frequencies): worst-robot and
    mean-over-robots RMSE differences with 95 % t-intervals. CBE is better where the interval is above 0."""
    lf, cb = (np.asarray(details[c]["rmse_per_trial"]) for c in CONTROLLERS)
    out: dict[str, Any] = {}
    for key, a, b in (("worst", lf[:, details["leader-follower"]["worst_robot"] - 1],
                       cb[:, details["cbe"]["worst_robot"] - 1]),
                      ("mean", lf.mean(1), cb.mean(1))):
        iv = mt.t_interval(a - b)
        out[key] = {"difference": iv.mean, "ci95": [iv.low, iv.high], "n": iv.n,
                    "cbe_better": bool(np.isfinite(iv.low) and iv.low > 0)}
    return out


def headline(results: Mapping[str, Any]) -> tuple[str, float | None]:
    c = results["controllers"]
    return ("worst-case RMSE ratio leader-follower / CBE",
            c["leader-follower"]["worst_rmse"] / c["cbe"]["worst_rmse"] if c["cbe"]["worst_rmse"] else None)


def holds(results: Mapping[str, Any]) -> bool:
    """The paper's conclusion: CBE beats leader-follower in the worst case and on average (paired t-intervals
    of the differences above zero; with one trial, the point values)."""
    cmp = results["comparison"]
    if cmp["worst"]["n"] < 2:
        return bool(cmp["worst"]["difference"] > 0 and cmp["mean"]["difference"] > 0)
    return bool(cmp["worst"]["cbe_better"] and cmp["mean"]["cbe_better"])


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, lf_compare.csv, Fig. 6 and the summary table."""
    controllers, details = results["controllers"], results["details"]
    write_results(out, results)
    write_csv(out / "lf_compare.csv", ["controller", "robot", "m", "rmse"],
              [(c, i + 1, v["m"][i], v["rmse"][i]) for c, v in controllers.items() for i in range(len(v["m"]))])
    if plots:
        plot_lf(out, results)
    print_table(f"lf-compare (Fig. 6), {results['plant']} plant",
                ["controller", "worst RMSE rad", "worst robot", "mean RMSE rad", "m per robot"],
                [(c, v["worst_rmse"], details[c]["worst_robot"], v["mean_rmse"], " ".join(f"{x:.2f}" for x in v["m"]))
                 for c, v in controllers.items()], quiet)


def _trace(tr: Recording) -> dict[str, Any]:
    t0 = float(tr.time_s[0])
    d = pr.subgraphs(tr, active_only=True).delta_signed
    step = max(1, len(tr) // 1500)
    return {"t_s": (tr.time_s[::step] - t0).tolist(), "phase_diff_rad": d[::step].tolist(),
            "active_modules": tr.active_modules[::step].astype(int).T.tolist()}
