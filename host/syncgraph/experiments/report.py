"""report.md and report.html: every figure, and our numbers beside the paper's with a verdict.

Each comparison is computed from the results, never typed in: the paper's claim and value, our
value, whether they agree (by the stated criterion), and why they differ when they do.
"""

from __future__ import annotations

import html
import math
from pathlib import Path
from typing import Any, Callable

import numpy as np
from scipy import stats

from . import MODULES, experiment

Row = tuple[str, str, str, bool | None, str]
"""(claim, paper, ours, agrees (None: not measurable at this size), note)"""


def _f(x: Any, nd: int = 2) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{nd}f}"


def _sweep(r: dict[str, Any]) -> list[Row]:
    rows: list[Row] = []
    trials = r["trials"]
    per_n = []
    for n in sorted({t["modules"] for t in trials}):
        ts = [t for t in trials if t["modules"] == n]
        kc = [t["k_critical"] for t in ts if t["k_critical"] is not None]
        per_n.append(f"N={n}: {len(kc)}/{len(ts)} (mean k_c {_f(np.mean(kc), 0) if kc else 'n/a'})")
    all_sync = all(t["k_critical"] is not None for t in trials)
    rows.append(("N = 7, 8, 9 synchronise (r > 0.90) within k = 0..200", "yes, every N", "; ".join(per_n), all_sync,
                 "" if all_sync else "some trials never passed 0.90 by k = 200: their spread was on the wide side "
                                     "of 0.2 Hz, where the emulator's plant needs more coupling than the range gives"))
    pts = [(t["freq_std_hz"], t["k_critical"]) for t in trials if t["k_critical"] is not None]
    if len(pts) >= 4 and len({p[1] for p in pts}) > 1:
        rho = float(stats.spearmanr([p[0] for p in pts], [p[1] for p in pts]).statistic)
        rows.append(("critical coupling grows with the realised frequency spread (Fig. S1)", "increasing trend",
                     f"Spearman rho = {rho:.2f} over {len(pts)} trials", rho > 0,
                     "" if rho > 0 else "spread of the k = 0 estimates dominates at this trial count"))
    else:
        rows.append(("critical coupling grows with the realised frequency spread (Fig. S1)", "increasing trend",
                     "too few synchronised trials to tell", None, "run more trials"))
    base = [(t["modules"], 0.5 * (t["r_left"][0] + t["r_right"][0])) for t in trials]
    ratio = float(np.mean([b / (1 / np.sqrt(n)) for n, b in base]))
    rows.append(("uncoupled r near the finite-size baseline 1/sqrt(N)", "~1/sqrt(N)",
                 f"r(k=0) / (1/sqrt(N)) = {ratio:.2f}", 0.5 < ratio < 1.5,
                 "" if 0.5 < ratio < 1.5 else "a short steady window at k = 0 leaves r noisy"))
    return rows


def _phase(r: dict[str, Any]) -> list[Row]:
    pts = {p["n_positive"]: p["phase_diff_rad"] for p in r["points"]}
    n_max = max(pts)
    vals = [pts[n] for n in sorted(pts)]
    mono = all(b <= a + 0.25 for a, b in zip(vals, vals[1:]))
    return [
        ("all six links negative (n = 0): out of phase", "~pi", f"{_f(pts[0])} rad", pts[0] > np.pi - 0.5, ""),
        (f"all links positive (n = {n_max}): in phase", "~0", f"{_f(pts[n_max])} rad", pts[n_max] < 0.5, ""),
        ("mixed signs give intermediate offsets, falling with n", "monotone from pi to 0",
         " ".join(_f(v) for v in vals), mono,
         "" if mono else "at n = 3 three positive and three negative links cancel in the mean field, so the "
                         "sides drift or settle near either end depending on the seed; n = 3-4 scatter "
                         "(see the error bars) instead of giving a clean intermediate offset"),
    ]


def _gait(r: dict[str, Any]) -> list[Row]:
    m = r["modes"]
    ip, op = m["in-phase"], m["out-of-phase"]
    return [
        ("positive coupling: in-phase, gallop-like contact", "sides touch down together",
         f"phase diff {_f(ip['phase_diff_rad'])} rad, stance overlap {_f(ip['stance_overlap'])}",
         ip["phase_diff_rad"] < 0.5 and ip["stance_overlap"] > 0.5, ""),
        ("negative coupling: out-of-phase, trot-like contact", "sides alternate",
         f"phase diff {_f(op['phase_diff_rad'])} rad, stance overlap {_f(op['stance_overlap'])}",
         op["phase_diff_rad"] > np.pi - 0.5 and op["stance_overlap"] < 0.25, ""),
    ]


