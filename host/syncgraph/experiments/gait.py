"""Fig. 3: floor locomotion under positive (in-phase) and negative (out-of-phase) inter coupling.

Protocol (paper, Results): five modules on the floor (the emulator's stance-arc contact load on),
all-to-all subgraphs, dense inter-subgraph coupling all positive or all negative; gait diagram
(legs in stance over time, shaded by how many touch the ground) and sin(angle) averaged over each
side's five legs after a 3rd-order 6 Hz low-pass (Materials and Methods).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from syncgraph import analysis as an
from syncgraph.plots import plot_gait
from syncgraph.topology import families
from . import metrics as mt
from . import procedures as pr
from .common import DEFAULT_URL, Meter, Steps, print_table, rig_for, trial_seed, write_csv, write_results


NAME = "gait"
PAPER = "Fig. 3"
K_DEFAULT = 200.0
G_DEFAULT = 100.0
"""g of each inter link (weight g/N); with 25 links this is dense coupling, as the paper used."""
STANCE_CENTER_RAD = np.pi
"""The emulator's stance arc: a C-shaped leg touches the floor within +-60 degrees of pointing down."""
STANCE_WIDTH_RAD = 2 * np.pi / 3
MODES = {"in-phase": 1, "out-of-phase": -1}


def run(device_url: str = DEFAULT_URL, out_dir: Path | str = "out/gait", trials: int | None = None,
        seed: int = 1, quick: bool = False, *, modules: int = 5, k: float = K_DEFAULT, g: float = G_DEFAULT,
        settle_s: float | None = None, measure_s: float | None = None, frequencies: str = "plant",
        stance_center_rad: float = STANCE_CENTER_RAD, stance_width_rad: float = STANCE_WIDTH_RAD,
        quiet: bool = False, plots: bool = True) -> dict[str, Any]:
    """Both modes on one collective (``trials`` repetitions, default 1); results.json, gait.csv, Fig. 3."""
    out = Path(out_dir)
    trials = trials if trials is not None else 1
    settle_s = settle_s if settle_s is not None else (4.0 if quick else 10.0)
    measure_s = measure_s if measure_s is not None else (4.0 if quick else 10.0)
    a0, a1 = stance_center_rad - stance_width_rad / 2, stance_center_rad + stance_width_rad / 2
    meter = Meter()
    modes: dict[str, Any] = {}
    traces: dict[str, Any] = {}
    pairs = [(a, b) for a in range(modules) for b in range(modules)]
    with Steps("gait", trials * len(MODES), quiet) as steps:
        per_mode: dict[str, list[tuple[float, float]]] = {m: [] for m in MODES}
        for trial in range(trials):
            s = trial_seed(seed, modules, trial)
            bases = pr.bases_for(modules, frequencies, s)
            with rig_for(device_url, modules, s, meter) as rig:
                rig.set_floor_contact(True)
                for mode, sign in MODES.items():
                    edges = pr.complete_both(modules, k) + families.inter_links(modules, pairs, g, sign)
                    rig.push(pr.topology(modules, bases, edges))
                    rig.run(settle_s)
                    tr = rig.run(measure_s)
                    mag, _, _ = pr.steady_phase(tr)
                    # Ticks (75 ms) are coarse next to a 1/3-cycle stance at 2 Hz: read contact on a
                    # 100 Hz grid of the interpolated (unwrapped) angles.
                    fine = np.arange(tr.time_s[0], tr.time_s[-1], 0.01)
                    cl = mt.in_stance(an.resample_angles(tr.time_s, tr.left, fine), a0, a1)
                    cr = mt.in_stance(an.resample_angles(tr.time_s, tr.right, fine), a0, a1)
                    per_mode[mode].append((mag, mt.stance_overlap(cl, cr)))
                    if trial == 0:
                        traces[mode] = _trace(tr, fine, cl, cr)
                    steps.advance(rec=tr)
    for mode, vals in per_mode.items():
        modes[mode] = {"phase_diff_rad": float(np.mean([v[0] for v in vals])),
                       "stance_overlap": float(np.mean([v[1] for v in vals]))}
    results = {
        "experiment": NAME,
        "modes": modes,
        "traces": traces,
        "choices": {**meter.rig_choices(), "k": k, "g": g, "inter_links": "all 25 left-right pairs (dense), weight +-g/N",
                    "floor_contact": True, "stance_arc_rad": [a0, a1], "settle_s": settle_s, "measure_s": measure_s,
                    "lowpass_hz": 6.0, "frequencies": frequencies,
                    "stance_overlap": "|L and R in stance| / |L or R in stance| over legs and time"},
        "quick": quick, "seed": seed, "device": device_url, "device_seconds": meter.device_seconds, **meter.law_summary(),
    }
    write_results(out, results)
    write_csv(out / "gait.csv", ["mode", "phase_diff_rad", "stance_overlap"],
              [(m, v["phase_diff_rad"], v["stance_overlap"]) for m, v in modes.items()])
    if plots:
        plot_gait(out, results)
    print_table("gait (Fig. 3)", ["mode", "phase diff rad", "stance overlap"],
                [(m, v["phase_diff_rad"], v["stance_overlap"]) for m, v in modes.items()], quiet)
    return results


def _trace(tr: Any, fine: np.ndarray, cl: np.ndarray, cr: np.ndarray) -> dict[str, Any]:
    """Fig. 3 panels: stance per leg, legs on the ground (100 Hz grid), low-passed mean sin(angle) per side."""
    fs = an.sample_rate(tr.time_s)
    cutoff = min(6.0, 0.45 * fs)  # 6 Hz needs fs > 12 Hz; a slower tick keeps what it can
    sl = np.interp(fine, tr.time_s, an.butter_lowpass(np.sin(tr.left), cutoff, fs).mean(axis=1))
    sr = np.interp(fine, tr.time_s, an.butter_lowpass(np.sin(tr.right), cutoff, fs).mean(axis=1))
    return {"t_s": (fine - fine[0]).tolist(), "stance_left": cl.astype(int).T.tolist(),
            "stance_right": cr.astype(int).T.tolist(), "on_ground": (cl.sum(1) + cr.sum(1)).tolist(),
            "sin_left": sl.tolist(), "sin_right": sr.tolist(), "lowpass_hz": cutoff}
