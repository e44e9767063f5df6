"""CLI exit codes and outputs with click's CliRunner: device commands on the emulator, or on the
fake where a device must vanish mid-run or a request must be inspected as it was sent."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

import syncgraph.session.device as device
from emulator_marks import emulator_url, needs_emulator
from fake_device import FakeDevice
from syncgraph.cli import main
from syncgraph.cli.app import cli
from syncgraph.link import ports
from syncgraph.proto import generated as g
from syncgraph.recording.replay import replay


def run(*args: str):  # noqa: ANN201
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_help_everywhere() -> None:
    top = run("--help")
    assert top.exit_code == 0
    for cmd in ("info", "push", "record", "estop", "arm", "rearm-policy", "deactivate", "reactivate", "calibrate",
                "flash", "ports",
                "topology", "replay", "plot", "demo"):
        assert cmd in top.output
        assert run(cmd, "--help").exit_code == 0, cmd
    for sub in ("complete", "regular", "phase", "leader-follower", "expand", "show", "export", "import"):
        assert run("topology", sub, "--help").exit_code == 0, sub


def test_topology_family_expand_and_show(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    r = run("topology", "phase", "--modules", "5", "--k", "120", "--g", "50", "--total", "4", "--positive", "1",
            "-o", str(f), "--json")
    assert r.exit_code == 0 and json.loads(r.output)["edges"] == 2 * 5 * 4 + 8
    expanded = run("topology", "expand", str(f))
    assert expanded.exit_code == 0 and expanded.output.startswith("modules = 5")
    show = run("topology", "show", str(f), "--json")
    d = json.loads(show.output)
    assert d["inter_positive"] == 2 and d["inter_negative"] == 6
    assert d["subgraphs"]["left"]["node_connectivity"] == 4 and d["subgraphs"]["left"]["connected"]
    assert len(d["node_list"]) == 10
    text = run("topology", "show", str(f))
    assert "node connectivity 4" in text.output


def test_topology_export_import(tmp_path: Path) -> None:
    f = tmp_path / "r.toml"
    assert run("topology", "regular", "--modules", "6", "--d", "3", "-o", str(f)).exit_code == 0
    assert run("topology", "export", str(f), "--graphml", str(tmp_path / "r.graphml")).exit_code == 0
    assert run("topology", "import", str(tmp_path / "r.graphml"), "-o", str(tmp_path / "back.toml")).exit_code == 0
    a = json.loads(run("topology", "show", str(f), "--json").output)
    b = json.loads(run("topology", "show", str(tmp_path / "back.toml"), "--json").output)
    assert sorted(map(str, a["edge_list"])) == sorted(map(str, b["edge_list"]))


def test_bad_family_option_is_a_one_line_error(tmp_path: Path) -> None:
    r = run("topology", "regular", "--modules", "7", "--d", "3", "-o", str(tmp_path / "x.toml"))
    assert r.exit_code == 1 and "modules*d must be even" in r.output and len(r.output.strip().splitlines()) == 1


@needs_emulator
def test_info_push_record_replay_plot(tmp_path: Path) -> None:
    url = emulator_url(3)
    info = run("info", "--port", url, "--json")
    assert info.exit_code == 0 and json.loads(info.output)["role"] == "emulator"
    topo = tmp_path / "t.toml"
    run("topology", "complete", "--modules", "3", "--k", "300", "--tick-ms", "50", "-o", str(topo))
    p = run("push", str(topo), "--port", url, "--json")
    assert p.exit_code == 0 and json.loads(p.output)["table_hash"].startswith("0x")
    out = tmp_path / "runs" / "r1"
    rec = run("record", "--port", url, "--topology", str(topo), "--seconds", "2", "--out", str(out), "--json")
    assert rec.exit_code == 0, rec.output
    res = json.loads(rec.output)
    assert res["samples"] >= 40  # 2 s at 50 ms, plus the tick the push waited for
    for ext in ("sglog", "csv", "json"):
        assert Path(res["files"][ext]).is_file()
    rp = run("replay", str(out), "--json")
    assert rp.exit_code == 0 and json.loads(rp.output)["samples"] == res["samples"]
    pl = run("plot", str(out))
    assert pl.exit_code == 0 and (tmp_path / "runs" / "r1.png").is_file()


def test_record_saves_what_arrived_when_the_device_vanishes(tmp_path: Path, monkeypatch) -> None:
    # The port vanishing at a chosen tick is what the fake is for.
    def _open(url, **kw):  # noqa: ANN001, ANN202
        f = FakeDevice()
        f.vanish_after_ticks = 25
        return f

    monkeypatch.setattr(device, "open_link", _open)
    topo = tmp_path / "t.toml"
    run("topology", "complete", "--modules", "2", "-o", str(topo))
    r = run("record", "--port", "fake://", "--topology", str(topo), "--seconds", "10", "--out", str(tmp_path / "lost"))
    meta = json.loads((tmp_path / "lost.json").read_text())
    assert r.exit_code == 1 and "device lost" in r.output and f"saved {meta['samples']} ticks" in r.output
    assert meta["status"] == "device lost" and 0 < meta["samples"] < 10 / 0.075
    assert len((tmp_path / "lost.csv").read_text().splitlines()) == meta["samples"] + 1
    _, back, _ = replay(tmp_path / "lost.sglog")
    assert len(back) == meta["samples"]


@needs_emulator
def test_estop_arm_deactivate() -> None:
    url = emulator_url(2)
    assert run("estop", "--port", url).exit_code == 0
    assert run("arm", "--port", url, "--json").exit_code == 0
    r = run("deactivate", "3", "--port", url)  # a fresh emulator has no table: the device refuses
    assert r.exit_code == 1 and "bad_module" in r.output


@needs_emulator
def test_rearm_policy_is_taken_and_a_bad_one_refused_by_name() -> None:
    url = emulator_url(2)
    r = run("rearm-policy", "500", "--port", url, "--json")
    assert r.exit_code == 0 and json.loads(r.output)["max_failsafe_ms"] == 500
    r = run("rearm-policy", "0", "--port", url)
    assert r.exit_code == 0 and "only after `syncgraph arm`" in r.output
    r = run("rearm-policy", str(g.REARM_MAX_FAILSAFE_MS + 1), "--port", url)
    assert r.exit_code == 2 and "MS" in r.output
    help_text = run("rearm-policy", "--help").output
    assert "jammer" in help_text and "never cleared automatically" in help_text


def test_missing_port_is_a_clear_error(monkeypatch) -> None:
    monkeypatch.setattr(ports.list_ports, "comports", lambda: [])
    monkeypatch.delenv("SYNCGRAPH_PORT", raising=False)
    r = run("info")
    assert r.exit_code == 1 and "no ESP32 serial device found" in r.output


def test_main_returns_exit_codes(tmp_path: Path, capsys) -> None:
    assert main(["topology", "complete", "--modules", "2", "-o", str(tmp_path / "c.toml")]) == 0
    assert main(["push", str(tmp_path / "missing.toml")]) == 1
    assert "cannot read file" in capsys.readouterr().err
    assert main(["no-such-command"]) == 2


def test_info_stats_shows_the_radio_drivers_counters() -> None:
    r = run("info", "--port", "emu://?modules=2&seed=1", "--stats", "--json")
    assert r.exit_code == 0, r.output
    stats = json.loads(r.output)["stats"]
    for name in ("radio_rx_overflow", "radio_rx_oversize", "radio_tx_dropped", "radio_tx_failed",
                 "radio_tx_timeouts", "law_compare_max_diff"):
        assert name in stats and stats[name] == 0, name
    text = run("info", "--port", "emu://?modules=2&seed=1", "--stats").output
    assert any(line.split() == ["radio_rx_overflow", "0"] for line in text.splitlines())


def test_every_command_module_is_listed_once_and_loads_lazily() -> None:
    import importlib
    import subprocess
    import sys

    from syncgraph.cli.app import COMMAND_MODULES

    defined = {}
    for module in set(COMMAND_MODULES.values()):
        mod = importlib.import_module(f"syncgraph.cli.{module}")
        for c in getattr(mod, "COMMANDS", [getattr(mod, "topology", None)]):
            defined[c.name] = module
    assert defined == COMMAND_MODULES
    # A device command does not drag in the experiment machinery (scipy, matplotlib).
    code = ("import sys; from syncgraph.cli.app import load_command; load_command('record'); "
            "print(sorted(m for m in ('scipy', 'matplotlib', 'syncgraph.experiments') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
