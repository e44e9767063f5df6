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
from syncgraph.calibrate import leg_frequencies
from syncgraph.errors import SyncgraphError
from syncgraph.experiments import (cbe, common, faults, frequencies, gait, lf_compare, phase, procedures, protocol,
                                   reproduce, sensitivity, sparse, sweep, verdicts)
from syncgraph.experiments.rig import Candidate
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
    url = EMU

    def __init__(self, url: str, modules: int, seed: int) -> None:
        opened = SessionRig.open(common.emulator_url(Recorder.url, modules, seed), modules)
        super().__init__(opened.dev, modules)
        self.plant = opened.plant
        Recorder.log.append(("open", seed))
        self._last: tuple = ()

    def push(self, topology):
        Recorder.log.append(("push", len(topology.edges), topology.tick_ms))
        self._last = (len(topology.edges), set(topology.bases))
        super().push(topology)

    def run(self, seconds):
        Recorder.log.append(("run", round(seconds, 3)))
        rec = super().run(seconds)
        if self._last == (0, {frequencies.CAL_CMP[0]}) and seconds == frequencies.CAL_MEASURE_S:
            Recorder.log.append(("calibration_hz", tuple(np.round(leg_frequencies(rec), 4))))
        return rec

    def deactivate(self, module):
        Recorder.log.append(("deactivate", module))
        super().deactivate(module)

    def reactivate(self, module):
        Recorder.log.append(("reactivate", module))
        super().reactivate(module)


common.register_rig_factory("rec", Recorder)

CAL_RUNS = [frequencies.CAL_SETTLE_S, frequencies.CAL_MEASURE_S] * len(frequencies.CAL_CMP)
"""Every trial with assigned frequencies starts by calibrating its own legs."""


def _load(d: Path) -> dict:
    return json.loads((d / "results.json").read_text())


def _runs() -> list[float]:
    return [e[1] for e in Recorder.log if e[0] == "run"]


def _check_protocol(res: dict, mod) -> None:
    """results.json carries every open parameter with its rule, the trial count and the plant."""
    assert set(res["protocol"]) == set(mod.PROTOCOL)
    for name, v in res["protocol"].items():
        assert set(v) == {"value", "reason", "source"} and v["source"] in ("paper", "physics", "default"), name
        assert v["reason"].strip(), name
    assert isinstance(res["trials"], int) and res["trials"] >= 1 and res["plant"] in ("ideal", "realistic")


def test_sweep_follows_the_paper_protocol(tmp_path):
    Recorder.log = []
    res = sweep.run("rec://", tmp_path, trials=1, params={"modules": "7", "k_step": 50, "hold_s": 2.0,
                                                          "steady_s": 1.0}, quiet=True, plots=False)
    # the trial calibrates its legs, then every k: a hold then 0.4 s at k = 0
    assert _runs() == CAL_RUNS + [2.0, 0.4] * 5
    pushes = [e[1] for e in Recorder.log if e[0] == "push"][len(frequencies.CAL_CMP):]
    assert pushes[0::2] == [0, 84, 84, 84, 84] and set(pushes[1::2]) == {0}  # 2 * 7 * 6 directed edges
    row = _load(tmp_path)["trials_rows"][0]
    assert set(row) == {"modules", "trial", "seed", "freq_std_hz", "k", "r_left", "r_right", "k_critical"}
    assert row["k"] == [0, 50, 100, 150, 200]
    # assigned frequencies: the uncoupled legs' spread is the drawn 0.2 Hz, not zero (the ideal legs are identical)
    assert 0.08 < row["freq_std_hz"] < 0.4
    assert res["device_seconds"] == pytest.approx(5 * 2.4 + sum(CAL_RUNS), rel=0.02)
    _check_protocol(res, sweep)
    assert res["protocol"]["hold_s"] == {"value": 2.0, "source": "paper",
                                         "reason": "set by hand (the rule gives 8.0: paper: the network ran for 8 s "
                                                   "at each nonzero k)"}


