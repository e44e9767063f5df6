"""Fig. 3: floor locomotion under positive (in-phase) and negative (out-of-phase) inter coupling.

Protocol (paper, Results): five modules on the floor (the emulator's stance-arc contact load on),
all-to-all subgraphs, dense inter-subgraph coupling all positive or all negative; gait diagram
(legs in stance over time, shaded by how many touch the ground) and sin(angle) averaged over each
side's five legs after a 3rd-order 6 Hz low-pass (Materials and Methods).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_gait
from syncgraph.topology import families
from . import metrics as mt
from . import frequencies as fq
from . import procedures as pr
from . import rules
from .common import DEFAULT_URL, Meter, Steps, header, print_table, rig_for, trial_seed, write_csv, write_results
from .protocol import Choice, Trials, resolve


NAME = "gait"
PAPER = "Fig. 3"
TRIALS = Trials(10, 2, "the paper shows one representative run per mode for Fig. 3; 10 fresh starts, its count "
                       "for the other experiments")
STANCE_CENTER_RAD = np.pi
"""The emulator's stance arc: a C-shaped leg touches the floor within +-60 degrees of pointing down."""
STANCE_WIDTH_RAD = 2 * np.pi / 3
MODES = {"in-phase": 1, "out-of-phase": -1}
END_TOLERANCE_RAD = 0.5
PROTOCOL: dict[str, Choice] = {
    "modules": Choice(5, "paper: five coupled robot modules on the floor", "paper"),
    "k": rules.K_RULE,
    "g": rules.G_RULE,
    "inter_links": Choice("all 25 left-right pairs", "paper: 'these demonstrations used dense inter-subgraph "
                                                     "coupling'", "paper"),
    "settle_s": Choice(8.0, "the 8 s the paper gave each setting to settle in Fig. 2A", "paper"),
    "measure_s": Choice(8.0, "a steady window as long as the settle", "default"),
    "lowpass_hz": Choice(6.0, "paper, Materials and Methods: Fig. 3 angles low-passed at 6 Hz (3rd order)", "paper"),
    "stance_arc_rad": Choice((float(STANCE_CENTER_RAD - STANCE_WIDTH_RAD / 2), float(STANCE_CENTER_RAD + STANCE_WIDTH_RAD / 2)),
                             "the emulator's floor contact: a leg is in stance within 60 degrees of pointing down",
                             "physics"),
    "frequencies": rules.FREQUENCIES_RULE,
    "mean_hz": rules.MEAN_HZ_RULE,
    "std_hz": rules.STD_HZ_RULE,
}
ALLOWED = {"frequencies": rules.FREQUENCY_VARIANTS}


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/gait", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, params: Mapping[str, Any] | None = None,
        quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """Both modes on ``trials`` fresh emulators; results.json, gait.csv, Fig. 3."""
    p, table = resolve(PROTOCOL, params, ALLOWED)
    n_trials = TRIALS.count(quick, trials)
    modules = p["modules"]
    a0, a1 = p["stance_arc_rad"]
    meter = Meter()
    modes: dict[str, Any] = {}
    traces: dict[str, Any] = {}
    pairs = [(a, b) for a in range(modules) for b in range(modules)]
    per_mode: dict[str, list[tuple[float, float]]] = {m: [] for m in MODES}
    with Steps("gait", n_trials * len(MODES), quiet) as steps:
        for trial in range(n_trials):
            s = trial_seed(seed, modules, trial)
            with rig_for(device_url, modules, s, meter) as rig:
                # Calibrated with the legs suspended, as the paper's stationary holders; then on the floor.
                bases = fq.assign(rig, modules, p["frequencies"], p["mean_hz"], p["std_hz"], s).bases
                rig.set_floor_contact(True)
                for mode, sign in MODES.items():
                    edges = pr.complete_both(modules, p["k"]) + families.inter_links(modules, pairs, p["g"], sign)
                    rig.push(pr.topology(modules, bases, edges))
                    rig.run(p["settle_s"])
                    tr = rig.run(p["measure_s"])
                    mag, _, _ = pr.steady_phase(tr)
                    # Ticks (75 ms) are coarse next to a 1/3-cycle stance at 2 Hz: read contact on a
                    # 100 Hz grid of the interpolated (unwrapped) angles.
                    fine = np.arange(tr.time_s[0], tr.time_s[-1], 0.01)
                    cl = mt.in_stance(an.resample_angles(tr.time_s, tr.left, fine), a0, a1)
                    cr = mt.in_stance(an.resample_angles(tr.time_s, tr.right, fine), a0, a1)
                    per_mode[mode].append((mag, mt.stance_overlap(cl, cr)))
                    if trial == 0:
                        traces[mode] = _trace(tr, fine, cl, cr, p["lowpass_hz"])
                    steps.advance(rec=tr)
    for mode, vals in per_mode.items():
        ph = np.asarray([v[0] for v in vals])
        ov = np.asarray([v[1] for v in vals])
        modes[mode] = {"phase_diff_rad": float(ph.mean()), "stance_overlap": float(ov.mean()),
                       "phase_diff_std_rad": float(ph.std(ddof=1)) if len(ph) > 1 else None,
                       "stance_overlap_std": float(ov.std(ddof=1)) if len(ov) > 1 else None,
                       "per_trial": [list(v) for v in vals]}
    results = header(NAME, table, n_trials, TRIALS.reason, device_url, seed, quick, meter)
    results.update({"modes": modes, "traces": traces})
    write_outputs(Path(out_dir), results, plots, quiet)
    return results


