"""The coordinator-loss experiment at a small size on the real emulator: both modes lock, and
after the coordinator is killed only the distributed collective still moves."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from syncgraph.errors import EmulatorNotFound
from syncgraph.link.emu_binary import find_emulator

try:
    find_emulator()
except EmulatorNotFound as e:  # pragma: no cover - depends on the build
    pytest.skip(f"syncgraph-emu is not built ({e})", allow_module_level=True)

from syncgraph.cli.app import cli  # noqa: E402
from syncgraph.experiments import coordinator_loss, run_experiment  # noqa: E402
from syncgraph.experiments import MODULES  # noqa: E402


def test_only_the_distributed_collective_keeps_moving_without_its_coordinator(tmp_path):
    coordinator_loss.run("emu://", tmp_path, trials=1, settle_s=10.0, kill_s=3.0, hold_s=2.0, quiet=True)
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["experiment"] == "coordinator-loss"
    for mode in ("centralized", "distributed"):
        m = res["modes"][mode]
        assert set(m) >= {"r_before", "r_after", "seeds"}
        assert min(m["r_before"]) > 0.9
    assert res["modes"]["distributed"]["moving_after"] == [1.0]
    assert min(res["modes"]["distributed"]["r_after"]) > 0.9
    assert res["modes"]["centralized"]["moving_after"] == [0.0]
    assert res["modes"]["centralized"]["failsafe_after"] == [1.0]
    assert (tmp_path / "coordinator_loss.csv").exists()


def test_it_runs_by_name_and_from_the_command_line_but_not_in_reproduce(tmp_path):
    assert "coordinator-loss" not in MODULES
    with pytest.raises(KeyError, match="coordinator-loss"):
        run_experiment("no-such-experiment")
    r = CliRunner().invoke(cli, ["experiment", "coordinator-loss", "--help"])
    assert r.exit_code == 0, r.output


def test_push_chooses_the_mode(tmp_path):
    run = CliRunner()
    topo = tmp_path / "t.toml"
    assert run.invoke(cli, ["topology", "complete", "--modules", "3", "--k", "300", "-o", str(topo)]).exit_code == 0
    p = run.invoke(cli, ["push", str(topo), "--port", "emu://?modules=3", "--mode", "distributed", "--json"])
    assert p.exit_code == 0, p.output
    assert json.loads(p.output)["mode"] == "distributed"
    bad = run.invoke(cli, ["push", str(topo), "--port", "emu://?modules=3", "--mode", "sideways"])
    assert bad.exit_code != 0