def test_sweep_rejects_a_steady_window_longer_than_the_hold(tmp_path):
    with pytest.raises(ValueError, match="steady window"):
        sweep.run(EMU, tmp_path, trials=1, params={"hold_s": 2.0, "steady_s": 3.0}, quiet=True)
    assert not (tmp_path / "results.json").exists()


def test_unknown_or_badly_typed_parameters_are_refused_before_any_trial(tmp_path):
    with pytest.raises(ValueError, match="unknown parameter.*nope"):
        phase.run(EMU, tmp_path, params={"nope": 1}, quiet=True)
    with pytest.raises(ValueError, match="g: 'x' is not a float"):
        phase.run(EMU, tmp_path, params={"g": "x"}, quiet=True)
    with pytest.raises(ValueError, match="learner_during_deactivation"):
        lf_compare.run(EMU, tmp_path, params={"learner_during_deactivation": "sometimes"}, quiet=True)
    assert not (tmp_path / "results.json").exists()


def test_phase_points_cover_every_n_in_range(tmp_path):
    res = phase.run(EMU, tmp_path, trials=2, params={"settle_s": 1.0, "measure_s": 1.5}, quiet=True, plots=False)
    pts = _load(tmp_path)["points"]
    assert [p["n_positive"] for p in pts] == list(range(7))
    for p in pts:
        assert set(p) == {"n_positive", "phase_diff_rad", "phase_diff_std_rad", "n"} and p["n"] == 2
        assert 0.0 <= p["phase_diff_rad"] <= np.pi
    _check_protocol(res, phase)
    assert res["protocol"]["g"]["value"] == res["protocol"]["k"]["value"]  # the stated rule g = k


def test_faults_scores_each_graph_on_a_fresh_emulator(tmp_path):
    Recorder.log = []
    res = faults.run("rec://", tmp_path, trials=2, params={"degrees": "5", "settle_s": 3.0, "interval_s": 1.5,
                                                           "sync_window_s": 1.0}, quiet=True, plots=False)
    graphs: list[list[int]] = []
    for e in Recorder.log:
        if e[0] == "open":
            graphs.append([])
        elif e[0] == "deactivate":
            graphs[-1].append(e[1])
    assert len(graphs) == 4  # two graphs, each with both weightings, each on its own emulator
    for order in graphs:
        assert len(set(order)) == len(order)  # never the same module twice within a graph
    _check_protocol(res, faults)
    for w in ("k/N", "k/d"):
        (entry,) = res["weightings"][w]
        assert entry["n_graphs"] == 2 == entry["n_excluded"] + entry["n_survivors"] + entry["n_failed"]
        assert entry["deactivations_to_failure"] == [o for o in entry["outcomes"] if isinstance(o, int)]
        assert all(1 <= c <= 6 for c in entry["deactivations_to_failure"])
    assert res["degrees"] == res["weightings"]["k/N"]
    assert {r[4] for r in res["rows"]} <= {"excluded", "failed", "survived"}


def test_trials_get_their_own_seed_and_their_own_legs(tmp_path):
    Recorder.log = []
    Recorder.url = "emu://?plant=realistic&radio=ideal"
    try:
        sparse.run("rec://", tmp_path, trials=3, params={"degrees": "3", "settle_s": 0.5, "measure_s": 1.0},
                   quiet=True, plots=False)
    finally:
        Recorder.url = EMU
    seeds = [e[1] for e in Recorder.log if e[0] == "open"]
    legs = [e[1] for e in Recorder.log if e[0] == "calibration_hz"]
    assert len(seeds) == 3 and len(set(seeds)) == 3
    # the same comparator on every leg, yet each trial's legs run at their own frequencies: a new plant draw
    assert len(legs) == 3 and len(set(legs)) == 3
    assert all(np.std(f) > 0.05 for f in legs)


