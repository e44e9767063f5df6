"""Fig. S3: steady-state synchronisation of sparse d-regular subgraphs.

Protocol (paper, Results): N = 8, each subgraph a random connected d-regular graph, d = 3..7
(7 is all-to-all), ten graphs per d, legs suspended; steady-state r after a rolling average of
50 samples (Materials and Methods). Each graph runs on its own fresh emulator.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_sparse
from . import frequencies as fq
from . import procedures as pr
from . import rules
from .common import DEFAULT_URL, Meter, Steps, header, print_table, rig_for, trial_seed, write_csv, write_results
from .faults import edges_for
from .protocol import Choice, Trials, resolve

NAME = "sparse"
PAPER = "Fig. S3"
TRIALS = Trials(10, 2, rules.trial_count_reason(10, "for each d, ten random graphs (connected) were tested"))
SYNC_R = 0.9
PROTOCOL: dict[str, Choice] = {
    "modules": Choice(8, "paper: N = 8 robot modules", "paper"),
    "degrees": Choice((3, 4, 5, 6, 7), "paper: d from 3 to 7 (7 is all-to-all)", "paper"),
    "k": rules.K_RULE,
    "weighting": rules.WEIGHTING_RULE,
    "settle_s": Choice(8.0, "the 8 s the paper let each coupling value reach synchrony in Fig. 2A", "paper"),
    "measure_s": Choice(8.0, "a steady window as long as the settle", "default"),
    "rolling_samples": Choice(50, "paper, Materials and Methods: Fig. S3's order parameters rolling-averaged over "
                                  "50 samples", "paper"),
    "frequencies": rules.FREQUENCIES_RULE,
    "mean_hz": rules.MEAN_HZ_RULE,
    "std_hz": rules.STD_HZ_RULE,
}
ALLOWED = {"frequencies": rules.FREQUENCY_VARIANTS, "weighting": rules.WEIGHTINGS}


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/sparse", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        degrees: Sequence[int] | None = None, quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """``trials`` random graphs per degree (paper: 10); writes results.json, sparse.csv, Fig. S3."""
    p, table = resolve(PROTOCOL, params, ALLOWED)
    n_trials = TRIALS.count(quick, trials)
    run_degrees = [d for d in p["degrees"] if degrees is None or d in degrees]
    modules = p["modules"]
    meter = Meter()
    entries, rows = [], []
    with Steps("sparse", len(run_degrees) * n_trials, quiet) as steps:
        for d in run_degrees:
            values = []
            for trial in range(n_trials):
                s = trial_seed(seed, modules, d, trial)
                with rig_for(device_url, modules, s, meter) as rig:
                    bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], s).bases
                    rig.push(pr.topology(modules, bases, edges_for(modules, d, p["k"], p["weighting"], s)))
                    rig.run(p["settle_s"])
                    tr = rig.run(p["measure_s"])
                sg = pr.subgraphs(tr)
                rl = float(np.mean(an.rolling_mean(sg.r_left, p["rolling_samples"])))
                rr = float(np.mean(an.rolling_mean(sg.r_right, p["rolling_samples"])))
                values.append(0.5 * (rl + rr))
                rows.append((d, trial, s, rl, rr))
                steps.advance(rec=tr)
            entries.append({"d": d, "r_steady": values,
                            "n_synchronised": int(sum(v > SYNC_R for v in values))})
    results = header(NAME, table, n_trials, TRIALS.reason, device_url, seed, quick, meter)
    results.update({"degrees": entries, "rows": rows})
    write_outputs(Path(out_dir), results, plots, quiet)
    return results


def headline(results: Mapping[str, Any]) -> tuple[str, float | None]:
    return "smallest mean steady r over d", min(float(np.mean(e["r_steady"])) for e in results["degrees"])


def holds(results: Mapping[str, Any]) -> bool:
    """The paper's conclusion: every d keeps the subgraphs synchronised (mean r > 0.9 for every d)."""
    return all(float(np.mean(e["r_steady"])) > SYNC_R for e in results["degrees"])


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, sparse.csv, Fig. S3 and the summary table."""
    entries = results["degrees"]
    write_results(out, results)
    write_csv(out / "sparse.csv", ["d", "trial", "graph_seed", "r_left", "r_right"], results["rows"])
    if plots:
        plot_sparse(out, results)
    print_table(f"sparse (Fig. S3), {results['plant']} plant", ["d", "graphs", "mean r", "min r", "r > 0.9"],
                [(e["d"], len(e["r_steady"]), float(np.mean(e["r_steady"])), float(np.min(e["r_steady"])),
                  e["n_synchronised"]) for e in entries], quiet)
