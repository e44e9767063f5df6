"""Every experiment at a small size against the real emulator (realistic plant and radio).

Checks each results file's keys and the paper's qualitative results: r rises with k; the phase difference
falls from near pi (n = 0) to near 0 (n = 6); failure thresholds grow with d; the learner locks to
both targets; the leader's loss is the leader-follower network's worst case.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from syncgraph.errors import EmulatorNotFound
from syncgraph.link.emu_binary import find_emulator

try:
    find_emulator()
except EmulatorNotFound as e:  # pragma: no cover - depends on the build
    pytest.skip(f"syncgraph-emu is not built ({e})", allow_module_level=True)

from syncgraph.experiments import cbe, faults, gait, lf_compare, phase, sparse, sweep  # noqa: E402
from syncgraph.experiments.reproduce import reproduce  # noqa: E402

URL = "emu://?plant=realistic&radio=realistic"


def _load(d: Path) -> dict:
    return json.loads((d / "results.json").read_text())


def test_sweep_r_rises_with_k(tmp_path):
    sweep.run(URL, tmp_path, trials=1, params={"modules": "7+9", "k_step": 25, "hold_s": 4.0, "steady_s": 2.0},
              quiet=True)
    res = _load(tmp_path)
    assert res["experiment"] == "sweep" and res["trials"] == 1 and res["plant"] == "realistic"
    for row in res["trials_rows"]:
        r = 0.5 * (np.asarray(row["r_left"]) + np.asarray(row["r_right"]))
        assert stats.spearmanr(row["k"], r).statistic > 0.7
        assert r[-1] > 0.9 > r[0] + 0.3
        assert row["k_critical"] is not None and 0 < row["k_critical"] <= 200
        # the plant's own spread and the drawn 0.2 Hz, measured at k = 0
        assert 0.1 < row["freq_std_hz"] < 0.6
    assert (tmp_path / "fig2a_sweep.png").exists() and (tmp_path / "critical.csv").exists()


def test_phase_falls_from_pi_to_zero_with_strong_inter_links(tmp_path):
    phase.run(URL, tmp_path, trials=1, params={"g": 450.0, "settle_s": 5.0, "measure_s": 4.0}, quiet=True)
    pts = _load(tmp_path)["points"]
    assert [p["n_positive"] for p in pts] == list(range(7))
    assert pts[0]["phase_diff_rad"] > np.pi - 0.4
    assert pts[6]["phase_diff_rad"] < 0.4
    assert stats.spearmanr(range(7), [p["phase_diff_rad"] for p in pts]).statistic < -0.8


def test_gait_modes_on_the_floor(tmp_path):
    gait.run(URL, tmp_path, trials=1, params={"settle_s": 5.0, "measure_s": 4.0}, quiet=True)
    m = _load(tmp_path)["modes"]
    assert m["in-phase"]["phase_diff_rad"] < 0.5 < np.pi - 0.5 < m["out-of-phase"]["phase_diff_rad"]
    assert m["in-phase"]["stance_overlap"] > m["out-of-phase"]["stance_overlap"] + 0.4


def test_sparse_results(tmp_path):
    sparse.run(URL, tmp_path, trials=2, params={"degrees": "3+7", "settle_s": 5.0, "measure_s": 4.0}, quiet=True)
    deg = _load(tmp_path)["degrees"]
    assert [e["d"] for e in deg] == [3, 7]
    assert all(len(e["r_steady"]) == 2 and all(0 <= r <= 1 for r in e["r_steady"]) for e in deg)
    assert np.mean(deg[1]["r_steady"]) > 0.9


def test_all_to_all_graphs_tolerate_more_losses_than_3_regular_ones(tmp_path):
    res = faults.run(URL, tmp_path, trials=6, params={"degrees": "3+7", "weightings": "k/d"}, quiet=True)
    d3, d7 = res["weightings"]["k/d"]
    for e in (d3, d7):
        assert e["n_graphs"] == 6 == e["n_excluded"] + e["n_survivors"] + e["n_failed"]
    assert d7["n_excluded"] == 0  # all-to-all at k = 200 synchronises
    m3, m7 = (faults.median_outcome(e, res["max_deactivations"]) for e in (d3, d7))
    assert m3 is not None and m7 > m3
    assert "d3" in res["traces"] or d3["n_excluded"] == 6


def test_learner_locks_to_both_targets(tmp_path):
    cbe.run(URL, tmp_path, trials=1, quiet=True)
    res = _load(tmp_path)
    eps = res["episodes"]
    assert [round(e["target_rad"], 3) for e in eps] == [round(np.pi, 3), 0.0]
    for e in eps:
        assert e["locked"] and e["time_to_lock_s"] > 0 and e["decisions"] >= 2
    assert res["traces"]["locks"] and len(res["traces"]["targets"]) == 2


def test_leader_loss_is_leader_follower_worst_case(tmp_path):
    lf_compare.run(URL, tmp_path, trials=2, quiet=True)
    res = _load(tmp_path)
    lf = res["controllers"]["leader-follower"]
    assert int(np.argmax(lf["rmse"])) == 0
    assert lf["rmse"][0] > 2 * max(lf["rmse"][1:])
    assert int(np.argmin(lf["m"])) == 0  # losing the leader costs the most order-parameter difference
    assert res["protocol"]["learner_during_deactivation"]["value"] == "frozen"


def test_reproduce_quick_writes_the_report(tmp_path):
    s = reproduce(tmp_path, quick=True, jobs=2, only=["phase", "gait"], progress=False)
    md = Path(s["report_md"]).read_text()
    assert "realistic/phase/fig2b_phase.png" in md and "ideal/phase/fig2b_phase.png" in md
    assert "fig3_in-phase.png" in md and "| phase |" in md and "Fitted, not predicted" in md
    assert "## Sensitivity" in md and "g (rule: 200.0)" in md
    res = _load(tmp_path / "realistic" / "phase")
    assert [e["parameter"] for e in res["sensitivity"]] == ["g"] and res["trials"] == phase.TRIALS.quick
    assert (tmp_path / "report.html").read_text().startswith("<!doctype html>")
    assert s["device_s"] > 0 and s["plants"] == ["realistic", "ideal"]