def test_calibrated_bases_run_each_leg_at_its_drawn_frequency():
    rig = common.open_rig("emu://?plant=realistic&radio=ideal", 3, 11)
    try:
        a = frequencies.assign(rig, 3, "assigned", 2.0, 0.2, 5)
        rig.push(procedures.topology(3, a.bases, []))
        rig.run(1.0)
        got = leg_frequencies(rig.run(6.0))
    finally:
        rig.close()
    np.testing.assert_allclose(got, a.target_hz, atol=0.03)
    assert a.target_hz == pytest.approx(list(frequencies.draw(6, 2.0, 0.2, 5)))
    with pytest.raises(ValueError, match="did not speed up"):
        frequencies.bases_through_lines(np.array([2.0, 2.0]), {800: np.array([1.0, 1.2]), 1200: np.array([2.0, 1.2])})


def test_quick_keeps_the_protocol_and_only_runs_fewer_trials(tmp_path):
    small = {"settle_s": 1.0, "measure_s": 1.0}
    logs, results = {}, {}
    for quick in (False, True):
        Recorder.log = []
        results[quick] = gait.run("rec://", tmp_path / str(quick), quick=quick, params=small, quiet=True, plots=False)
        logs[quick] = _runs()
    assert results[False]["protocol"] == results[True]["protocol"]
    assert results[True]["trials"] < results[False]["trials"] == gait.TRIALS.full
    per_trial = len(logs[True]) // results[True]["trials"]
    assert logs[False] == logs[True][:per_trial] * results[False]["trials"]  # the same windows, more trials
    # the sweep in quick mode: the same hold, reset and steady windows, fewer k points
    for quick in (False, True):
        Recorder.log = []
        results[quick] = sweep.run("rec://", tmp_path / f"s{quick}", trials=1, quick=quick,
                                   params={"modules": "7"}, quiet=True, plots=False)
        logs[quick] = _runs()
    assert results[False]["protocol"] == results[True]["protocol"]
    assert set(logs[False]) == set(logs[True]) and len(logs[True]) < len(logs[False])


def test_sparse_and_gait_results_shapes(tmp_path):
    res = sparse.run(EMU, tmp_path / "s", trials=2, params={"degrees": "3+7", "settle_s": 1.0, "measure_s": 2.0},
                     quiet=True, plots=False)
    deg = _load(tmp_path / "s")["degrees"]
    assert [e["d"] for e in deg] == [3, 7] and all(len(e["r_steady"]) == 2 for e in deg)
    _check_protocol(res, sparse)
    res = gait.run(EMU, tmp_path / "g", trials=1, params={"settle_s": 1.0, "measure_s": 2.0}, quiet=True)
    modes = _load(tmp_path / "g")["modes"]
    assert set(modes) == {"in-phase", "out-of-phase"}
    for v in modes.values():
        assert {"phase_diff_rad", "stance_overlap"} <= set(v)
    assert (tmp_path / "g" / "fig3_in-phase.png").stat().st_size > 1000
    _check_protocol(res, gait)


def test_cbe_candidate_sets_are_the_papers():
    rng = np.random.default_rng(0)
    anti = cbe.candidates(5, np.pi, rng)
    inph = cbe.candidates(5, 0.0, rng)
    assert sum(c.sign < 0 for c in anti) == 25 and sum(c.sign > 0 for c in anti) == 15
    assert sum(c.sign > 0 for c in inph) == 25 and sum(c.sign < 0 for c in inph) == 15
    assert len({(c.left, c.right, c.sign) for c in anti}) == 40
    with pytest.raises(ValueError, match="pairs"):
        cbe.candidates(3, np.pi, rng)


