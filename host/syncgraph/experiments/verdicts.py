"""Our numbers beside the paper's, each with a stated test and, when it fails, the reason from the run.

Where the paper gives an error bar, a number agrees when the paper's interval (value +- bar)
overlaps our 95 % t-interval over independent trials. Trends use a Spearman rank correlation
(agree: the paper's sign with p < 0.05). Qualitative claims use the threshold named in the row.
Every row says whether the quantity was fitted (its agreement is by construction) or predicted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence

import numpy as np

from . import metrics as mt
from . import cbe as cbe_mod
from . import phase as phase_mod
from .faults import median_outcome

FIT, PREDICTION = "fit", "prediction"
PHASE_TOL_RAD = phase_mod.END_TOLERANCE_RAD
"""Tolerance of a qualitative phase claim (~pi, ~0): the learner's epsilon, the paper's own tolerance."""


@dataclass(frozen=True)
class Row:
    """One comparison: the claim, fitted or predicted, the paper's value, ours, the verdict, the test, why."""

    claim: str
    kind: str
    paper: str
    ours: str
    ok: Optional[bool]
    test: str
    why: str = ""


def f(x: Any, nd: int = 2) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{nd}f}"


def interval(x: Sequence[float]) -> tuple[float, float, float, int]:
    """(mean, low, high, n) of a 95 % t-interval; (mean, nan, nan, 1) for one sample."""
    iv = mt.t_interval(x)
    return iv.mean, iv.low, iv.high, iv.n


def overlap_row(claim: str, paper_value: float, paper_err: float, xs: Sequence[float], kind: str = PREDICTION,
                unit: str = "rad") -> Row:
    """Agree when [paper - err, paper + err] overlaps our 95 % t-interval (a point when n = 1)."""
    m, lo, hi, n = interval(xs)
    if not math.isfinite(lo):
        lo = hi = m
    ok = lo <= paper_value + paper_err and hi >= paper_value - paper_err
    ours = f"{f(m)} {unit} (95 % CI {f(lo)}..{f(hi)}, n = {n})"
    gap = (lo - (paper_value + paper_err)) if lo > paper_value + paper_err else ((paper_value - paper_err) - hi)
    why = "" if ok else (f"ours is {f(abs(m - paper_value))} {unit} {'above' if m > paper_value else 'below'} the "
                         f"paper's {f(paper_value)}; the intervals are {f(gap)} {unit} apart")
    return Row(claim, kind, f"{f(paper_value)} +- {f(paper_err)} {unit}", ours, ok,
               "paper's value +- its error bar overlaps our 95 % t-interval", why)


def trend_row(claim: str, rho: Optional[float], p: Optional[float], n: int, sign: int, paper: str,
              kind: str = PREDICTION) -> Row:
    """Agree when the Spearman rho has the paper's sign with p < 0.05."""
    if rho is None:
        return Row(claim, kind, paper, f"not computable (n = {n})", None, "Spearman rank correlation, p < 0.05",
                   "too few distinct values to rank")
    ok = (rho * sign > 0) and p is not None and p < 0.05
    why = "" if ok else (f"rho = {f(rho)} has the opposite sign" if rho * sign <= 0
                         else f"rho = {f(rho)} is not significant (p = {p:.2g} >= 0.05, n = {n})")
    return Row(claim, kind, paper, f"Spearman rho = {f(rho)}, p = {p:.2g}, n = {n}", ok,
               "Spearman rank correlation with the paper's sign, p < 0.05", why)


