"""Figures of a recording: phases, order parameters, left-right phase difference (PNG, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from syncgraph.recording.model import Recording  # noqa: E402


def plot_run(rec: Recording, out: str | Path, title: str = "") -> Path:
    """Draw one PNG with three panels and return its path.

    Panels: every leg's phase relative to the left subgraph's mean phase, r of
    each subgraph, and the wrapped phase difference |psi_left - psi_right|.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    t = rec.time_s - (rec.time_s[0] if len(rec) else 0.0)
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    ax = axes[0]
    # Each leg's phase relative to the left subgraph's mean phase: locked legs draw flat lines,
    # the left side near 0 and the right side near 0 (in phase) or +-pi (out of phase).
    rel = np.angle(np.exp(1j * (rec.angles - rec.psi_left[:, None])))
    for m in range(rec.modules):
        ax.plot(t, rel[:, 2 * m], ".", color="C0", ms=1.5)
        ax.plot(t, rel[:, 2 * m + 1], ".", color="C3", ms=1.5)
    ax.set_ylim(-np.pi * 1.05, np.pi * 1.05)
    ax.set_yticks([-np.pi, 0, np.pi], ["−π", "0", "π"])
    ax.set_ylabel("θ − ψ_L (L blue, R red)")
    ax.set_title(title or f"{rec.modules} modules, {len(rec)} ticks")
    ax = axes[1]
    ax.plot(t, rec.r_left, label="left")
    ax.plot(t, rec.r_right, label="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("order parameter r")
    ax.legend(loc="lower right")
    ax = axes[2]
    ax.plot(t, np.abs(rec.phase_difference()), color="k")
    ax.set_ylim(0, np.pi * 1.05)
    ax.set_yticks([0, np.pi / 2, np.pi], ["0", "π/2", "π"])
    ax.set_ylabel("|ψ_L − ψ_R| (rad)")
    ax.set_xlabel("device time (s)")
    for a in axes:
        a.grid(alpha=0.3)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