def test_learned_links_are_rebuilt_from_the_decisions():
    cands = [Candidate(0, 1, -1), Candidate(1, 2, 1), Candidate(2, 2, -1)]
    ev = [{"action": "try_link", "candidate": 0, "positive": 0, "negative": 1},
          {"action": "keep", "candidate": 0, "positive": 0, "negative": 1},
          {"action": "try_link", "candidate": 1, "positive": 1, "negative": 1},
          {"action": "remove", "candidate": 1, "positive": 0, "negative": 1},
          {"action": "try_link", "candidate": 2, "positive": 0, "negative": 2},
          {"action": "keep", "candidate": 2, "positive": 0, "negative": 2},
          {"action": "lock", "candidate": 255, "positive": 0, "negative": 2}]
    assert cbe.learned_links(ev, cands) == [cands[0], cands[2]]
    with pytest.raises(SyncgraphError, match="differ"):
        cbe.learned_links(ev[:-1] + [{**ev[-1], "negative": 3}], cands)


def test_cbe_trials_each_learn_both_targets(tmp_path):
    res = cbe.run(EMU, tmp_path, trials=2, params={"timeout_s": 20.0, "hold_s": 1.0}, quiet=True)
    eps = _load(tmp_path)["episodes"]
    assert [e["target_rad"] for e in eps] == pytest.approx([np.pi, 0.0, np.pi, 0.0])
    assert eps[0]["seed"] != eps[2]["seed"]
    _check_protocol(res, cbe)
    assert res["protocol"]["weight"]["value"] == pytest.approx(res["protocol"]["k"]["value"] / 5)


def test_lf_compare_freezes_one_learned_network_and_deactivates_each_robot_in_turn(tmp_path):
    Recorder.log = []
    res = lf_compare.run("rec://", tmp_path, trials=2,
                         params={"down_s": 2.0, "up_s": 1.0, "settle_s": 1.0, "baseline_s": 2.0,
                                 "learn_timeout_s": 10.0, "verify_s": 0.0}, quiet=True, plots=False)
    seq = [e for e in Recorder.log if e[0] in ("deactivate", "reactivate")]
    want = [(op, m) for m in range(5) for op in ("deactivate", "reactivate")]
    assert seq == want * 4  # two trials, leader-follower then CBE in each
    opens = [e[1] for e in Recorder.log if e[0] == "open"]
    # one learning start, then per trial one emulator per controller with the trial's own seed
    assert len(opens) == 5 and opens[1] == opens[2] and opens[3] == opens[4] and opens[1] != opens[3]
    assert len(res["learned"]) == 1 and res["trial_seeds"] == [opens[1], opens[3]]
    _check_protocol(res, lf_compare)
    assert res["protocol"]["learner_during_deactivation"]["value"] == "frozen"
    ctrl = _load(tmp_path)["controllers"]
    for c in ("leader-follower", "cbe"):
        assert set(ctrl[c]) == {"m", "rmse", "worst_rmse", "mean_rmse"}
        assert len(ctrl[c]["m"]) == 5 and ctrl[c]["worst_rmse"] == pytest.approx(max(ctrl[c]["rmse"]))
        assert len(res["details"][c]["rmse_per_trial"]) == 2
    assert set(res["comparison"]) == {"worst", "mean"}


def test_lf_compare_relearning_keeps_the_learner_searching_while_a_robot_is_out(tmp_path):
    small = {"down_s": 4.0, "up_s": 1.0, "settle_s": 1.0, "baseline_s": 2.0, "learn_timeout_s": 10.0,
             "verify_s": 0.0, "network": "per-trial"}
    frozen = lf_compare.run(EMU, tmp_path / "f", trials=1, params=small, quiet=True, plots=False)
    relearn = lf_compare.run(EMU, tmp_path / "r", trials=1, params={**small, "learner_during_deactivation": "relearning"},
                             quiet=True, plots=False)
    assert frozen["details"]["cbe"]["learner_decisions_while_out"] == 0
    # the learner stops at a lock; relearning starts it again, so it goes on deciding after one
    assert relearn["details"]["cbe"]["learner_decisions_while_out"] > 0
    assert relearn["details"]["cbe"]["learner_decisions_after_a_lock"] > 0


