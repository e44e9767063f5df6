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
    sweep.run(URL, tmp_path, trials=1, modules=(7, 9), k_step=25, hold_s=4.0, quiet=True)
    res = _load(tmp_path)
    assert res["experiment"] == "sweep"
    for row in res["trials"]:
        assert set(row) >= {"modules", "trial", "freq_std_hz", "k", "r_left", "r_right", "k_critical"}
        r = 0.5 * (np.asarray(row["r_left"]) + np.asarray(row["r_right"]))
        assert stats.spearmanr(row["k"], r).statistic > 0.7
        assert r[-1] > 0.9 > r[0] + 0.3
        assert row["k_critical"] is not None and 0 < row["k_critical"] <= 200
        assert 0.05 < row["freq_std_hz"] < 0.6  # the plant's spread, measured at k = 0
    assert (tmp_path / "fig2a_sweep.png").exists() and (tmp_path / "critical.csv").exists()


def test_phase_falls_from_pi_to_zero(tmp_path):
    phase.run(URL, tmp_path, trials=1, settle_s=5.0, measure_s=4.0, quiet=True)
    pts = _load(tmp_path)["points"]
    assert [p["n_positive"] for p in pts] == list(range(7))
    assert pts[0]["phase_diff_rad"] > np.pi - 0.4
    assert pts[6]["phase_diff_rad"] < 0.4
    assert stats.spearmanr(range(7), [p["phase_diff_rad"] for p in pts]).statistic < -0.8


def test_gait_modes_on_the_floor(tmp_path):
    gait.run(URL, tmp_path, settle_s=5.0, measure_s=4.0, quiet=True)
    m = _load(tmp_path)["modes"]
    assert m["in-phase"]["phase_diff_rad"] < 0.5 < np.pi - 0.5 < m["out-of-phase"]["phase_diff_rad"]
    assert m["in-phase"]["stance_overlap"] > m["out-of-phase"]["stance_overlap"] + 0.4


def test_sparse_results(tmp_path):
    sparse.run(URL, tmp_path, trials=2, degrees=(3, 7), settle_s=5.0, measure_s=4.0, quiet=True)
    deg = _load(tmp_path)["degrees"]
    assert [e["d"] for e in deg] == [3, 7]
    assert all(len(e["r_steady"]) == 2 and all(0 <= r <= 1 for r in e["r_steady"]) for e in deg)
    assert np.mean(deg[1]["r_steady"]) > 0.9


def test_failure_threshold_grows_with_degree(tmp_path):
    faults.run(URL, tmp_path, trials=6, degrees=(3, 7), quiet=True)
    res = _load(tmp_path)
    d3, d7 = res["degrees"]
    for e in (d3, d7):
        assert set(e) == {"d", "deactivations_to_failure", "mean", "ci95"} and len(e["deactivations_to_failure"]) == 6
        assert e["ci95"][0] <= e["mean"] <= e["ci95"][1]
    assert d7["mean"] > d3["mean"] + 1.0
    assert "d3" in res["traces"]


def test_learner_locks_to_both_targets(tmp_path):
    cbe.run(URL, tmp_path, trials=2, quiet=True)
    res = _load(tmp_path)
    eps = res["episodes"]
    assert [round(e["target_rad"], 3) for e in eps] == [round(np.pi, 3), 0.0]
    for e in eps:
        assert set(e) == {"target_rad", "locked", "time_to_lock_s", "decisions", "positive_links", "negative_links"}
        assert e["locked"] and e["time_to_lock_s"] > 0 and e["decisions"] >= 2
    assert res["traces"]["locks"] and len(res["traces"]["targets"]) == 2


def test_leader_loss_is_leader_follower_worst_case(tmp_path):
    lf_compare.run(URL, tmp_path, trials=2, quiet=True)
    c = _load(tmp_path)["controllers"]
    lf, cb = c["leader-follower"], c["cbe"]
    for v in (lf, cb):
        assert set(v) == {"m", "rmse", "worst_rmse", "mean_rmse"} and len(v["m"]) == 5 and len(v["rmse"]) == 5
    assert int(np.argmax(lf["rmse"])) == 0
    assert lf["rmse"][0] > 2 * max(lf["rmse"][1:])
    assert int(np.argmin(lf["m"])) == 0  # losing the leader costs the most order-parameter difference
    assert cb["worst_rmse"] < lf["worst_rmse"]


def test_reproduce_quick_writes_the_report(tmp_path):
    s = reproduce(tmp_path, quick=True, jobs=2, only=["phase", "gait"], progress=False)
    md = Path(s["report_md"]).read_text()
    assert "fig2b_phase.png" in md and "fig3_in-phase.png" in md and "| phase |" in md
    assert (tmp_path / "report.html").read_text().startswith("<!doctype html>")
    assert s["device_s"] > 0
