"""Every figure the package draws (PNG, matplotlib Agg, files only).

:func:`plot_run` draws one recording (phases, order parameters, left-right
phase difference); the ``plot_<experiment>`` functions draw the paper's
figures from an experiment's results dictionary.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from syncgraph import phases
from syncgraph.recording.model import Recording

COLORS = {7: "#1f77b4", 8: "#ff7f0e", 9: "#2ca02c"}
LEFT, RIGHT = "#c0392b", "#2471a3"


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
        ax.axhline(1 / np.sqrt(n), ls="--", lw=0.8, color=c)
    ax.axhline(0.9, ls=":", color="grey", lw=0.8)
    ax.set(xlabel="intra-subgraph coupling k", ylabel="order parameter r (mean of L and R)", ylim=(0, 1.02),
           title="Fig. 2A: synchronisation against coupling")
    ax.legend()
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
    ax.set(xlabel="positive inter links n (of 6)", ylabel="|psi_L - psi_R| (rad)", ylim=(-0.1, np.pi + 0.2),
           title="Fig. 2B: programmed phase difference")
    ax.set_yticks([0, np.pi / 2, np.pi], ["0", "pi/2", "pi"])
    return _save(fig, out / "fig2b_phase.png")


def plot_sparse(out: Path, results: dict[str, Any]) -> Path:
    """Fig. S3: steady-state r for each degree (one dot per random graph)."""
    fig, ax = plt.subplots(figsize=(5, 4))
    for e in results["degrees"]:
        r = np.asarray(e["r_steady"], dtype=float)
        ax.plot(np.full(r.size, e["d"]) + np.linspace(-0.12, 0.12, r.size), r, "o", ms=4, color="#16a085", alpha=0.7)
        ax.plot([e["d"] - 0.25, e["d"] + 0.25], [r.mean()] * 2, "k-", lw=2)
    ax.set(xlabel="degree d of the subgraphs (N = 8; 7 = all-to-all)", ylabel="steady-state r", ylim=(0, 1.02),
           title="Fig. S3: sparse d-regular subgraphs")
    return _save(fig, out / "figS3_sparse.png")


def plot_faults(out: Path, results: dict[str, Any]) -> list[Path]:
    """Fig. 4A/B (representative traces with deactivation instants) and the inset (mean, 95 % CI)."""
    paths = []
    for key, tr in sorted(results.get("traces", {}).items()):
        fig, ax = plt.subplots(figsize=(6.5, 3.2))
        ax.plot(tr["t_s"], tr["r_left"], color=LEFT, label="left")
        ax.plot(tr["t_s"], tr["r_right"], color=RIGHT, label="right")
        for t, m in zip(tr["deactivation_s"], tr["modules"]):
            ax.axvline(t, ls="--", color="grey", lw=0.8)
            ax.text(t, 1.02, f"-{m}", fontsize=7, ha="center")
        if tr.get("failure_s") is not None:
            ax.axvline(tr["failure_s"], color="k", lw=1.2)
        ax.axhline(0.6, ls=":", color="k", lw=0.6)
        ax.set(xlabel="time (s)", ylabel="r (band-passed, active nodes)", ylim=(0, 1.08),
               title=f"Fig. 4: {tr['d']}-regular network, N = 8, units lost one at a time")
        ax.legend(loc="lower left")
        paths.append(_save(fig, out / f"fig4_trace_{key}.png"))
    fig, ax = plt.subplots(figsize=(4.5, 3.5))
    ds = [e["d"] for e in results["degrees"]]
    means = np.asarray([e["mean"] for e in results["degrees"]], dtype=float)
    lo = np.asarray([np.nan if e["ci95"][0] is None else e["ci95"][0] for e in results["degrees"]], dtype=float)
    hi = np.asarray([np.nan if e["ci95"][1] is None else e["ci95"][1] for e in results["degrees"]], dtype=float)
    yerr = np.nan_to_num(np.vstack([means - lo, hi - means]))
    ax.errorbar(ds, means, yerr=yerr, fmt="s-", capsize=4, color="#d35400")
    ax.set(xlabel="degree d", ylabel="deactivations to failure", title="Fig. 4 inset: onset of failure")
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
        b.plot(t, tr["sin_left"], color=LEFT, label="left, mean sin(theta)")
        b.plot(t, tr["sin_right"], color=RIGHT, label="right, mean sin(theta)")
        b.set(xlabel="time (s)", ylabel="sin(theta)", ylim=(-1.1, 1.1))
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
        for tt, _ in tr["targets"]:
            ax.axvline(tt, ls="--", color="#2471a3", lw=1)
        for tt, _ in tr["locks"]:
            ax.axvline(tt, ls="--", color="#27ae60", lw=1)
    for tt, v in tr["targets"]:
        a.text(tt, np.pi + 0.15, "pi" if v else "0", color="#2471a3", fontsize=8)
    a.set(ylabel="|psi_L - psi_R| (rad)", ylim=(0, np.pi + 0.4), title="Fig. 5: CBE learning alternating targets")
    a.set_yticks([0, np.pi / 2, np.pi], ["0", "pi/2", "pi"])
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
            ax.plot(close(ang), close(np.full(m.size, base)), "r--", lw=1.2, label="all active")
        ax.fill(close(ang), close(m), alpha=0.35, color="#2471a3" if name == "cbe" else "#d35400")
        ax.plot(close(ang), close(m), color="k", lw=0.8)
        ax.set_xticks(ang, [f"robot {i + 1}" for i in range(m.size)])
        ax.set_ylim(0, 2)
        ax.set_title(f"Fig. 6{tag.upper()}: m_i, {name}", fontsize=10)
        paths.append(_save(fig, out / f"fig6{tag}_star_{name}.png"))
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    n = len(ctrls["cbe"]["rmse"])
    x = np.arange(n)
    for off, (name, col) in zip((-0.2, 0.2), (("leader-follower", "#d35400"), ("cbe", "#2471a3"))):
        ax.bar(x + off, ctrls[name]["rmse"], width=0.4, color=col,
               label=f"{name}: worst {ctrls[name]['worst_rmse']:.2f}, mean {ctrls[name]['mean_rmse']:.2f} rad")
    ax.set_xticks(x, [f"robot {i + 1}" for i in range(n)])
    ax.set(ylabel="phase-error RMSE (rad)", title="Fig. 6C: error while a robot is deactivated")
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
