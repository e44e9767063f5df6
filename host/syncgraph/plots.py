"""Every figure the package draws (matplotlib Agg, files only).

:func:`plot_run` draws one recording (phases, order parameters, left-right
phase difference); the ``plot_<experiment>`` functions draw the paper's
figures from an experiment's results dictionary, each as a vector PDF and
SVG for print and a 300 dpi PNG for the HTML report (the PNG's path is the
one returned). The same symbols everywhere (θ for a leg's angle, ψ for a
subgraph's mean phase, π), every reference line in a legend, integer axes
where the quantity is an integer.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from matplotlib.ticker import MaxNLocator  # noqa: E402

from syncgraph import phases
from syncgraph.recording.model import Recording

COLORS = {7: "#1f77b4", 8: "#ff7f0e", 9: "#2ca02c"}
LEFT, RIGHT = "#c0392b", "#2471a3"
PNG_DPI = 300
#: Formats written beside each experiment figure's PNG.
VECTOR_FORMATS = ("pdf", "svg")
PHASE_DIFF_LABEL = "|ψ_L − ψ_R| (rad)"
PI_TICKS = ([0, np.pi / 2, np.pi], ["0", "π/2", "π"])


# What each experiment figure shows, by its file name's stem (a prefix for
# figures drawn once per trace or gait); the report puts these under them.
CAPTIONS: dict[str, str] = {
    "fig2a_sweep": "Fig. 2A: order parameter r (mean of both subgraphs) against the intra-subgraph coupling k, "
                   "per collective size N; band: range over trials; dashed: 1/√N, the incoherent level; "
                   "dotted: r = 0.9.",
    "figS1_critical": "Fig. S1: critical coupling (the first k with r > 0.9) against the trial's realised spread of "
                      "natural frequencies, one point per trial.",
    "fig2b_phase": "Fig. 2B: steady phase difference |ψ_L − ψ_R| against the number of positive inter links; "
                   "bars: standard deviation over trials.",
    "figS3_sparse": "Fig. S3: steady r of d-regular subgraphs (N = 8) per degree d; dots: one random graph each; "
                    "bar: mean over graphs.",
    "fig4_trace_": "Fig. 4A/B: r(t) of both subgraphs of one network while units are deactivated one at a time "
                   "(dashed, unit number above); solid: the failure (r above 0.8, then below 0.6).",
    "fig4_inset": "Fig. 4 inset: deactivations until failure per degree d (mean and 95 % CI over the graphs that "
                  "failed; excluded graphs and survivors are counted in the tables, not drawn).",
    "fig3_": "Fig. 3: gait diagram (bars: stance phase of each leg; shade: legs on the ground) and mean sin θ per "
             "side.",
    "fig5_cbe": "Fig. 5: the edge learner with alternating targets: |ψ_L − ψ_R| (thick: collective, thin: each "
                "robot), active positive and negative links, net links; dashed: target changes and locks.",
    "fig6a_star": "Fig. 6A: each robot's m_i (the phase error while it is deactivated, relative) under "
                  "leader–follower; dashed: all robots active.",
    "fig6b_star": "Fig. 6B: each robot's m_i under the learned (CBE) network; dashed: all robots active.",
    "fig6c_rmse": "Fig. 6C: phase-error RMSE while each robot in turn is deactivated, both controllers.",
}


def caption(stem: str) -> str:
    """What the figure saved as STEM.png shows (its stem if it is not one of ours)."""
    for key in sorted(CAPTIONS, key=len, reverse=True):
        if stem == key or (key.endswith("_") and stem.startswith(key)) or stem.startswith(key + "_"):
            return CAPTIONS[key]
    return stem


def _save(fig: Any, path: Path) -> Path:
    """Write path (a .png, at PNG_DPI) and the same figure in every VECTOR_FORMATS; return path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=PNG_DPI)
    # Text stays text: an SVG whose labels can be edited and searched, a PDF
    # with TrueType fonts (journals refuse Type 3).
    with matplotlib.rc_context({"svg.fonttype": "none", "pdf.fonttype": 42}):
        for fmt in VECTOR_FORMATS:
            fig.savefig(path.with_suffix("." + fmt))
    plt.close(fig)
    return path


