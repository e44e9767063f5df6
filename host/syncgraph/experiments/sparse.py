"""Fig. S3: steady-state synchronisation of sparse d-regular subgraphs.

Protocol (paper, Results): N = 8, each subgraph a random connected d-regular graph, d = 3..7
(7 is all-to-all), ten graphs per d, legs suspended; steady-state r after a rolling average of
50 samples (Materials and Methods).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_sparse
from syncgraph.topology import families
from . import procedures as pr
from .common import DEFAULT_URL, Meter, Steps, print_table, rig_for, trial_seed, write_csv, write_results


NAME = "sparse"
PAPER = "Fig. S3"
K_DEFAULT = 400.0
"""Intra coupling (weight k/N per edge), unstated for this experiment. With k/N per edge a 3-regular
subgraph carries 3/7 of the all-to-all coupling; k = 400 is the smallest of 200/300/350/400 at which
the emulator's 3-regular graphs synchronise (mean r 0.88; 0.60 at k = 200)."""


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/sparse", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, modules: int = 8, degrees: Sequence[int] = (3, 4, 5, 6, 7),
        k: float = K_DEFAULT, settle_s: float | None = None, measure_s: float | None = None,
        frequencies: str = "plant", quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """``trials`` random graphs per degree (paper: 10); writes results.json, sparse.csv, Fig. S3."""
    out = Path(out_dir)
    trials = trials if trials is not None else (2 if quick else 10)
    settle_s = settle_s if settle_s is not None else (4.0 if quick else 8.0)
    measure_s = measure_s if measure_s is not None else (4.0 if quick else 8.0)
    meter = Meter()
    entries = []
    rows = []
    with Steps("sparse", len(degrees) * trials, quiet) as steps:
        for d in degrees:
            values = []
            for trial in range(trials):
                s = trial_seed(seed, modules, d, trial)
                edges = families.regular(modules, d, k, seed=s)
                with rig_for(device_url, modules, s, meter) as rig:
                    rig.push(pr.topology(modules, pr.bases_for(modules, frequencies, s), edges))
                    rig.run(settle_s)
                    tr = rig.run(measure_s)
                sg = pr.subgraphs(tr)
                rl = float(np.mean(an.rolling_mean(sg.r_left, 50)))
                rr = float(np.mean(an.rolling_mean(sg.r_right, 50)))
                values.append(0.5 * (rl + rr))
                rows.append((d, trial, s, rl, rr))
                steps.advance(rec=tr)
            entries.append({"d": d, "r_steady": values})
    results = {
        "experiment": NAME,
        "degrees": entries,
        "choices": {**meter.rig_choices(), "k": k, "edge_weight": k / modules, "settle_s": settle_s, "measure_s": measure_s,
                    "rolling_samples": 50, "frequencies": frequencies,
                    "r_steady": "mean of the left and right subgraphs' window-mean r",
                    "graphs": "left and right subgraphs drawn independently (seeds s and s+1)"},
        "quick": quick, "seed": seed, "device": device_url, "device_seconds": meter.device_seconds, **meter.law_summary(),
    }
    results["rows"] = rows
    write_outputs(out, results, plots, quiet)
    return results


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, sparse.csv, Fig. S3 and the summary table."""
    entries = results["degrees"]
    write_results(out, results)
    write_csv(out / "sparse.csv", ["d", "trial", "graph_seed", "r_left", "r_right"], results["rows"])
    if plots:
        plot_sparse(out, results)
    print_table("sparse (Fig. S3)", ["d", "graphs", "mean r", "min r"],
                [(e["d"], len(e["r_steady"]), float(np.mean(e["r_steady"])), float(np.min(e["r_steady"])))
                 for e in entries], quiet)
