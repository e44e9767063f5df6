"""The sensitivity figure of one experiment: its headline metric against each scanned parameter,
filled markers where the paper's conclusion holds, open ones where it flips."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def plot_sensitivity(out: Path, name: str, entries: Sequence[dict[str, Any]]) -> list[Path]:
    """``out/sensitivity.png`` (and .svg): one panel per scan."""
    n = len(entries)
    fig, axes = plt.subplots(1, n, figsize=(3.4 * n, 3.2), squeeze=False)
    for ax, e in zip(axes[0], entries):
        xs = list(range(len(e["values"])))
        ys = [float("nan") if v is None else float(v) for v in e["results"]]
        ax.plot(xs, ys, "-", color="0.6", lw=1)
        for x, y, ok in zip(xs, ys, e["conclusion_holds"]):
            ax.plot(x, y, "o", ms=7, color="#1f77b4", mfc="#1f77b4" if ok else "white",
                    label="conclusion holds" if ok else "conclusion flips")
        ax.set_xticks(xs, [str(v) for v in e["values"]], rotation=30 if len(xs) > 3 else 0)
        ax.set_xlabel(e["parameter"] + (" (rule: " + str(e["default"]) + ")" if e.get("default") is not None else ""))
        ax.set_ylabel(e["metric"], fontsize=8)
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles))
        ax.legend(uniq.values(), uniq.keys(), fontsize=7, loc="best")
    fig.suptitle(f"{name}: sensitivity of the headline", fontsize=10)
    fig.tight_layout()
    paths = []
    for ext in ("png", "svg"):
        p = out / f"sensitivity.{ext}"
        fig.savefig(p, dpi=150 if ext == "png" else None)
        paths.append(p)
    plt.close(fig)
    return paths