def _integer_axis(axis: Any) -> None:
    """Ticks only at whole numbers (degrees, link counts, robots)."""
    axis.set_major_locator(MaxNLocator(integer=True))


def plot_sweep(out: Path, results: dict[str, Any]) -> list[Path]:
    """Fig. 2A (r against k per N, both subgraphs, with the 1/sqrt(N) baseline) and Fig. S1."""
    rows = results["trials"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in sorted({r["modules"] for r in rows}):
        rs = [r for r in rows if r["modules"] == n]
        k = np.asarray(rs[0]["k"])
        r = np.asarray([0.5 * (np.asarray(x["r_left"]) + np.asarray(x["r_right"])) for x in rs])
        c = COLORS.get(n, None)
        ax.plot(k, r.mean(0), "-o", ms=3, color=c, label=f"N = {n}")
        if len(rs) > 1:
            ax.fill_between(k, r.min(0), r.max(0), color=c, alpha=0.15)
        ax.axhline(1 / np.sqrt(n), ls="--", lw=0.8, color=c, label=f"1/√N, N = {n} (incoherent)")
    ax.axhline(0.9, ls=":", color="grey", lw=0.8, label="r = 0.9 (synchronised)")
    ax.set(xlabel="intra-subgraph coupling k", ylabel="order parameter r (mean of L and R)", ylim=(0, 1.02),
           title="Fig. 2A: synchronisation against coupling")
    ax.legend(fontsize=7, ncol=2)
    paths = [_save(fig, out / "fig2a_sweep.png")]

    fig, ax = plt.subplots(figsize=(5, 4))
    for n in sorted({r["modules"] for r in rows}):
        rs = [r for r in rows if r["modules"] == n and r["k_critical"] is not None]
        ax.plot([r["freq_std_hz"] for r in rs], [r["k_critical"] for r in rs], "o", color=COLORS.get(n), label=f"N = {n}")
    ax.set(xlabel="realised natural-frequency std (Hz)", ylabel="critical coupling k (r > 0.90)",
           title="Fig. S1: critical coupling against spread")
    ax.legend()
    paths.append(_save(fig, out / "figS1_critical.png"))
    return paths


def plot_phase(out: Path, results: dict[str, Any]) -> Path:
    """Fig. 2B: phase difference against the number of positive links."""
    pts = results["points"]
    n = [p["n_positive"] for p in pts]
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.errorbar(n, [p["phase_diff_rad"] for p in pts], yerr=[p["phase_diff_std_rad"] for p in pts], fmt="o-",
                capsize=3, color="#8e44ad")
    ax.set(xlabel="positive inter links n (of 6)", ylabel=PHASE_DIFF_LABEL, ylim=(-0.1, np.pi + 0.2),
           title="Fig. 2B: programmed phase difference")
    ax.set_yticks(*PI_TICKS)
    _integer_axis(ax.xaxis)
    return _save(fig, out / "fig2b_phase.png")


def plot_sparse(out: Path, results: dict[str, Any]) -> Path:
    """Fig. S3: steady-state r for each degree (one dot per random graph)."""
    fig, ax = plt.subplots(figsize=(5, 4))
    for e in results["degrees"]:
        r = np.asarray(e["r_steady"], dtype=float)
        ax.plot(np.full(r.size, e["d"]) + np.linspace(-0.12, 0.12, r.size), r, "o", ms=4, color="#16a085", alpha=0.7)
        ax.plot([e["d"] - 0.25, e["d"] + 0.25], [r.mean()] * 2, "k-", lw=2,
                label="mean over graphs" if e is results["degrees"][0] else None)
    ax.set(xlabel="degree d of the subgraphs (N = 8; 7 = all-to-all)", ylabel="steady-state r", ylim=(0, 1.02),
           title="Fig. S3: sparse d-regular subgraphs")
    _integer_axis(ax.xaxis)
    if results["degrees"]:
        ax.legend(loc="lower right", fontsize=8)
    return _save(fig, out / "figS3_sparse.png")


def plot_faults(out: Path, results: dict[str, Any]) -> list[Path]:
    """Fig. 4A/B (representative traces with deactivation instants) and the inset (mean, 95 % CI)."""
    paths = []
    for key, tr in sorted(results.get("traces", {}).items()):
        fig, ax = plt.subplots(figsize=(6.5, 3.2))
        ax.plot(tr["t_s"], tr["r_left"], color=LEFT, label="left")
        ax.plot(tr["t_s"], tr["r_right"], color=RIGHT, label="right")
        for i, (t, m) in enumerate(zip(tr["deactivation_s"], tr["modules"])):
            ax.axvline(t, ls="--", color="grey", lw=0.8, label="a unit deactivated (its number above)" if i == 0 else None)
            ax.text(t, 1.02, f"−{m}", fontsize=7, ha="center")
        if tr.get("failure_s") is not None:
            ax.axvline(tr["failure_s"], color="k", lw=1.2, label="failure detected")
        ax.axhline(0.6, ls=":", color="k", lw=0.6, label="r = 0.6 (failure threshold)")
        ax.set(xlabel="time (s)", ylabel="r (band-passed, active nodes)", ylim=(0, 1.08),
               title=f"Fig. 4: {tr['d']}-regular network, N = 8, units lost one at a time")
        ax.legend(loc="lower left", fontsize=7)
        paths.append(_save(fig, out / f"fig4_trace_{key}.png"))
    fig, ax = plt.subplots(figsize=(4.5, 3.5))
    ds = [e["d"] for e in results["degrees"]]
    means = np.asarray([e["mean"] for e in results["degrees"]], dtype=float)
    lo = np.asarray([np.nan if e["ci95"][0] is None else e["ci95"][0] for e in results["degrees"]], dtype=float)
    hi = np.asarray([np.nan if e["ci95"][1] is None else e["ci95"][1] for e in results["degrees"]], dtype=float)
    yerr = np.nan_to_num(np.vstack([means - lo, hi - means]))
    ax.errorbar(ds, means, yerr=yerr, fmt="s-", capsize=4, color="#d35400")
    ax.set(xlabel="degree d", ylabel="deactivations to failure", title="Fig. 4 inset: onset of failure")
    _integer_axis(ax.xaxis)
    paths.append(_save(fig, out / "fig4_inset.png"))
    return paths


def plot_gait(out: Path, results: dict[str, Any]) -> list[Path]:
    """Fig. 3: gait diagram (stance per leg, shaded by legs on the ground) and mean sin(angle) per side."""
    paths = []
    for mode, tr in results.get("traces", {}).items():
        t = np.asarray(tr["t_s"])
        sl, sr = np.asarray(tr["stance_left"]), np.asarray(tr["stance_right"])
        rows = np.vstack([sl, sr])
        n = sl.shape[0]
        fig, (a, b) = plt.subplots(2, 1, figsize=(7, 4.8), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
        a.imshow(np.asarray(tr["on_ground"])[None, :], aspect="auto", cmap="Greys", alpha=0.25,
                 extent=(t[0], t[-1], rows.shape[0] - 0.5, -0.5))
        for i, row in enumerate(rows):
            a.fill_between(t, i - 0.4, i + 0.4, where=row.astype(bool), step="mid",
                           color=LEFT if i < n else RIGHT, lw=0)
        a.set_yticks(range(rows.shape[0]), [f"L{m}" for m in range(n)] + [f"R{m}" for m in range(n)])
        a.set(title=f"Fig. 3: {mode} gait diagram (bars: stance; shade: legs on the ground)")
        b.plot(t, tr["sin_left"], color=LEFT, label="left, mean sin θ")
        b.plot(t, tr["sin_right"], color=RIGHT, label="right, mean sin θ")
        b.set(xlabel="time (s)", ylabel="sin θ", ylim=(-1.1, 1.1))
        b.legend(loc="upper right", fontsize=8)
        paths.append(_save(fig, out / f"fig3_{mode}.png"))
    return paths


def plot_cbe(out: Path, results: dict[str, Any]) -> Path:
    """Fig. 5: (A) phase difference, thick mean and thin per robot; (B) +/- links; (C) net links."""
    tr = results["traces"]
    t = np.asarray(tr["t_s"])
    fig, (a, b, c) = plt.subplots(3, 1, figsize=(7.5, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1.5]})
    for row in tr["robot_phase_diff_rad"]:
        a.plot(t, np.abs(row), lw=0.5, alpha=0.35, color="grey")
    a.plot(t, np.abs(tr["phase_diff_rad"]), lw=2.2, color="k", label="|mean phase difference| (0.9 Hz low-pass)")
    for ax in (a, b, c):
        for i, (tt, _) in enumerate(tr["targets"]):
            ax.axvline(tt, ls="--", color="#2471a3", lw=1, label="new target (value above)" if ax is a and i == 0 else None)
        for i, (tt, _) in enumerate(tr["locks"]):
            ax.axvline(tt, ls="--", color="#27ae60", lw=1, label="links locked" if ax is a and i == 0 else None)
    for tt, v in tr["targets"]:
        a.text(tt, np.pi + 0.15, "π" if v else "0", color="#2471a3", fontsize=8)
    a.set(ylabel=PHASE_DIFF_LABEL, ylim=(0, np.pi + 0.4), title="Fig. 5: CBE learning alternating targets")
    a.set_yticks(*PI_TICKS)
    a.legend(loc="lower right", fontsize=7)
    links = tr["links"]
    if links:
        lt = np.asarray([x[0] for x in links])
        pos = np.asarray([x[1] for x in links])
        neg = np.asarray([x[2] for x in links])
        b.step(lt, pos, where="post", color="#c0392b", label="positive")
        b.step(lt, neg, where="post", color="#2471a3", label="negative")
        c.step(lt, pos - neg, where="post", color="k")
    b.set(ylabel="active links")
    b.legend(loc="upper right", fontsize=8)
    c.set(xlabel="time (s)", ylabel="net links")
    _integer_axis(b.yaxis)
    _integer_axis(c.yaxis)
    return _save(fig, out / "fig5_cbe.png")


def plot_lf(out: Path, results: dict[str, Any]) -> list[Path]:
    """Fig. 6A/B star diagrams of m_i (dashed: all-active baseline) and Fig. 6C RMSE per robot."""
    paths = []
    ctrls = results["controllers"]
    for tag, name in (("a", "leader-follower"), ("b", "cbe")):
        v = ctrls[name]
        m = np.asarray(v["m"], dtype=float)
        ang = np.linspace(0, 2 * np.pi, m.size, endpoint=False)
        close = lambda x: np.append(x, x[:1])  # noqa: E731
        fig = plt.figure(figsize=(4, 4))
        ax = fig.add_subplot(projection="polar")
        base = results.get("details", {}).get(name, {}).get("baseline_m")
        if base is not None:
            ax.plot(close(ang), close(np.full(m.size, base)), "r--", lw=1.2, label="all active (baseline)")
        ax.fill(close(ang), close(m), alpha=0.35, color="#2471a3" if name == "cbe" else "#d35400")
        ax.plot(close(ang), close(m), color="k", lw=0.8)
        # Robot numbers only, set off the rim, so that nine labels never overlap the trace or each other.
        ax.set_xticks(ang, [str(i + 1) for i in range(m.size)], fontsize=9)
        ax.tick_params(axis="x", pad=6)
        ax.set_ylim(0, 2)
        # Radial labels halfway between two robots' spokes, at four values only.
        ax.set_rlabel_position(180 / max(m.size, 1))
        ax.set_yticks([0.5, 1.0, 1.5, 2.0], ["0.5", "1", "1.5", "2"])
        ax.tick_params(axis="y", labelsize=7)
        ax.set_title(f"Fig. 6{tag.upper()}: m_i per robot, {name}", fontsize=10, pad=14)
        if base is not None:
            ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.15), fontsize=7)
        paths.append(_save(fig, out / f"fig6{tag}_star_{name}.png"))
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    n = len(ctrls["cbe"]["rmse"])
    x = np.arange(n)
    for off, (name, col) in zip((-0.2, 0.2), (("leader-follower", "#d35400"), ("cbe", "#2471a3"))):
        ax.bar(x + off, ctrls[name]["rmse"], width=0.4, color=col,
               label=f"{name}: worst {ctrls[name]['worst_rmse']:.2f}, mean {ctrls[name]['mean_rmse']:.2f} rad")
    ax.set_xticks(x, [str(i + 1) for i in range(n)])
    ax.set(xlabel="deactivated robot", ylabel="phase-error RMSE (rad)", title="Fig. 6C: error while a robot is deactivated")
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "fig6c_rmse.png"))
    return paths