def headline(results: Mapping[str, Any]) -> tuple[str, float | None]:
    m = results["modes"]
    return "stance overlap in-phase minus out-of-phase", m["in-phase"]["stance_overlap"] - m["out-of-phase"]["stance_overlap"]


def holds(results: Mapping[str, Any]) -> bool:
    """The paper's conclusion: positive coupling gives in-phase, negative out-of-phase coordination."""
    m = results["modes"]
    return bool(m["in-phase"]["phase_diff_rad"] < END_TOLERANCE_RAD
                and m["out-of-phase"]["phase_diff_rad"] > np.pi - END_TOLERANCE_RAD
                and m["in-phase"]["stance_overlap"] > m["out-of-phase"]["stance_overlap"])


def write_outputs(out: Path, results: dict[str, Any], plots: bool = True, quiet: bool = False) -> None:
    """results.json, gait.csv, Fig. 3 and the summary table."""
    modes = results["modes"]
    write_results(out, results)
    write_csv(out / "gait.csv", ["mode", "phase_diff_rad", "stance_overlap"],
              [(m, v["phase_diff_rad"], v["stance_overlap"]) for m, v in modes.items()])
    if plots:
        plot_gait(out, results)
    print_table(f"gait (Fig. 3), {results['plant']} plant", ["mode", "phase diff rad", "stance overlap"],
                [(m, v["phase_diff_rad"], v["stance_overlap"]) for m, v in modes.items()], quiet)


def _trace(tr: Any, fine: np.ndarray, cl: np.ndarray, cr: np.ndarray, lowpass_hz: float) -> dict[str, Any]:
    """Fig. 3 panels: stance per leg, legs on the ground (100 Hz grid), low-passed mean sin(angle) per side."""
    fs = an.sample_rate(tr.time_s)
    cutoff = min(lowpass_hz, 0.45 * fs)  # 6 Hz needs fs > 12 Hz; a slower tick keeps what it can
    sl = np.interp(fine, tr.time_s, an.butter_lowpass(np.sin(tr.left), cutoff, fs).mean(axis=1))
    sr = np.interp(fine, tr.time_s, an.butter_lowpass(np.sin(tr.right), cutoff, fs).mean(axis=1))
    return {"t_s": (fine - fine[0]).tolist(), "stance_left": cl.astype(int).T.tolist(),
            "stance_right": cr.astype(int).T.tolist(), "on_ground": (cl.sum(1) + cr.sum(1)).tolist(),
            "sin_left": sl.tolist(), "sin_right": sr.tolist(), "lowpass_hz": cutoff}
