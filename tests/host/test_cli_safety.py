"""The CLI leaves files and ports as it found them when it cannot do what was asked, and reports
every failure the same way: one line on stderr, the documented exit status, and under --json a
JSON object on stdout."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import serial
from click.testing import CliRunner

import syncgraph.cli.experiment_cmds as experiment_cmds
import syncgraph.session.device as device
from emulator_marks import emulator_url, needs_emulator
from fake_device import FakeDevice
from syncgraph.cli import main
from syncgraph.cli.app import cli
from syncgraph.errors import PortBusyError, SyncgraphError
from syncgraph.link import open_link


def run(*args: str):  # noqa: ANN201
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


@pytest.fixture
def fake(monkeypatch) -> FakeDevice:
    """Every device command talks to one fake device (no table until something is pushed)."""
    f = FakeDevice()

    def _open(url, **kw):  # noqa: ANN001, ANN003, ANN202
        f.is_open = True
        return f

    monkeypatch.setattr(device, "open_link", _open)
    return f


def _topology(tmp_path: Path, modules: int = 2) -> Path:
    topo = tmp_path / "t.toml"
    assert run("topology", "complete", "--modules", str(modules), "-o", str(topo)).exit_code == 0
    return topo


# ------------------------------------------------------------ record never overwrites
def test_record_refuses_to_overwrite_an_earlier_run(tmp_path: Path, fake: FakeDevice) -> None:
    topo = _topology(tmp_path)
    run_name = tmp_path / "run1"
    first = run("record", "--port", "fake://", "--topology", str(topo), "--seconds", "1", "--out", str(run_name))
    assert first.exit_code == 0, first.output
    before = {ext: (tmp_path / f"run1.{ext}").read_bytes() for ext in ("sglog", "csv", "json")}
    again = run("record", "--port", "fake://", "--topology", str(topo), "--seconds", "2", "--out", str(run_name))
    assert again.exit_code == 1
    assert "run already exists" in again.output and "run1.csv" in again.output and "--force" in again.output
    assert {ext: (tmp_path / f"run1.{ext}").read_bytes() for ext in before} == before


def test_record_refuses_when_only_one_file_of_the_run_exists(tmp_path: Path, fake: FakeDevice) -> None:
    topo = _topology(tmp_path)
    (tmp_path / "run2.json").write_text("{}")
    r = run("record", "--port", "fake://", "--topology", str(topo), "--seconds", "1", "--out", str(tmp_path / "run2"))
    assert r.exit_code == 1 and "run2.json" in r.output
    assert not (tmp_path / "run2.csv").exists() and (tmp_path / "run2.json").read_text() == "{}"


def test_record_force_replaces_the_run(tmp_path: Path, fake: FakeDevice) -> None:
    topo = _topology(tmp_path)
    name = str(tmp_path / "run3")
    assert run("record", "--port", "fake://", "--topology", str(topo), "--seconds", "1", "--out", name).exit_code == 0
    short = json.loads((tmp_path / "run3.json").read_text())["samples"]
    r = run("record", "--port", "fake://", "--topology", str(topo), "--seconds", "3", "--out", name, "--force")
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "run3.json").read_text())["samples"] > short


# ------------------------------------------------------------ record needs a table
def test_record_refuses_a_device_without_a_table_and_writes_nothing(tmp_path: Path, fake: FakeDevice) -> None:
    r = run("record", "--port", "fake://", "--seconds", "1", "--out", str(tmp_path / "empty"))
    assert r.exit_code == 1
    assert "has no table" in r.output and "syncgraph push FILE" in r.output and "--topology FILE" in r.output
    assert list(tmp_path.iterdir()) == []
    assert not any(type(m).__name__ == "RunControl" for m in fake.requests)  # never started


def test_record_after_a_push_uses_the_devices_table(tmp_path: Path, fake: FakeDevice) -> None:
    topo = _topology(tmp_path)
    assert run("push", str(topo), "--port", "fake://").exit_code == 0
    r = run("record", "--port", "fake://", "--seconds", "1", "--out", str(tmp_path / "pushed"), "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["samples"] > 0


# ------------------------------------------------------------ --json on failure, exit statuses
def test_json_failure_is_an_object_on_stdout(tmp_path: Path) -> None:
    r = run("push", str(tmp_path / "missing.toml"), "--json")
    assert r.exit_code == 1
    doc = json.loads(r.stdout)
    assert doc["kind"] == "TopologyError" and "missing.toml" in doc["error"] and "cannot read file" in doc["error"]
    assert "Error:" in r.stderr and "Error:" not in r.stdout


def test_json_usage_error_is_an_object_with_exit_2() -> None:
    r = run("topology", "complete", "--modulez", "3", "-o", "x.toml", "--json")
    assert r.exit_code == 2
    doc = json.loads(r.stdout)
    assert doc["kind"] == "UsageError" and "--modulez" in doc["error"]


def test_without_json_a_failure_prints_nothing_on_stdout(tmp_path: Path) -> None:
    r = run("push", str(tmp_path / "missing.toml"))
    assert r.exit_code == 1 and r.stdout == "" and "cannot read file" in r.stderr


def test_a_json_value_after_double_dash_is_not_the_flag(tmp_path: Path) -> None:
    r = run("push", "--", str(tmp_path / "--json"))
    assert r.exit_code == 1 and r.stdout == ""


def test_ctrl_c_exits_130_and_json_says_interrupted(tmp_path: Path, fake: FakeDevice, monkeypatch) -> None:
    topo = _topology(tmp_path)

    def interrupted(self, *a: Any, **k: Any) -> None:  # noqa: ANN001
        raise KeyboardInterrupt

    monkeypatch.setattr(device.Device, "push", interrupted)
    r = run("push", str(topo), "--port", "fake://", "--json")
    assert r.exit_code == 130
    assert json.loads(r.stdout) == {"error": "interrupted", "kind": "Interrupted"}


def test_ctrl_c_during_record_saves_the_run_and_exits_130(tmp_path: Path, fake: FakeDevice, monkeypatch) -> None:
    topo = _topology(tmp_path)
    step = fake._tick

    def tick_then_interrupt() -> None:  # Ctrl-C arrives while the host waits on the device, 30 ticks in
        if fake.tick >= 30:
            raise KeyboardInterrupt
        step()

    monkeypatch.setattr(fake, "_tick", tick_then_interrupt)
    r = run("record", "--port", "fake://", "--topology", str(topo), "--seconds", "5", "--out", str(tmp_path / "cut"),
            "--json")
    assert r.exit_code == 130
    doc = json.loads(r.stdout)
    meta = json.loads((tmp_path / "cut.json").read_text())
    assert doc["kind"] == "Interrupted" and f"saved {meta['samples']} ticks" in doc["error"]
    assert meta["status"] == "interrupted" and 0 < meta["samples"] <= 30


def test_a_bug_still_prints_json_and_its_traceback(tmp_path: Path, monkeypatch) -> None:
    import syncgraph.cli.topology_cmds as topology_cmds

    def broken(*a: Any, **k: Any) -> None:
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(topology_cmds, "build_family", broken)
    r = CliRunner().invoke(cli, ["topology", "complete", "-o", str(tmp_path / "x.toml"), "--json"])
    assert isinstance(r.exception, ZeroDivisionError)  # not swallowed: the traceback is for the bug report
    assert json.loads(r.stdout) == {"error": "internal error: division by zero", "kind": "InternalError"}


def test_main_returns_the_documented_statuses(tmp_path: Path, capsys) -> None:
    assert main(["topology", "complete", "--modules", "2", "-o", str(tmp_path / "c.toml")]) == 0
    assert main(["push", str(tmp_path / "missing.toml")]) == 1
    assert main(["topology", "complete", "--no-such-option"]) == 2
    capsys.readouterr()


def test_exit_statuses_are_in_help() -> None:
    for args in (["--help"], ["record", "--help"], ["topology", "regular", "--help"], ["reproduce", "--help"]):
        text = " ".join(run(*args).stdout.split())
        assert "0 ok" in text and "1 failure" in text and "2 usage" in text and "130 interrupted" in text, args


# ------------------------------------------------------------ reproduce --json
def test_reproduce_json_prints_the_summary(tmp_path: Path, monkeypatch) -> None:
    seen: dict[str, Any] = {}

    def fake_reproduce(out: Path, **kw: Any) -> dict[str, Any]:
        seen.update(kw)
        return {"report_md": out / "report.md", "report_html": out / "report.html", "wall_s": 1.5,
                "device_s": 40.0, "experiments": ["sweep"], "cpu_s": {"sweep": 1.2}}

    monkeypatch.setattr(experiment_cmds, "reproduce", fake_reproduce)
    r = run("reproduce", "--out", str(tmp_path), "--only", "sweep", "--quick", "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["report_md"] == str(tmp_path / "report.md") and doc["experiments"] == ["sweep"]
    assert seen["progress"] is False and seen["only"] == ["sweep"]  # no bar drawn over the JSON


def test_reproduce_json_failure(tmp_path: Path, monkeypatch) -> None:
    def failing(out: Path, **kw: Any) -> dict[str, Any]:
        raise SyncgraphError("emulator not found")

    monkeypatch.setattr(experiment_cmds, "reproduce", failing)
    r = run("reproduce", "--out", str(tmp_path), "--json")
    assert r.exit_code == 1
    assert json.loads(r.stdout) == {"error": "reproduce: emulator not found", "kind": "SyncgraphError"}


# ------------------------------------------------------------ exclusive serial ports
@pytest.fixture
def pty_path():  # noqa: ANN201
    """A pseudo-terminal: a real serial device path pyserial can lock."""
    master, slave = os.openpty()
    yield os.ttyname(slave)
    os.close(master)
    os.close(slave)


def test_a_serial_port_is_opened_exclusively(pty_path: str) -> None:
    first = open_link(pty_path)
    try:
        with pytest.raises(PortBusyError, match=f"port busy: {pty_path} is used by another program"):
            open_link(pty_path)
    finally:
        first.close()
    open_link(pty_path).close()  # free again once the first one is closed


def test_a_port_held_by_another_program_is_busy_in_the_cli(pty_path: str) -> None:
    other = serial.Serial(pty_path, exclusive=True)  # what another pyserial program (a monitor) holds
    try:
        r = run("info", "--port", pty_path, "--json")
    finally:
        other.close()
    assert r.exit_code == 1
    assert json.loads(r.stdout) == {"error": f"port busy: {pty_path} is used by another program",
                                    "kind": "PortBusyError"}


@needs_emulator
def test_record_on_a_fresh_emulator_says_how_to_push_a_table(tmp_path: Path) -> None:
    r = run("record", "--port", emulator_url(2), "--seconds", "1", "--out", str(tmp_path / "none"), "--json")
    assert r.exit_code == 1
    doc = json.loads(r.stdout)
    assert doc["kind"] == "SyncgraphError" and "has no table" in doc["error"] and "syncgraph push FILE" in doc["error"]
    assert list(tmp_path.iterdir()) == []


def test_a_real_sigint_exits_130_with_json(tmp_path: Path) -> None:
    # A peer that accepts and never answers keeps `info` in its handshake until the signal arrives.
    with socket.create_server(("127.0.0.1", 0)) as server:
        server.settimeout(20.0)
        port = server.getsockname()[1]
        proc = subprocess.Popen([sys.executable, "-m", "syncgraph", "info", "--port", f"socket://127.0.0.1:{port}",
                                 "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            conn, _ = server.accept()
            with conn:
                proc.send_signal(signal.SIGINT)
                stdout, stderr = proc.communicate(timeout=20.0)
        finally:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert json.loads(stdout) == {"error": "interrupted", "kind": "Interrupted"}
    assert "Traceback" not in stderr