def plot_run(rec: Recording, out: str | Path, title: str = "") -> Path:
    """Draw one PNG with three panels and return its path.

    Panels: every leg's phase relative to the left subgraph's mean phase, r of
    each subgraph, and the wrapped phase difference |psi_left - psi_right|.
    A link gap breaks every line and is shaded grey: no line is drawn across it.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cuts = rec.segment_starts()
    t = _broken(rec.time_s - (rec.time_s[0] if len(rec) else 0.0), cuts)
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    ax = axes[0]
    # Each leg's phase relative to the left subgraph's mean phase: locked legs draw flat lines,
    # the left side near 0 and the right side near 0 (in phase) or +-pi (out of phase).
    rel = _broken(np.angle(np.exp(1j * (rec.angles - rec.psi_left[:, None]))), cuts)
    for m in range(rec.modules):
        ax.plot(t, rel[:, 2 * m], ".", color="C0", ms=1.5)
        ax.plot(t, rel[:, 2 * m + 1], ".", color="C3", ms=1.5)
    ax.set_ylim(-np.pi * 1.05, np.pi * 1.05)
    ax.set_yticks([-np.pi, 0, np.pi], ["−π", "0", "π"])
    ax.set_ylabel("θ − ψ_L (L blue, R red)")
    gaps = f", {len(cuts)} link gap{'s' if len(cuts) != 1 else ''} (grey)" if len(cuts) else ""
    ax.set_title(title or f"{rec.modules} modules, {len(rec)} ticks{gaps}")
    ax = axes[1]
    ax.plot(t, _broken(rec.r_left, cuts), label="left")
    ax.plot(t, _broken(rec.r_right, cuts), label="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("order parameter r")
    ax.legend(loc="lower right")
    ax = axes[2]
    ax.plot(t, _broken(phases.phase_difference(rec.psi_left, rec.psi_right), cuts), color="k")
    ax.set_ylim(0, np.pi * 1.05)
    ax.set_yticks([0, np.pi / 2, np.pi], ["0", "π/2", "π"])
    ax.set_ylabel("|ψ_L − ψ_R| (rad)")
    ax.set_xlabel("device time (s)")
    for a in axes:
        a.grid(alpha=0.3)
        for i in cuts:  # the time without telemetry, between the last sample before a gap and the first after
            a.axvspan(t[i + _gap_index(cuts, i) - 1], t[i + _gap_index(cuts, i) + 1], color="0.85", lw=0)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _gap_index(cuts: np.ndarray, i: int) -> int:
    """How many break rows :func:`_broken` inserted before the row of sample ``i``."""
    return int(np.searchsorted(cuts, i))


def _broken(a: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """``a`` with a NaN row before each index in ``cuts``: matplotlib ends a line at a NaN."""
    a = np.asarray(a, dtype=float)
    return np.insert(a, cuts, np.nan, axis=0) if len(cuts) else a