def _sweep(r: dict[str, Any]) -> list[Row]:
    rows_ = r["trials_rows"]
    per_n, missing = [], []
    for n in sorted({t["modules"] for t in rows_}):
        ts = [t for t in rows_ if t["modules"] == n]
        kc = [t["k_critical"] for t in ts if t["k_critical"] is not None]
        per_n.append(f"N={n}: {len(kc)}/{len(ts)} (mean k_c {f(float(np.mean(kc)), 0) if kc else 'n/a'})")
        if len(kc) < len(ts):
            missing.append(f"N={n}: {len(ts) - len(kc)} of {len(ts)}")
    ok = not missing
    out = [Row("N = 7, 8, 9 synchronise (r > 0.90) within k = 0..200", FIT, "yes, every N (Fig. 2A)", "; ".join(per_n),
               ok, "every trial's critical coupling found within the sweep",
               "" if ok else "never passed 0.90 by k = 200: " + "; ".join(missing))]
    t = r["trend"]
    out.append(trend_row("critical coupling grows with the realised frequency spread (Fig. S1)", t["rho"], t["p"],
                         t["n"], +1, "increasing"))
    ratio = [0.5 * (t_["r_left"][0] + t_["r_right"][0]) * math.sqrt(t_["modules"]) for t_ in rows_]
    m = float(np.mean(ratio))
    ok2 = 0.5 < m < 1.5
    out.append(Row("uncoupled r near the finite-size baseline 1/sqrt(N)", PREDICTION, "~1/sqrt(N) (dashed line)",
                   f"mean r(k=0) * sqrt(N) = {f(m)} over {len(ratio)} trials", ok2, "mean r(k=0) * sqrt(N) in 0.5..1.5",
                   "" if ok2 else f"r(k=0) is {f(m)} times the baseline"))
    return out


def _phase(r: dict[str, Any]) -> list[Row]:
    top = max(q["n_positive"] for q in r["per_trial"])
    out = []
    for n, in_phase, label in ((0, False, "out of phase"), (top, True, "in phase")):
        ok, (m, lo, hi, cnt) = phase_mod.end_test(phase_mod.end_values(r, n), in_phase)
        band = (0.0, PHASE_TOL_RAD) if in_phase else (np.pi - PHASE_TOL_RAD, np.pi)
        out.append(Row(f"n = {n} positive links: {label}", PREDICTION, "~0" if in_phase else "~pi",
                       f"{f(m)} rad (95 % CI {f(lo)}..{f(hi)}, n = {cnt})", ok,
                       f"our 95 % CI overlaps {f(band[0])}..{f(band[1])} rad (tolerance {PHASE_TOL_RAD} rad)",
                       "" if ok else f"mean {f(m)} rad; the CI ends {f(min(abs(lo - band[1]), abs(hi - band[0])))} "
                                     "rad outside"))
    t = r["trend"]
    out.append(trend_row("the phase difference falls as n grows", t["rho"], t["p"], t["n"], -1, "monotone pi -> 0"))
    return out


def _gait(r: dict[str, Any]) -> list[Row]:
    m = r["modes"]
    ip, op = m["in-phase"], m["out-of-phase"]
    ok1 = ip["phase_diff_rad"] < PHASE_TOL_RAD and ip["stance_overlap"] > 0.5
    ok2 = op["phase_diff_rad"] > np.pi - PHASE_TOL_RAD and op["stance_overlap"] < 0.25
    return [
        Row("positive coupling: in-phase, gallop-like contact", PREDICTION, "sides touch down together",
            f"phase diff {f(ip['phase_diff_rad'])} rad, stance overlap {f(ip['stance_overlap'])} (n = {r['trials']})",
            ok1, f"mean phase difference < {PHASE_TOL_RAD} rad and stance overlap > 0.5",
            "" if ok1 else f"phase difference {f(ip['phase_diff_rad'])} rad, overlap {f(ip['stance_overlap'])}"),
        Row("negative coupling: out-of-phase, trot-like contact", PREDICTION, "sides alternate",
            f"phase diff {f(op['phase_diff_rad'])} rad, stance overlap {f(op['stance_overlap'])} (n = {r['trials']})",
            ok2, f"mean phase difference > pi - {PHASE_TOL_RAD} rad and stance overlap < 0.25",
            "" if ok2 else f"phase difference {f(op['phase_diff_rad'])} rad, overlap {f(op['stance_overlap'])}"),
    ]


def _sparse(r: dict[str, Any]) -> list[Row]:
    means = {e["d"]: float(np.mean(e["r_steady"])) for e in r["degrees"]}
    low = [f"d={d}: {f(v)}" for d, v in sorted(means.items()) if v <= 0.9]
    return [Row("sparse d-regular subgraphs (d = 3..7) stay synchronised", PREDICTION, "synchronised for every d (Fig. S3)",
                ", ".join(f"d={d}: {f(v)}" for d, v in sorted(means.items())) + f" (n = {r['trials']} per d)", not low,
                "mean steady r > 0.9 for every d", "" if not low else "mean r at or below 0.9 for " + "; ".join(low))]


