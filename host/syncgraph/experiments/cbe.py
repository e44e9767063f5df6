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
from typing import Any, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_cbe
from syncgraph.recording.model import Recording
from . import procedures as pr
from .common import DEFAULT_URL, Meter, Steps, print_table, rig_for, trial_seed, write_csv, write_results
from .rig import Candidate, LearnerSettings, Rig

NAME = "cbe"
PAPER = "Fig. 5"
K_DEFAULT = 200.0
WEIGHT_DEFAULT = 60.0
"""|g| of a learned link as an edge weight (comparator units), unstated in the paper. 15..60 all lock
to both targets on the emulator; 60 also gives the lf-compare network the lowest worst-case error."""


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
        seed: int = 1, quick: bool = False, *, modules: int = 5, k: float = K_DEFAULT,
        weight: float = WEIGHT_DEFAULT, settle_s: float = 5.0, hold_s: float | None = None,
        timeout_s: float | None = None, verify_s: float = 5.0, frequencies: str = "plant", quiet: bool = False,
        plots: bool = True) -> dict[str, Any]:
    """``trials`` episodes (default 6) alternating pi, 0, pi, ...; results.json, cbe.csv and Fig. 5."""
    out = Path(out_dir)
    episodes = trials if trials is not None else (2 if quick else 6)
    hold_s = hold_s if hold_s is not None else (2.0 if quick else 5.0)
    timeout_s = timeout_s if timeout_s is not None else (40.0 if quick else 90.0)
    meter = Meter()
    s = trial_seed(seed, modules)
    rng = np.random.default_rng(s)
    targets = [np.pi if i % 2 == 0 else 0.0 for i in range(episodes)]
    rows: list[dict[str, Any]] = []
    false_locks: list[int] = []
    with Steps("cbe", episodes, quiet) as steps, rig_for(device_url, modules, s, meter) as rig:
        rig.push(pr.topology(modules, pr.bases_for(modules, frequencies, s), pr.complete_both(modules, k)))
        full = rig.run(settle_s)
        for target in targets:
            full.mark("target", float(target))
            settings = LearnerSettings(target_rad=float(target), weight=weight)
            tr, row = learn(rig, target, settings, candidates(modules, target, rng), timeout_s, verify_s=verify_s)
            false_locks.append(row.pop("false_locks"))
            if row["locked"]:
                full.mark("lock", float(target), t_s=float(tr.time_s[0]) + row["time_to_lock_s"])
            full.extend(tr)
            full.extend(rig.run(hold_s))
            rows.append(row)
            steps.advance(rec=tr)
    results = {
        "experiment": NAME,
        "episodes": rows,
        "traces": _traces(full),
        "false_locks": false_locks,
        "choices": {**meter.rig_choices(), "k": k, "weight": weight, "period_ms": 1350, "epsilon_rad": 0.5, "ucb_c": 0.5, "lock_cycles": 2,
                    "candidates": "25 with the target's sign (every pair) + 15 random pairs with the other, per episode",
                    "verify_s": verify_s,
                    "lock_rule": "the learner's lock (2 decisions within epsilon); with verify_s > 0 the lock must "
                                 "also hold for verify_s (0.9 Hz low-passed error within epsilon), else the learner "
                                 "resumes with its links kept (false_locks counts these)",
                    "hold_after_lock_s": hold_s, "timeout_s": timeout_s, "frequencies": frequencies,
                    "lowpass_hz": 0.9},
        "quick": quick, "seed": seed, "device": device_url, "device_seconds": meter.device_seconds, **meter.law_summary(),
    }
    write_results(out, results)
    write_csv(out / "cbe.csv", ["episode", "target_rad", "locked", "time_to_lock_s", "decisions", "positive_links",
                                "negative_links"],
              [(i, r["target_rad"], r["locked"], r["time_to_lock_s"], r["decisions"], r["positive_links"],
                r["negative_links"]) for i, r in enumerate(rows)])
    if plots:
        plot_cbe(out, results)
    print_table("cbe (Fig. 5)", ["episode", "target", "locked", "time to lock s", "decisions", "+links", "-links"],
                [(i, "pi" if r["target_rad"] else "0", r["locked"], r["time_to_lock_s"], r["decisions"],
                  r["positive_links"], r["negative_links"]) for i, r in enumerate(rows)], quiet)
    return results


def _traces(tr: Recording) -> dict[str, Any]:
    """Fig. 5A-C: low-passed mean phase difference, per-robot differences, link counts over time."""
    t0 = float(tr.time_s[0])
    fs = an.sample_rate(tr.time_s)
    d = pr.subgraphs(tr, active_only=False).delta_signed
    smooth = an.wrap_pi(an.lowpass_angle(d, 0.9, fs))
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