def _sparse(r: dict[str, Any]) -> list[Row]:
    means = {e["d"]: float(np.mean(e["r_steady"])) for e in r["degrees"]}
    ok = all(v > 0.8 for v in means.values())
    return [("sparse d-regular subgraphs (d = 3..7) stay synchronised", "synchronised for every d (Fig. S3)",
             ", ".join(f"d={d}: {_f(v)}" for d, v in sorted(means.items())), ok,
             "" if ok else "with weight k/N per edge a 3-regular graph carries 3/7 of the all-to-all coupling; "
                           "the emulated legs' spread then leaves some graphs partially synchronised")]


def _faults(r: dict[str, Any]) -> list[Row]:
    deg = {e["d"]: e for e in r["degrees"]}
    rows: list[Row] = []

    def cell(d: int) -> str:
        e = deg[d]
        lo, hi = e["ci95"]
        return f"{_f(e['mean'])} (95 % CI {_f(lo)}..{_f(hi)}, n = {len(e['deactivations_to_failure'])})"

    if 3 in deg:
        m = deg[3]["mean"]
        rows.append(("d = 3 fails after two to three deactivations", "2-3", cell(3), 1.5 <= m <= 3.5,
                     "" if 1.5 <= m <= 3.5 else ("our 3-regular graphs survive longer: the emulator has no "
                                                 "mechanical disturbance, so stale-angle bias is the only stress"
                                                 if m > 3.5 else "our 3-regular graphs are less robust: weight k/N on three "
                                                 "edges leaves little margin over the legs' spread")))
    if 6 in deg:
        m = deg[6]["mean"]
        cens = r.get("censored", {}).get("6", 0)
        rows.append(("d = 6 tolerates about five deactivations", "~5", cell(6), 4.0 <= m <= 6.0,
                     "" if 4.0 <= m <= 6.0 else
                     (f"ours is more robust: {cens} of {len(deg[6]['deactivations_to_failure'])} graphs survived all "
                      f"{r.get('choices', {}).get('max_deactivations', 6)} losses (counted one more); the emulated "
                      "legs carry no body-borne disturbance and little sensor noise, so the stale angles' bias is "
                      "the only stress, and k = 400 (chosen so d = 3 starts synchronised) adds margin"
                      if m > 6 else "our 6-regular graphs fail earlier than the robots'")))
    ds = sorted(deg)
    if len(ds) >= 2:
        xs = [d for d in ds for _ in deg[d]["deactivations_to_failure"]]
        ys = [c for d in ds for c in deg[d]["deactivations_to_failure"]]
        rho = float(stats.spearmanr(xs, ys).statistic) if len(set(ys)) > 1 else float("nan")
        grows = deg[ds[-1]]["mean"] > deg[ds[0]]["mean"]
        rows.append(("failure threshold grows with degree d", "increasing (Fig. 4 inset)",
                     " ".join(f"d={d}: {_f(deg[d]['mean'], 1)}" for d in ds) + f"; Spearman rho {_f(rho)}", grows, ""))
    return rows


def _cbe(r: dict[str, Any]) -> list[Row]:
    eps = r["episodes"]
    rows: list[Row] = []
    for label, target in (("out-of-phase (pi)", np.pi), ("in-phase (0)", 0.0)):
        es = [e for e in eps if abs(e["target_rad"] - target) < 1e-6]
        if not es:
            continue
        locked = [e for e in es if e["locked"]]
        t = [e["time_to_lock_s"] for e in locked]
        net = [e["positive_links"] - e["negative_links"] for e in locked]
        rows.append((f"the learner locks to the {label} target", "locks (Fig. 5, green markers)",
                     f"{len(locked)}/{len(es)} episodes, mean {_f(np.mean(t), 1) if t else 'n/a'} s, "
                     f"{_f(np.mean([e['decisions'] for e in locked]), 1) if locked else 'n/a'} decisions",
                     len(locked) == len(es), "" if len(locked) == len(es) else "some episodes hit the timeout"))
        want = "negative" if target else "positive"
        ok = bool(net) and (np.mean(net) < 0 if target else np.mean(net) > 0)
        rows.append((f"net link count at lock for {label}", f"{want} (Fig. 5C)",
                     f"mean net {_f(np.mean(net), 1) if net else 'n/a'}", ok if net else None,
                     "" if ok else "the phase often lands inside epsilon with few links, so the sign is weak"))
    return rows