def _faults(r: dict[str, Any]) -> list[Row]:
    out = []
    top = r["max_deactivations"]
    for w, entries in r["weightings"].items():
        deg = {e["d"]: e for e in entries}
        excl = sum(e["n_excluded"] for e in entries)
        total = sum(e["n_graphs"] for e in entries)
        per = ", ".join(f"d={e['d']}: {e['n_excluded']}" for e in entries if e["n_excluded"])
        out.append(Row(f"[{w}] graphs synchronised before the first loss", PREDICTION,
                       "synchronised in the beginning (Fig. 4A/B)", f"{total - excl} of {total} (excluded: {per or 'none'})",
                       excl == 0, f"r > {r['protocol']['sync_r']['value']} over the {r['protocol']['sync_window_s']['value']} s "
                                  "before the first loss, every graph",
                       "" if excl == 0 else f"{excl} graphs never synchronised at k = {r['protocol']['k']['value']}, "
                                            f"weight {w}"))
        for d, lo, hi, paper in ((3, 2.0, 3.0, "2-3"), (6, 4.0, 6.0, "~5")):
            if d not in deg:
                continue
            e = deg[d]
            med = median_outcome(e, top)
            ok = med is not None and lo <= med <= hi
            med_s = "n/a" if med is None else (f"more than {top}" if med > top else f"{f(med, 1)}")
            why = ""
            if not ok:
                why = ("every graph excluded" if med is None else
                       f"median {med_s} is {'above' if med > hi else 'below'} {paper}; {e['n_survivors']} of "
                       f"{e['n_graphs'] - e['n_excluded']} scored graphs survived all {top} losses")
            out.append(Row(f"[{w}] d = {d} fails after {paper} deactivations", PREDICTION, paper,
                           f"median {med_s} (failed {e['n_failed']}, survivors {e['n_survivors']}, excluded "
                           f"{e['n_excluded']}; mean of failed {f(e['mean'])})", ok,
                           f"median over scored graphs (survivors ranked above every failure) in {lo:g}..{hi:g}", why))
        t = r["trend"][w]
        out.append(trend_row(f"[{w}] failure threshold grows with degree d", t["rho"], t["p"], t["n"], +1,
                             "increasing (Fig. 4 inset)"))
    return out


def _cbe(r: dict[str, Any]) -> list[Row]:
    out = []
    for label, target in (("out-of-phase (pi)", np.pi), ("in-phase (0)", 0.0)):
        es = [e for e in r["episodes"] if abs(e["target_rad"] - target) < 1e-6]
        if not es:
            continue
        locked = [e for e in es if e["locked"]]
        t = [e["time_to_lock_s"] for e in locked]
        ok = len(locked) == len(es)
        out.append(Row(f"the learner locks to the {label} target", PREDICTION, "locks (Fig. 5, green markers)",
                       f"{len(locked)}/{len(es)} episodes, mean {f(float(np.mean(t)), 1) if t else 'n/a'} s", ok,
                       "every episode locks within the timeout",
                       "" if ok else f"{len(es) - len(locked)} of {len(es)} episodes hit the "
                                     f"{r['protocol']['timeout_s']['value']} s timeout"))
        net = [e["positive_links"] - e["negative_links"] for e in locked]
        want = -1 if target else 1
        ok2, m, lo, hi, n = cbe_mod.net_sign_test(net, target)
        ours = f"mean net {f(m, 1)} (95 % CI {f(lo, 1)}..{f(hi, 1)}, n = {n})" if n >= 2 else f"net {f(m, 1)}"
        out.append(Row(f"net link count at lock for {label}", PREDICTION, f"{'negative' if want < 0 else 'positive'} "
                       "(Fig. 5C)", ours, ok2, "95 % t-interval of the net count on the target's side of 0",
                       "" if ok2 else f"mean net {f(m, 1)}: the interval reaches the other side of 0"))
    return out