def test_lf_compare_learned_pairs_with_both_signs_cancel_in_the_table():
    p = {"modules": 5, "k": 200.0, "cbe_weight": 40.0}
    edges = lf_compare.cbe_edges(p, [(0, 1, -1), (0, 1, 1), (2, 3, -1)])
    inter = [e for e in edges if e.src % 2 != e.dst % 2]
    assert sorted((e.src, e.dst, e.weight) for e in inter) == [(4, 7, -40.0), (7, 4, -40.0)]


def test_reproduce_merges_shards_like_one_run():
    parts = [{"experiment": "faults", "headline_weighting": "k/N", "max_deactivations": 6,
              "weightings": {"k/N": [{"d": 5, "outcomes": [3, "survived"]}]}, "traces": {"d5": 1},
              "rows": [("k/N", 5, 0)], "device_seconds": 2.0},
             {"experiment": "faults", "headline_weighting": "k/N", "max_deactivations": 6,
              "weightings": {"k/N": [{"d": 3, "outcomes": [2, 1, "excluded"]}]}, "traces": {"d3": 2},
              "rows": [("k/N", 3, 0)], "device_seconds": 3.0}]
    m = reproduce.merge("faults", parts)
    assert [e["d"] for e in m["degrees"]] == [3, 5]
    assert m["traces"] == {"d5": 1, "d3": 2} and m["device_seconds"] == 5.0
    assert m["rows"] == [("k/N", 3, 0), ("k/N", 5, 0)]
    assert m["trend"]["k/N"]["n"] == 4  # the excluded graph is left out of the rank test


def test_reproduce_plans_both_plants_and_the_scans(tmp_path):
    tasks = reproduce.plan(tmp_path, quick=True, only=["phase"])
    groups = {t.group for t in tasks}
    assert {("phase", "realistic"), ("phase", "ideal")} <= groups
    scans = sorted(g[3] for g in groups if len(g) == 4)
    assert scans == [100.0, 450.0]  # --quick: the ends of the g range only
    full = {t.group for t in reproduce.plan(tmp_path, quick=False, only=["phase"])}
    assert sorted(g[3] for g in full if len(g) == 4) == [100.0, 300.0, 450.0]  # g = 200 is the main run itself
    ideal = next(t for t in tasks if t.group == ("phase", "ideal"))
    assert "plant=ideal" in ideal.url and "encoder=abs12" in ideal.url
    dz = sensitivity.dead_zone_url(common.DEFAULT_URL, 0.25)
    assert "plant=ideal" in dz and "ideal-hz=8" in dz


def test_sensitivity_entry_says_where_the_conclusion_flips():
    class Mod:
        PROTOCOL = {"g": protocol.Choice(200.0, "rule", "default")}

        @staticmethod
        def headline(r):
            return "metric", r["x"]

        @staticmethod
        def holds(r):
            return r["x"] > 1

    e = sensitivity.entry(Mod, "g", [100.0, 200.0, 400.0], [{"x": 0.5, "trials": 3}, {"x": 2, "trials": 3},
                                                             {"x": 3, "trials": 3}])
    assert e["conclusion_holds"] == [False, True, True] and e["results"] == [0.5, 2, 3]
    assert e["summary"] == "holds at the rule's value 200.0; holds for g = 200.0, 400.0, flips for 100.0"
    assert set(e) >= {"parameter", "values", "metric", "results", "conclusion_holds"}


def test_verdicts_use_the_papers_error_bars_and_say_why():
    row = verdicts.overlap_row("x", 1.88, 0.13, [1.0, 1.1, 1.05])
    assert row.ok is False and "below the paper's 1.88" in row.why
    assert verdicts.overlap_row("x", 1.88, 0.13, [1.7, 1.9, 2.0]).ok is True
    t = verdicts.trend_row("t", 0.3, 0.2, 10, +1, "up")
    assert t.ok is False and "not significant" in t.why
    assert verdicts.trend_row("t", -0.8, 0.001, 10, +1, "up").why.startswith("rho = -0.80 has the opposite sign")
    # the ends of Fig. 2B: the trials' 95 % interval must reach within 0.5 rad of pi (n = 0) or 0 (n = 6)
    assert phase.end_test([3.0, 3.1, 2.9], in_phase=False)[0] is True
    assert phase.end_test([2.0, 2.1, 2.05], in_phase=False)[0] is False
    assert phase.end_test([0.1, 0.2], in_phase=True)[0] is True
    # Fig. 5C: net links at lock on the target's side of 0
    assert cbe.net_sign_test([-3, -4, -2], np.pi)[0] is True
    assert cbe.net_sign_test([-3, 2, 1], np.pi)[0] is False
    assert cbe.net_sign_test([3, 4, 2], 0.0)[0] is True