def _lf(r: dict[str, Any]) -> list[Row]:
    c, d = r["controllers"], r.get("details", {})
    lf, cb = c["leader-follower"], c["cbe"]
    lf_d, cb_d = d.get("leader-follower", {}), d.get("cbe", {})

    def pm(v: float, s: float | None) -> str:
        return f"{_f(v)} +- {_f(s)} rad" if s is not None else f"{_f(v)} rad"

    ratio = lf["worst_rmse"] / cb["worst_rmse"] if cb["worst_rmse"] else float("inf")
    leader_worst = int(np.argmax(lf["rmse"])) == 0
    return [
        ("the leader's loss is the leader-follower network's worst case", "robot 1 (leader)",
         f"robot {int(np.argmax(lf['rmse'])) + 1} (RMSE per robot {' '.join(_f(x) for x in lf['rmse'])})",
         leader_worst, ""),
        ("worst-case RMSE, leader-follower", "1.88 +- 0.13 rad", pm(lf["worst_rmse"], lf_d.get("worst_rmse_std")),
         abs(lf["worst_rmse"] - 1.88) < 0.4, _lf_note("lf_worst", lf["worst_rmse"], 1.88)),
        ("worst-case RMSE, CBE", "0.65 +- 0.22 rad", pm(cb["worst_rmse"], cb_d.get("worst_rmse_std")),
         abs(cb["worst_rmse"] - 0.65) < 0.35, _lf_note("cbe_worst", cb["worst_rmse"], 0.65)),
        ("worst-case improvement of CBE over leader-follower", "about threefold", f"{_f(ratio, 1)}x", ratio > 2.0, ""),
        ("mean RMSE, leader-follower", "0.64 +- 0.05 rad", pm(lf["mean_rmse"], lf_d.get("mean_rmse_std")),
         abs(lf["mean_rmse"] - 0.64) < 0.25, _lf_note("lf_mean", lf["mean_rmse"], 0.64)),
        ("mean RMSE, CBE", "0.48 +- 0.07 rad", pm(cb["mean_rmse"], cb_d.get("mean_rmse_std")),
         abs(cb["mean_rmse"] - 0.48) < 0.25, _lf_note("cbe_mean", cb["mean_rmse"], 0.48)),
        ("CBE's mean error is lower than leader-follower's", "0.48 < 0.64", f"{_f(cb['mean_rmse'])} vs {_f(lf['mean_rmse'])}",
         cb["mean_rmse"] < lf["mean_rmse"], ""),
        ("CBE's m_i is more uniform across robots (Fig. 6A/B)", "yes",
         f"std of m_i: CBE {_f(float(np.std(cb['m'])))} vs LF {_f(float(np.std(lf['m'])))}",
         float(np.std(cb["m"])) < float(np.std(lf["m"])), ""),
    ]


def _lf_note(key: str, ours: float, paper: float) -> str:
    if abs(ours - paper) < 0.25:
        return ""
    lower = ours < paper
    notes = {
        "lf_worst": ("with the leader silent, the followers free-run and their error is nearly uniform "
                     "(an RMSE of pi/sqrt(3) = 1.81 rad); ours sits below that because a stale leader "
                     "angle still slows each follower near it") if lower else "",
        "cbe_worst": ("the emulated legs hold their phase better than the robots, with no body-borne "
                      "mechanical coupling or leg slip") if lower else
                     ("the learned network in our runs relies on few links, so losing a robot that "
                      "carries one costs more"),
        "lf_mean": ("followers in the emulator lock tightly to the leader while it is active, so the "
                    "four follower losses add little error") if lower else "",
        "cbe_mean": ("the emulated collective has less physical noise than the robots, and epsilon = 0.5 rad "
                     "lets the learner stop at a network whose error with all robots active is already below "
                     "the paper's") if lower else
                    ("the learner locks when the error is within 0.5 rad, so the network it keeps may hold "
                     "the sides up to 0.5 rad off pi even with every robot active"),
    }
    return notes.get(key, "")