def _lf(r: dict[str, Any]) -> list[Row]:
    c, d, cmp = r["controllers"], r["details"], r["comparison"]
    lf, cb = c["leader-follower"], c["cbe"]
    e_lf = np.asarray(d["leader-follower"]["rmse_per_trial"])
    e_cb = np.asarray(d["cbe"]["rmse_per_trial"])
    worst_lf = int(np.argmax(lf["rmse"]))
    ok_leader = worst_lf == 0
    out = [Row("the leader's loss is the leader-follower network's worst case", PREDICTION, "robot 1 (leader)",
               f"robot {worst_lf + 1} (RMSE per robot {' '.join(f(x) for x in lf['rmse'])})", ok_leader,
               "largest mean RMSE over trials at robot 1",
               "" if ok_leader else f"robot {worst_lf + 1}'s loss costs more than the leader's")]
    out.append(overlap_row("worst-case RMSE, leader-follower", 1.88, 0.13, e_lf[:, worst_lf]))
    worst_cb = int(np.argmax(cb["rmse"]))
    out.append(overlap_row("worst-case RMSE, CBE", 0.65, 0.22, e_cb[:, worst_cb]))
    out.append(overlap_row("mean RMSE, leader-follower", 0.64, 0.05, e_lf.mean(1)))
    out.append(overlap_row("mean RMSE, CBE", 0.48, 0.07, e_cb.mean(1)))
    ratio = lf["worst_rmse"] / cb["worst_rmse"] if cb["worst_rmse"] else float("inf")
    lo_r, hi_r = (1.88 - 0.13) / (0.65 + 0.22), (1.88 + 0.13) / (0.65 - 0.22)
    ok_r = lo_r <= ratio <= hi_r
    out.append(Row("worst-case improvement of CBE over leader-follower", PREDICTION, "about threefold (1.88 / 0.65)",
                   f"{f(ratio, 2)}x", ok_r, f"ratio within the paper's error bars' range {f(lo_r, 1)}..{f(hi_r, 1)}x",
                   "" if ok_r else f"{f(ratio, 2)}x is {'below' if ratio < lo_r else 'above'} that range"))
    for key, claim in (("worst", "CBE's worst-case error is lower than leader-follower's"),
                       ("mean", "CBE's mean error is lower than leader-follower's")):
        x = cmp[key]
        ok = x["cbe_better"] if x["n"] >= 2 else x["difference"] > 0
        out.append(Row(claim, PREDICTION, "yes (Fig. 6C)",
                       f"LF - CBE = {f(x['difference'])} rad (95 % CI {f(x['ci95'][0])}..{f(x['ci95'][1])}, "
                       f"n = {x['n']} paired trials)", ok, "paired t-interval of LF - CBE above 0",
                       "" if ok else ("CBE's error is larger" if x["difference"] <= 0 else
                                      "the interval reaches 0: the difference is not established")))
    s_cb, s_lf = float(np.std(cb["m"])), float(np.std(lf["m"]))
    ok_u = s_cb < s_lf
    out.append(Row("CBE's m_i is more uniform across robots (Fig. 6A/B)", PREDICTION, "yes",
                   f"std of m_i over robots: CBE {f(s_cb)} vs LF {f(s_lf)}", ok_u, "smaller spread of m_i over robots",
                   "" if ok_u else f"CBE's m_i spread {f(s_cb)} is not below LF's {f(s_lf)}"))
    return out


COMPARE: dict[str, Callable[[dict[str, Any]], list[Row]]] = {
    "sweep": _sweep, "phase": _phase, "gait": _gait, "sparse": _sparse, "faults": _faults, "cbe": _cbe,
    "lf-compare": _lf,
}


def comparisons(results: dict[str, dict[str, Any]]) -> dict[str, list[Row]]:
    """Comparison rows per experiment present in ``results`` (one plant)."""
    return {n: COMPARE[n](r) for n, r in results.items() if n in COMPARE}


def verdict(ok: Optional[bool]) -> str:
    return "agree" if ok else ("not measurable" if ok is None else "differs")