def test_report_rows_follow_the_numbers():
    def lf(rmse_lf):
        per = {"leader-follower": [rmse_lf, [x + 0.05 for x in rmse_lf]],
               "cbe": [[0.5, 0.6, 0.4, 0.5, 0.4], [0.55, 0.65, 0.45, 0.5, 0.4]]}
        ctrl = {c: {"m": [1.6] * 5, "rmse": list(np.mean(v, 0)), "worst_rmse": float(np.max(np.mean(v, 0))),
                    "mean_rmse": float(np.mean(v))} for c, v in per.items()}
        ctrl["leader-follower"]["m"] = [0.5, 1.9, 1.9, 1.9, 1.9]
        det = {c: {"rmse_per_trial": v, "worst_robot": int(np.argmax(np.mean(v, 0))) + 1} for c, v in per.items()}
        return {"controllers": ctrl, "details": det, "comparison": lf_compare.paired(det)}

    rows = {r.claim: r for r in verdicts._lf(lf([1.8, 0.3, 0.3, 0.3, 0.3]))}
    assert rows["the leader's loss is the leader-follower network's worst case"].ok is True
    assert rows["CBE's worst-case error is lower than leader-follower's"].ok is True
    rows = {r.claim: r for r in verdicts._lf(lf([0.3, 1.8, 0.3, 0.3, 0.3]))}
    assert rows["the leader's loss is the leader-follower network's worst case"].ok is False


def test_the_syncgraph_cli_runs_an_experiment_and_refuses_an_unknown_one(tmp_path):
    r = CliRunner().invoke(cli, ["experiment", "phase", "--out", str(tmp_path), "--port", EMU, "--trials", "1",
                                 "--set", "settle_s=1", "--set", "measure_s=1", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["experiment"] == "phase" and out["protocol"]["settle_s"]["value"] == 1.0
    bad = CliRunner().invoke(cli, ["experiment", "nope", "--out", str(tmp_path)])
    assert bad.exit_code != 0 and "nope" in bad.output
    bad = CliRunner().invoke(cli, ["experiment", "phase", "--out", str(tmp_path), "--set", "nope=1"])
    assert bad.exit_code != 0 and "unknown parameter" in bad.output
    assert CliRunner().invoke(cli, ["reproduce", "--help"]).exit_code == 0


def test_the_cli_varies_a_parameter_and_writes_the_sensitivity_table(tmp_path):
    r = CliRunner().invoke(cli, ["experiment", "phase", "--out", str(tmp_path), "--port", EMU, "--trials", "1",
                                 "--set", "settle_s=1", "--set", "measure_s=1", "--vary", "g=100,450", "--json"])
    assert r.exit_code == 0, r.output
    e = json.loads((tmp_path / "sensitivity.json").read_text())
    assert e["parameter"] == "g" and e["values"] == [100.0, 450.0] and len(e["conclusion_holds"]) == 2
    assert _load(tmp_path / "g=450.0")["protocol"]["g"]["value"] == 450.0


def test_emulator_urls_get_modules_and_seed_unless_given():
    u = common.emulator_url("emu://?plant=realistic", 7, 3)
    assert "modules=7" in u and "seed=3" in u and "plant=realistic" in u
    assert "modules=9" in common.emulator_url("emu://?modules=9", 7, 3)
    assert common.plant_of("emu://?plant=ideal") == "ideal" and common.plant_of("emu://?seed=1") == "realistic"
