"""Fig. 2B: the left-right phase difference programmed by n positive links out of six.

Protocol (paper, Results): N = 9, all-to-all subgraphs, six fixed inter links between
predefined left-right pairs, switched from all negative (n = 0) to all positive (n = 6) one by
one in the same run; the steady-state phase difference after a rolling average of 10 samples.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from syncgraph.plots import plot_phase
from syncgraph.topology import families
from . import procedures as pr
from .common import DEFAULT_URL, Meter, Steps, print_table, rig_for, trial_seed, write_csv, write_results


NAME = "phase"
PAPER = "Fig. 2B"
K_DEFAULT = 300.0
"""Intra coupling, unstated for Fig. 2B: above the sweep's critical couplings so both sides stay
synchronised while the inter links pull on them (k = 200 left some seeds partly drifting)."""
G_DEFAULT = 450.0
"""Inter-link strength g (weight g/N = 50), unstated in the paper. At g = 150 the sides of some seeds
locked 0.5-0.8 rad away from pi and 0 (offset asin(mismatch / coupling)); g = 300-450 reaches the ends."""


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/phase", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, modules: int = 9, links: int = 6, k: float = K_DEFAULT,
        g: float = G_DEFAULT, settle_s: float | None = None, measure_s: float | None = None,
        frequencies: str = "plant", quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """Run the n = 0..links sequence ``trials`` times and write results.json, phase.csv and Fig. 2B."""
    out = Path(out_dir)
    trials = trials if trials is not None else (1 if quick else 3)
    settle_s = settle_s if settle_s is not None else (4.0 if quick else 10.0)
    measure_s = measure_s if measure_s is not None else (4.0 if quick else 10.0)
    meter = Meter()
    members = families.spread_modules(modules, links)
    per_trial: list[dict[str, Any]] = []
    with Steps("phase", trials * (links + 1), quiet) as steps:
        for trial in range(trials):
            s = trial_seed(seed, modules, trial)
            bases = pr.bases_for(modules, frequencies, s)
            intra = pr.complete_both(modules, k)
            with rig_for(device_url, modules, s, meter) as rig:
                for n in range(links + 1):
                    edges = intra + families.n_positive(modules, links, n, g, members)
                    rig.push(pr.topology(modules, bases, edges))
                    rig.run(settle_s)
                    tr = rig.run(measure_s)
                    mag, signed, std = pr.steady_phase(tr)
                    per_trial.append({"trial": trial, "n_positive": n, "phase_diff_rad": mag, "signed_rad": signed,
                                      "std_rad": std})
                    steps.advance(rec=tr)
    points = []
    for n in range(links + 1):
        rows = [p for p in per_trial if p["n_positive"] == n]
        # Average the trials' signed means through unit vectors so a wrap near pi cannot bias the mean.
        z = np.mean([np.exp(1j * p["signed_rad"]) for p in rows])
        spread = [p["std_rad"] for p in rows]
        between = np.std([p["phase_diff_rad"] for p in rows]) if len(rows) > 1 else 0.0
        points.append({"n_positive": n, "phase_diff_rad": float(abs(np.angle(z))),
                       "phase_diff_std_rad": float(np.sqrt(np.mean(np.square(spread)) + between**2))})
    results = {
        "experiment": NAME,
        "points": points,
        "per_trial": per_trial,
        "choices": {**meter.rig_choices(), "k": k, "g": g, "inter_link_weight": g / modules, "links": links, "link_modules": members,
                    "settle_s": settle_s, "measure_s": measure_s, "rolling_samples": 10, "frequencies": frequencies,
                    "sequence": "n = 0..6 in one run per trial, as the paper switched links one by one",
                    "std": "root of mean within-window variance plus between-trial variance"},
        "quick": quick, "seed": seed, "device": device_url, "device_seconds": meter.device_seconds, **meter.law_summary(),
    }
    write_results(out, results)
    write_csv(out / "phase.csv", ["n_positive", "phase_diff_rad", "phase_diff_std_rad"],
              [(p["n_positive"], p["phase_diff_rad"], p["phase_diff_std_rad"]) for p in points])
    if plots:
        plot_phase(out, results)
    print_table("phase (Fig. 2B)", ["n positive", "phase diff rad", "std rad"],
                [(p["n_positive"], p["phase_diff_rad"], p["phase_diff_std_rad"]) for p in points], quiet)
    return results
