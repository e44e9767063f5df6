"""The experiment figures as a paper needs them: vector and 300 dpi raster,
the same symbols everywhere, every reference line named in a legend."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from syncgraph import plots


def _sweep() -> dict:
    k = list(range(0, 401, 100))
    return {"trials": [{"modules": n, "k": k, "r_left": list(np.linspace(0.3, 1, len(k))),
                        "r_right": list(np.linspace(0.3, 1, len(k))), "k_critical": 200, "freq_std_hz": 0.1}
                       for n in (7, 8)]}


def _phase() -> dict:
    return {"points": [{"n_positive": n, "phase_diff_rad": np.pi * (1 - n / 6), "phase_diff_std_rad": 0.1}
                       for n in range(7)]}


def _faults() -> dict:
    t = list(np.linspace(0, 10, 50))
    return {"traces": {"d3": {"t_s": t, "r_left": [0.95] * 50, "r_right": [0.9] * 50, "deactivation_s": [2.0, 4.0],
                              "modules": [3, 5], "failure_s": 6.0, "d": 3}},
            "degrees": [{"d": d, "mean": 3.0 + d / 4, "ci95": [2.0, 5.0]} for d in (3, 5, 7)]}


def _cbe() -> dict:
    t = list(np.linspace(0, 60, 100))
    return {"traces": {"t_s": t, "robot_phase_diff_rad": [list(np.sin(t))], "phase_diff_rad": list(np.sin(t)),
                       "targets": [[0.0, 1], [30.0, 0]], "locks": [[20.0, 1]],
                       "links": [[0.0, 1, 0], [10.0, 3, 1], [40.0, 2, 4]]}}


def _lf() -> dict:
    ctrl = {"m": [1.0 + 0.1 * i for i in range(9)], "rmse": [0.2] * 9, "worst_rmse": 0.2, "mean_rmse": 0.2}
    return {"controllers": {"leader-follower": ctrl, "cbe": ctrl},
            "details": {"cbe": {"baseline_m": 1.0}, "leader-follower": {"baseline_m": 1.0}}}


def _sparse() -> dict:
    return {"degrees": [{"d": d, "r_steady": [0.5, 0.7, 0.9]} for d in (3, 5, 7)]}


CASES = {
    "sparse": (plots.plot_sparse, _sparse, ["mean over graphs"]),
    "sweep": (plots.plot_sweep, _sweep, ["1/√N, N = 7 (incoherent)", "r = 0.9 (synchronised)"]),
    "phase": (plots.plot_phase, _phase, ["|ψ_L − ψ_R| (rad)", "π/2"]),
    "faults": (plots.plot_faults, _faults, ["r = 0.6 (failure threshold)", "failure detected",
                                            "a unit deactivated (its number above)"]),
    "cbe": (plots.plot_cbe, _cbe, ["new target (value above)", "links locked", "|ψ_L − ψ_R| (rad)"]),
    "lf": (plots.plot_lf, _lf, ["all active (baseline)", "deactivated robot"]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_figure_is_written_as_pdf_svg_and_a_300_dpi_png_with_its_symbols_and_legends(
        name: str, tmp_path: Path) -> None:
    draw, make, texts = CASES[name]
    out = draw(tmp_path, make())
    pngs = out if isinstance(out, list) else [out]
    svg_text = ""
    for png in pngs:
        assert png.suffix == ".png"
        dpi = Image.open(png).info["dpi"]
        assert round(dpi[0]) == plots.PNG_DPI and round(dpi[1]) == plots.PNG_DPI
        assert png.with_suffix(".pdf").read_bytes().startswith(b"%PDF")
        svg_text += png.with_suffix(".svg").read_text(encoding="utf-8")
    for t in texts:
        assert t.replace("&", "&amp;") in svg_text, f"{name}: {t!r} not drawn"
    for png in pngs:  # the report says what each one shows
        assert plots.caption(png.stem) != png.stem and plots.caption(png.stem).startswith("Fig. "), png.stem
    # Spelled-out Greek never appears in a label.
    labels = " ".join(re.findall(r">([^<]*)<", svg_text))
    assert not re.search(r"\b(psi|theta|pi)\b", labels), labels


def test_integer_quantities_get_integer_ticks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[list[float]] = []
    save = plots._save

    def keep_ticks(fig, path):  # type: ignore[no-untyped-def]
        fig.canvas.draw()
        seen.append([float(v) for v in fig.axes[0].get_xticks()
                     if fig.axes[0].get_xlim()[0] <= v <= fig.axes[0].get_xlim()[1]])
        return save(fig, path)

    monkeypatch.setattr(plots, "_save", keep_ticks)
    # Few and close values, where a plain axis would put ticks at halves and fifths.
    phase = _phase()
    phase["points"] = phase["points"][:2]
    faults = _faults()
    faults["degrees"] = faults["degrees"][:2]
    faults["degrees"][1]["d"] = 4
    plots.plot_phase(tmp_path, phase)
    plots.plot_faults(tmp_path, faults)  # the inset: degree d
    assert len(seen) == 3 and all(seen)
    for ticks in (seen[0], seen[2]):
        assert all(v == int(v) for v in ticks), ticks
