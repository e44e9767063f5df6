"""An experiment run with ``emu://?law-compare`` records how far the integer law ever strayed
from the float law over all its trials (the figure `reproduce` reports for the C6's law)."""

from __future__ import annotations

import json

from syncgraph.experiments import run_experiment
from syncgraph.experiments.reproduce import merge


def test_phase_experiment_records_the_law_comparison(tmp_path) -> None:  # noqa: ANN001
    res = run_experiment("phase", device_url="emu://?law-compare", out_dir=tmp_path, trials=1, quick=True)
    lc = res["law_comparison"]
    assert lc["ticks"] > 100
    assert lc["max_difference_counts"] <= 1
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["law_comparison"] == lc


def test_without_comparison_nothing_is_claimed(tmp_path) -> None:  # noqa: ANN001
    res = run_experiment("phase", device_url="emu://?plant=ideal&radio=ideal", out_dir=tmp_path, trials=1,
                         quick=True)
    assert "law_comparison" not in res


def test_shards_merge_their_comparisons() -> None:
    parts = [{"device_seconds": 1.0, "items": [], "law_comparison": {"ticks": 10, "ticks_differing": 2,
                                                                      "max_difference_counts": 1}},
             {"device_seconds": 2.0, "items": [], "law_comparison": {"ticks": 5, "ticks_differing": 0,
                                                                      "max_difference_counts": 0}}]
    for p in parts:
        p["rows"], p["degrees"] = [], []
    merged = merge("sparse", parts)
    assert merged["law_comparison"] == {"ticks": 15, "ticks_differing": 2, "max_difference_counts": 1}
