"""Fig. 5: the onboard CBE edge learner locking to alternating phase targets.

Protocol (paper, Results and Materials and Methods): five modules, internally synchronised
left and right subgraphs (all-to-all, large k), no inter links at the start of an episode;
targets alternate between out-of-phase (pi) and in-phase (0); 40 candidates (all 25 left-right
pairs with the target's sign plus 15 random pairs with the other sign: 25 negative and 15
positive for pi, the reverse for 0); decision period 1.35 s; epsilon 0.5 rad; c = 0.5; two
confirming decisions to lock; links cleared at each new target. The learner runs on the
coordinator; the host only configures it and reads its decisions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_cbe
from syncgraph.recording.model import Recording
from syncgraph.errors import SyncgraphError
from . import frequencies as fq
from . import metrics as mt
from . import procedures as pr
from . import rules
from .common import DEFAULT_URL, Meter, Steps, header, print_table, rig_for, trial_seed, write_csv, write_results
from .protocol import Choice, Trials, resolve
from .rig import Candidate, LearnerSettings, Rig

NAME = "cbe"
PAPER = "Fig. 5"
TRIALS = Trials(10, 2, "the paper shows a representative learning sequence; 10 fresh starts (each one "
                       "out-of-phase and one in-phase episode), the count of its Fig. 6 tests of this learner")
LEARNED_WEIGHT_RULE = Choice(rules.G_RULE.value / 5, "paper: the learned links have 'a fixed strength |g|' 'as "
                                                     "earlier', i.e. Fig. 2B's inter links: weight g/N (eq. 3) with "
                                                     "N = 5 and g = k", "paper")
PROTOCOL: dict[str, Choice] = {
    "modules": Choice(5, "paper: a five-module network", "paper"),
    "k": rules.K_RULE,
    "weight": LEARNED_WEIGHT_RULE,
    "period_ms": Choice(1350, "paper: decision cycle with a period of 1.35 s", "paper"),
    "epsilon_rad": Choice(0.5, "paper: allowable error 0.50 rad", "paper"),
    "ucb_c": Choice(0.5, "paper: exploration constant 0.5", "paper"),
    "lock_cycles": Choice(2, "paper: within tolerance for two consecutive decision cycles", "paper"),
    "verify_s": Choice(0.0, "the paper's lock rule alone; a host-side check that the lock holds for this long "
                            "is a named variant", "paper"),
    "settle_s": Choice(5.0, "internal synchrony before the first episode (the paper starts from synchronised "
                            "subgraphs); a few seconds at k = 200", "default"),
    "hold_s": Choice(5.0, "time shown after a lock before the next target", "default"),
    "timeout_s": Choice(90.0, "an episode that has not locked after 90 s (about 66 decisions, more than the 40 "
                              "candidates) is reported as not locked", "default"),
    "lowpass_hz": Choice(0.9, "paper, Materials and Methods: Fig. 5A low-passed at 0.9 Hz", "paper"),
    "frequencies": rules.FREQUENCIES_RULE,
    "mean_hz": rules.MEAN_HZ_RULE,
    "std_hz": rules.STD_HZ_RULE,
}
ALLOWED = {"frequencies": rules.FREQUENCY_VARIANTS}
TARGETS = (np.pi, 0.0)
"""Each trial: an out-of-phase episode, then an in-phase one (Fig. 5 alternates its targets)."""


def settings_from(p: Mapping[str, Any], target_rad: float) -> LearnerSettings:
    return LearnerSettings(target_rad=float(target_rad), weight=float(p["weight"]), period_ms=int(p["period_ms"]),
                           epsilon_rad=float(p["epsilon_rad"]), ucb_c=float(p["ucb_c"]),
                           lock_cycles=int(p["lock_cycles"]))


def learned_links(events: Sequence[dict[str, Any]], cands: Sequence[Candidate]) -> list[Candidate]:
    """The links the learner holds after ``events`` (kept after a try, not removed since).

    Raises:
        SyncgraphError: the reconstruction disagrees with the learner's own link counts.
    """
    active: dict[int, Candidate] = {}
    pending: int | None = None
    for e in events:
        act = str(e["action"]).split(".")[-1]
        c = int(e["candidate"])
        if act == "try_link":
            pending = c
        elif act == "keep" and pending is not None:
            active[pending] = cands[pending]
            pending = None
        elif act == "remove":
            active.pop(c, None)
            pending = None
    kept = [c for c in active.values()]
    if events:
        last = events[-1]
        pos, neg = sum(c.sign > 0 for c in kept), sum(c.sign < 0 for c in kept)
        held = pending is not None and str(last["action"]).split(".")[-1] == "try_link"
        want_pos = int(last["positive"]) - (1 if held and cands[pending].sign > 0 else 0)
        want_neg = int(last["negative"]) - (1 if held and cands[pending].sign < 0 else 0)
        if (pos, neg) != (want_pos, want_neg):
            raise SyncgraphError(f"learned links rebuilt from the events ({pos}+, {neg}-) differ from the learner's "
                                 f"counts ({want_pos}+, {want_neg}-)")
    return kept


def candidates(modules: int, target_rad: float, rng: np.random.Generator, n_major: int = 25,
               n_minor: int = 15) -> list[Candidate]:
    """The paper's candidate set: ``n_major`` links with the target's sign, ``n_minor`` with the other.

    Negative links pull the sides apart (target pi), positive ones together (target 0). With
    five modules there are exactly 25 left-right pairs, so the major sign covers every pair.
    """
    pairs = [(a, b) for a in range(modules) for b in range(modules)]
    major = -1 if abs(an.wrap_pi(target_rad)) > np.pi / 2 else 1
    if n_major > len(pairs) or n_minor > len(pairs):
        raise ValueError(f"{modules} modules have only {len(pairs)} left-right pairs")
    pick_major = rng.choice(len(pairs), n_major, replace=False)
    pick_minor = rng.choice(len(pairs), n_minor, replace=False)
    out = [Candidate(*pairs[i], major) for i in sorted(pick_major)] + \
          [Candidate(*pairs[i], -major) for i in sorted(pick_minor)]
    order = rng.permutation(len(out))
    return [out[i] for i in order]


def learn(rig: Rig, target_rad: float, settings: LearnerSettings, cands: Sequence[Candidate], timeout_s: float,
          chunk_s: float = 2.7, verify_s: float = 0.0) -> tuple[Recording, dict[str, Any]]:
    """One episode: clear links, configure, start, run until the learner locks or ``timeout_s`` passes.

    With ``verify_s`` > 0 a lock must also hold: if the low-passed phase error leaves epsilon
    within ``verify_s`` after the lock (a lock on a passing coincidence with too few links), the
    learner is started again with its links and statistics kept, and the episode goes on.
    """
    rig.learner_stop()
    rig.learner_clear()
    rig.learner_configure(settings, cands)
    rig.learner_start()
    trace = rig.run(chunk_s)
    t0 = float(trace.time_s[0]) if len(trace) else 0.0
    relocks = 0
    checked_until = -np.inf
    while True:
        lock = next((e for e in trace.learner_events if e["action"] == "lock" and e["t_s"] > checked_until), None)
        if lock is not None:
            if verify_s <= 0:
                break
            seg = rig.run(verify_s)
            trace.extend(seg)
            if _holds(seg, target_rad, settings.epsilon_rad):
                break
            relocks += 1
            checked_until = lock["t_s"]
            trace.mark("false_lock", float(target_rad), t_s=lock["t_s"])
            rig.learner_start()
            lock = None
            continue
        if float(trace.time_s[-1]) - t0 >= timeout_s:
            break
        trace.extend(rig.run(chunk_s))
    upto = [e for e in trace.learner_events if lock is None or e["t_s"] <= lock["t_s"]]
    last = lock if lock is not None else (trace.learner_events[-1] if trace.learner_events else None)
    return trace, {
        "target_rad": float(target_rad),
        "locked": lock is not None,
        "time_to_lock_s": None if lock is None else lock["t_s"] - t0,
        "decisions": len(upto),
        "positive_links": 0 if last is None else last["positive"],
        "negative_links": 0 if last is None else last["negative"],
        "false_locks": relocks,
    }


def _holds(seg: Recording, target_rad: float, epsilon_rad: float) -> bool:
    """Whether the low-passed (0.9 Hz) mean phase error stays within epsilon over a window."""
    d = pr.subgraphs(seg, active_only=False).delta_signed
    err = an.wrap_pi(an.lowpass_angle(d, 0.9, an.sample_rate(seg.time_s)) - target_rad)
    return bool(np.max(np.abs(err)) < epsilon_rad)


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/cbe", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """``trials`` fresh emulators, each an out-of-phase then an in-phase episode; results.json, cbe.csv, Fig. 5."""
    p, table = resolve(PROTOCOL, params, ALLOWED)
    n_trials = TRIALS.count(quick, trials)
    modules = p["modules"]
    meter = Meter()
    rows: list[dict[str, Any]] = []
    false_locks: list[int] = []
    shown: Recording | None = None
    with Steps("cbe", n_trials * len(TARGETS), quiet) as steps:
        for trial in range(n_trials):
            s = trial_seed(seed, modules, trial)
            rng = np.random.default_rng(s)
            with rig_for(device_url, modules, s, meter) as rig:
                bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], s).bases
                rig.push(pr.topology(modules, bases, pr.complete_both(modules, p["k"])))
                full = rig.run(p["settle_s"])
                for target in TARGETS:
                    full.mark("target", float(target))
                    tr, row = learn(rig, target, settings_from(p, target), candidates(modules, target, rng),
                                    p["timeout_s"], verify_s=p["verify_s"])
                    false_locks.append(row.pop("false_locks"))
                    if row["locked"]:
                        full.mark("lock", float(target), t_s=float(tr.time_s[0]) + row["time_to_lock_s"])
                    full.extend(tr)
                    full.extend(rig.run(p["hold_s"]))
                    rows.append({"trial": trial, "seed": s, **row})
                    steps.advance(rec=tr)
            if shown is None:
                shown = full
    results = header(NAME, table, n_trials, TRIALS.reason, device_url, seed, quick, meter)
    results.update({"episodes": rows, "traces": _traces(shown, p["lowpass_hz"]), "false_locks": false_locks})
    write_outputs(Path(out_dir), results, plots, quiet)
    return results


def headline(results: Mapping[str, Any]) -> tuple[str, float | None]:
    eps = results["episodes"]
    return "fraction of episodes locked", sum(e["locked"] for e in eps) / len(eps)


def net_sign_test(net: Sequence[int], target_rad: float) -> tuple[bool, float, float, float, int]:
    """Whether the net link counts at lock lie on the target's side of 0 (negative for pi, positive
    for 0): the 95 % t-interval with two or more locks, the single value otherwise."""
    want = -1 if target_rad else 1
    if not net:
        return False, float("nan"), float("nan"), float("nan"), 0
    if len(net) == 1:
        return net[0] * want > 0, float(net[0]), float(net[0]), float(net[0]), 1
    iv = mt.t_interval(net)
    return bool(iv.high < 0 if want < 0 else iv.low > 0), iv.mean, iv.low, iv.high, iv.n


def holds(results: Mapping[str, Any]) -> bool:
    """The paper's conclusion: the learner locks to both targets (every episode), with net links of the
    target's sign (95 % t-interval)."""
    for target in TARGETS:
        es = [e for e in results["episodes"] if abs(e["target_rad"] - target) < 1e-6]
        net = [e["positive_links"] - e["negative_links"] for e in es if e["locked"]]
        if not es or len(net) < len(es) or not net_sign_test(net, target)[0]:
            return False
    return True


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, cbe.csv, Fig. 5 and the summary table."""
    rows = results["episodes"]
    write_results(out, results)
    write_csv(out / "cbe.csv", ["trial", "target_rad", "locked", "time_to_lock_s", "decisions", "positive_links",
                                "negative_links"],
              [(r["trial"], r["target_rad"], r["locked"], r["time_to_lock_s"], r["decisions"], r["positive_links"],
                r["negative_links"]) for r in rows])
    if plots:
        plot_cbe(out, results)
    print_table(f"cbe (Fig. 5), {results['plant']} plant",
                ["trial", "target", "locked", "time to lock s", "decisions", "+links", "-links"],
                [(r["trial"], "pi" if r["target_rad"] else "0", r["locked"], r["time_to_lock_s"], r["decisions"],
                  r["positive_links"], r["negative_links"]) for r in rows], quiet)


def _traces(tr: Recording, lowpass_hz: float) -> dict[str, Any]:
    """Fig. 5A-C: low-passed mean phase difference, per-robot differences, link counts over time."""
    t0 = float(tr.time_s[0])
    fs = an.sample_rate(tr.time_s)
    d = pr.subgraphs(tr, active_only=False).delta_signed
    smooth = an.wrap_pi(an.lowpass_angle(d, lowpass_hz, fs))
    robots = an.wrap_pi(tr.left - tr.right)
    step = max(1, len(tr) // 1500)
    return {
        "t_s": (tr.time_s[::step] - t0).tolist(),
        "phase_diff_rad": smooth[::step].tolist(),
        "robot_phase_diff_rad": robots[::step].T.tolist(),
        "targets": [(t - t0, v) for t, lab, v in tr.marks if lab == "target"],
        "locks": [(t - t0, v) for t, lab, v in tr.marks if lab == "lock"],
        "links": [(e["t_s"] - t0, e["positive"], e["negative"], e["action"]) for e in tr.learner_events],
    }
