"""Experiment procedures on the real core: protocol shape, results files, bookkeeping.

The device is the emulator with its ideal plant, radio and encoders (fast and exact); the
paper's physics is checked with the realistic plant in test_experiments_emu.py. Here we check
what the procedures do: which topologies they push, how long they run, what they write, and
that bad input is refused.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from syncgraph.cli.app import cli
from syncgraph.errors import EmulatorNotFound
from syncgraph.experiments import cbe, common, faults, gait, lf_compare, phase, report, reproduce, sparse, sweep
from syncgraph.experiments.session_rig import SessionRig
from syncgraph.link.emu_binary import find_emulator

try:
    find_emulator()
except EmulatorNotFound as e:  # pragma: no cover - depends on the build
    pytest.skip(f"syncgraph-emu is not built ({e})", allow_module_level=True)

EMU = "emu://?plant=ideal&radio=ideal&encoder=ideal"
"""The emulator whose legs turn at exactly 4 * cmp / TOP rev/s, over a lossless radio."""


class Recorder(SessionRig):
    """The emulator rig, remembering every call, to check the protocol a procedure follows."""

    log: list[tuple] = []

    def __init__(self, url: str, modules: int, seed: int) -> None:
        opened = SessionRig.open(common.emulator_url(EMU, modules, seed), modules)
        super().__init__(opened.dev, modules)

    def push(self, topology):
        Recorder.log.append(("push", len(topology.edges), topology.tick_ms))
        super().push(topology)

    def run(self, seconds):
        Recorder.log.append(("run", round(seconds, 3)))
        return super().run(seconds)

    def deactivate(self, module):
        Recorder.log.append(("deactivate", module))
        super().deactivate(module)

    def reactivate(self, module):
        Recorder.log.append(("reactivate", module))
        super().reactivate(module)


common.register_rig_factory("rec", Recorder)


def _load(d: Path) -> dict:
    return json.loads((d / "results.json").read_text())


def test_sweep_follows_the_paper_protocol(tmp_path):
    Recorder.log = []
    res = sweep.run("rec://", tmp_path, trials=1, modules=(7,), k_step=50, hold_s=2.0, quiet=True, plots=False)
    runs = [e[1] for e in Recorder.log if e[0] == "run"]
    # every k: a hold then 0.4 s at k = 0
    assert runs == [2.0, 0.4] * 5
    pushes = [e[1] for e in Recorder.log if e[0] == "push"]
    assert pushes[0::2] == [0, 84, 84, 84, 84] and set(pushes[1::2]) == {0}  # 2 * 7 * 6 directed edges
    row = _load(tmp_path)["trials"][0]
    assert set(row) == {"modules", "trial", "freq_std_hz", "k", "r_left", "r_right", "k_critical"}
    assert row["k"] == [0, 50, 100, 150, 200]
    assert res["device_seconds"] == pytest.approx(5 * 2.4, rel=0.02)
    assert (tmp_path / "sweep.csv").read_text().count("\n") == 1 + 5


def test_sweep_rejects_a_steady_window_longer_than_the_hold(tmp_path):
    with pytest.raises(ValueError, match="steady window"):
        sweep.run(EMU, tmp_path, trials=1, hold_s=2.0, steady_s=3.0, quiet=True)
    assert not (tmp_path / "results.json").exists()


def test_phase_points_cover_every_n_in_range(tmp_path):
    phase.run(EMU, tmp_path, trials=1, settle_s=1.0, measure_s=1.5, quiet=True, plots=False)
    pts = _load(tmp_path)["points"]
    assert [p["n_positive"] for p in pts] == list(range(7))
    for p in pts:
        assert set(p) == {"n_positive", "phase_diff_rad", "phase_diff_std_rad"}
        assert 0.0 <= p["phase_diff_rad"] <= np.pi


def test_faults_deactivates_in_a_seeded_random_order_until_failure(tmp_path):
    Recorder.log = []
    res = faults.run("rec://", tmp_path, trials=2, degrees=(5,), k=800, settle_s=3.0, interval_s=1.5, quiet=True,
                      plots=False)
    graphs: list[list[int]] = []
    for e in Recorder.log:
        if e[0] == "push":
            graphs.append([])
        elif e[0] == "deactivate":
            graphs[-1].append(e[1])
    assert len(graphs) == 2
    for order in graphs:
        assert order and len(set(order)) == len(order)  # never the same module twice within a graph
    entry = _load(tmp_path)["degrees"][0]
    assert set(entry) == {"d", "deactivations_to_failure", "mean", "ci95"}
    counts = entry["deactivations_to_failure"]
    assert len(counts) == 2 and all(1 <= c <= 7 for c in counts)
    assert entry["mean"] == pytest.approx(np.mean(counts))
    assert "d5" in res["traces"]


def test_sparse_and_gait_results_shapes(tmp_path):
    sparse.run(EMU, tmp_path / "s", trials=2, degrees=(3, 7), settle_s=1.0, measure_s=2.0, quiet=True, plots=False)
    deg = _load(tmp_path / "s")["degrees"]
    assert [e["d"] for e in deg] == [3, 7] and all(len(e["r_steady"]) == 2 for e in deg)
    gait.run(EMU, tmp_path / "g", settle_s=1.0, measure_s=2.0, quiet=True)
    modes = _load(tmp_path / "g")["modes"]
    assert set(modes) == {"in-phase", "out-of-phase"}
    for v in modes.values():
        assert set(v) == {"phase_diff_rad", "stance_overlap"}
    assert (tmp_path / "g" / "fig3_in-phase.png").stat().st_size > 1000


def test_cbe_candidate_sets_are_the_papers():
    rng = np.random.default_rng(0)
    anti = cbe.candidates(5, np.pi, rng)
    inph = cbe.candidates(5, 0.0, rng)
    assert sum(c.sign < 0 for c in anti) == 25 and sum(c.sign > 0 for c in anti) == 15
    assert sum(c.sign > 0 for c in inph) == 25 and sum(c.sign < 0 for c in inph) == 15
    assert len({(c.left, c.right, c.sign) for c in anti}) == 40
    with pytest.raises(ValueError, match="pairs"):
        cbe.candidates(3, np.pi, rng)


def test_cbe_episodes_alternate_targets(tmp_path):
    cbe.run(EMU, tmp_path, trials=3, timeout_s=20.0, hold_s=1.0, quiet=True)
    eps = _load(tmp_path)["episodes"]
    assert [e["target_rad"] for e in eps] == pytest.approx([np.pi, 0.0, np.pi])
    for e in eps:
        assert set(e) == {"target_rad", "locked", "time_to_lock_s", "decisions", "positive_links", "negative_links"}


def test_lf_compare_deactivates_each_robot_in_turn(tmp_path):
    Recorder.log = []
    lf_compare.run("rec://", tmp_path, trials=1, down_s=2.0, up_s=1.0, settle_s=1.0, learn_timeout_s=10.0,
                   quiet=True, plots=False)
    seq = [e for e in Recorder.log if e[0] in ("deactivate", "reactivate")]
    want = [(op, m) for m in range(5) for op in ("deactivate", "reactivate")]
    assert seq == want * 2  # leader-follower, then CBE
    ctrl = _load(tmp_path)["controllers"]
    for c in ("leader-follower", "cbe"):
        assert set(ctrl[c]) == {"m", "rmse", "worst_rmse", "mean_rmse"}
        assert len(ctrl[c]["m"]) == 5 and ctrl[c]["worst_rmse"] == pytest.approx(max(ctrl[c]["rmse"]))


def test_reproduce_merges_shards_like_one_run(tmp_path):
    parts = [{"experiment": "faults", "degrees": [{"d": 5}], "traces": {"d5": 1}, "censored": {"5": 0},
              "rows": [(5, 0)], "device_seconds": 2.0},
             {"experiment": "faults", "degrees": [{"d": 3}], "traces": {"d3": 2}, "censored": {"3": 1},
              "rows": [(3, 0)], "device_seconds": 3.0}]
    m = reproduce.merge("faults", parts)
    assert [e["d"] for e in m["degrees"]] == [3, 5]
    assert m["traces"] == {"d5": 1, "d3": 2} and m["device_seconds"] == 5.0 and m["rows"] == [(3, 0), (5, 0)]


def test_report_rows_follow_the_numbers():
    lf = {"controllers": {
        "leader-follower": {"m": [0.5, 1.9, 1.9, 1.9, 1.9], "rmse": [1.8, 0.3, 0.3, 0.3, 0.3], "worst_rmse": 1.8,
                            "mean_rmse": 0.6},
        "cbe": {"m": [1.6, 1.6, 1.7, 1.6, 1.6], "rmse": [0.5, 0.6, 0.4, 0.5, 0.4], "worst_rmse": 0.6, "mean_rmse": 0.48}}}
    rows = {r[0]: r for r in report._lf(lf)}
    assert rows["the leader's loss is the leader-follower network's worst case"][3] is True
    assert rows["worst-case improvement of CBE over leader-follower"][2] == "3.0x"
    lf["controllers"]["leader-follower"]["rmse"] = [0.3, 1.8, 0.3, 0.3, 0.3]
    rows = {r[0]: r for r in report._lf(lf)}
    assert rows["the leader's loss is the leader-follower network's worst case"][3] is False


def test_the_syncgraph_cli_runs_an_experiment_and_refuses_an_unknown_one(tmp_path):
    r = CliRunner().invoke(cli, ["experiment", "sweep", "--out", str(tmp_path), "--port", EMU, "--trials", "1",
                                 "--quick", "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["experiment"] == "sweep"
    bad = CliRunner().invoke(cli, ["experiment", "nope", "--out", str(tmp_path)])
    assert bad.exit_code != 0 and "nope" in bad.output
    assert CliRunner().invoke(cli, ["reproduce", "--help"]).exit_code == 0


def test_emulator_urls_get_modules_and_seed_unless_given():
    u = common.emulator_url("emu://?plant=realistic", 7, 3)
    assert "modules=7" in u and "seed=3" in u and "plant=realistic" in u
    assert "modules=9" in common.emulator_url("emu://?modules=9", 7, 3)