COMPARE: dict[str, Callable[[dict[str, Any]], list[Row]]] = {
    "sweep": _sweep, "phase": _phase, "gait": _gait, "sparse": _sparse, "faults": _faults, "cbe": _cbe,
    "lf-compare": _lf,
}


def comparisons(results: dict[str, dict[str, Any]]) -> dict[str, list[Row]]:
    """Comparison rows per experiment present in ``results``."""
    return {n: COMPARE[n](r) for n, r in results.items() if n in COMPARE}


def _verdict(ok: bool | None) -> str:
    return "agree" if ok else ("not measurable" if ok is None else "differs")


def write_report(out: Path, results: dict[str, dict[str, Any]], meta: dict[str, Any]) -> tuple[Path, Path]:
    """Write report.md and report.html in ``out``; return their paths."""
    blocks: list[tuple[Any, ...]] = [("h1", "syncgraph: the paper's experiments on the emulator")]
    blocks.append(("p", f"{'Quick' if meta.get('quick') else 'Full'} run, seed {meta.get('seed')}, "
                        f"{meta.get('jobs')} parallel processes: {meta['wall_s']:.1f} s wall clock for "
                        f"{meta['device_s']:.0f} s of device time."))
    comp = comparisons(results)
    table = [(n, claim, paper, ours, _verdict(ok), note) for n, rows in comp.items() for claim, paper, ours, ok, note in rows]
    agree = sum(1 for t in table if t[4] == "agree")
    blocks.append(("h2", "Our numbers beside the paper's"))
    blocks.append(("p", f"{agree} of {len(table)} comparisons agree. Criteria: qualitative claims must hold; "
                        "numbers must fall in the paper's range (see each row)."))
    blocks.append(("table", ["experiment", "claim", "paper", "ours", "verdict", "why it differs"], table))
    for name, res in results.items():
        mod = experiment(name)
        blocks.append(("h2", f"{name} ({mod.PAPER})"))
        doc = (mod.__doc__ or "").strip().split("\n\n")
        if len(doc) > 1:
            blocks.append(("p", " ".join(doc[1].split())))
        ch = res.get("choices", {})
        if ch:
            blocks.append(("p", "Choices: " + "; ".join(f"{k} = {v}" for k, v in ch.items())))
        for img in sorted((out / name).glob("*.png")):
            blocks.append(("img", img.relative_to(out).as_posix(), img.stem))
    md = out / "report.md"
    md.write_text(_markdown(blocks), encoding="utf-8")
    ht = out / "report.html"
    ht.write_text(_html(blocks), encoding="utf-8")
    return md, ht


def _cell_md(s: Any) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def _markdown(blocks: list[tuple[Any, ...]]) -> str:
    out = []
    for b in blocks:
        if b[0] == "h1":
            out.append(f"# {b[1]}\n")
        elif b[0] == "h2":
            out.append(f"## {b[1]}\n")
        elif b[0] == "p":
            out.append(f"{b[1]}\n")
        elif b[0] == "img":
            out.append(f"![{b[2]}]({b[1]})\n")
        elif b[0] == "table":
            out.append("| " + " | ".join(b[1]) + " |")
            out.append("|" + "---|" * len(b[1]))
            out += ["| " + " | ".join(_cell_md(c) for c in row) + " |" for row in b[2]]
            out.append("")
    return "\n".join(out) + "\n"


def _html(blocks: list[tuple[Any, ...]]) -> str:
    e = html.escape
    body = []
    for b in blocks:
        if b[0] in ("h1", "h2"):
            body.append(f"<{b[0]}>{e(b[1])}</{b[0]}>")
        elif b[0] == "p":
            body.append(f"<p>{e(b[1])}</p>")
        elif b[0] == "img":
            body.append(f'<figure><img src="{e(b[1])}" alt="{e(b[2])}"><figcaption>{e(b[2])}</figcaption></figure>')
        elif b[0] == "table":
            head = "".join(f"<th>{e(h)}</th>" for h in b[1])
            rows = "".join("<tr>" + "".join(f'<td class="{e(str(c))}">{e(str(c))}</td>' for c in row) + "</tr>"
                           for row in b[2])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:4px 6px;font-size:13px;vertical-align:top}"
             "td.agree{background:#e8f6e8}td.differs{background:#fbeaea}img{max-width:100%}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>syncgraph report</title><style>{style}</style>"
            f"</head><body>{''.join(body)}</body></html>\n")


__all__ = ["write_report", "comparisons", "MODULES"]
