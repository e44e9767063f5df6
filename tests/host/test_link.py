"""Transports: port auto-selection, the emu:// URL handler and emulator discovery."""

from __future__ import annotations

import os
import stat
from pathlib import Path
from types import SimpleNamespace

import pytest
import serial

import syncgraph  # noqa: F401  (registers emu://)
from syncgraph.errors import EmulatorNotFound, LinkError, PortSelectionError
from syncgraph.link import ports
from syncgraph.link.protocol_emu import emulator_command


def fake_port(device: str, vid: int | None, pid: int | None, desc: str = "USB Serial") -> SimpleNamespace:
    return SimpleNamespace(device=device, vid=vid, pid=pid, description=desc, serial_number="X1")


@pytest.fixture
def comports(monkeypatch):  # noqa: ANN201
    listing: list = []
    monkeypatch.setattr(ports.list_ports, "comports", lambda: list(listing))
    return listing


def test_single_known_device_is_chosen(comports: list) -> None:
    comports += [fake_port("/dev/ttyS0", None, None, "n/a"), fake_port("/dev/ttyUSB3", 0x10C4, 0xEA60, "CP2102")]
    assert ports.auto_select() == "/dev/ttyUSB3"
    listed = ports.list_serial_ports()
    assert listed[0].device == "/dev/ttyUSB3" and listed[0].vid_pid == "10C4:EA60"
    assert listed[0].chip == "Silicon Labs CP210x" and not listed[1].candidate


@pytest.mark.parametrize("vid,pid", list(ports.KNOWN_USB_IDS))
def test_every_known_usb_id_is_a_candidate(comports: list, vid: int, pid: int) -> None:
    comports.append(fake_port("/dev/ttyACM0", vid, pid))
    assert ports.auto_select() == "/dev/ttyACM0"


def test_no_device_says_so_and_suggests_port(comports: list) -> None:
    comports.append(fake_port("/dev/ttyUSB0", 0x1234, 0x5678, "some modem"))
    with pytest.raises(PortSelectionError, match="no ESP32 serial device found") as ei:
        ports.auto_select()
    assert "--port" in str(ei.value) and "10C4:EA60" in str(ei.value)


def test_several_devices_are_listed(comports: list) -> None:
    comports += [fake_port("/dev/ttyUSB0", 0x1A86, 0x7523), fake_port("/dev/ttyACM1", 0x303A, 0x1001)]
    with pytest.raises(PortSelectionError, match="2 ESP32 serial devices found") as ei:
        ports.auto_select()
    assert "/dev/ttyUSB0" in str(ei.value) and "/dev/ttyACM1" in str(ei.value) and "--port" in str(ei.value)


def test_cli_ports_json(comports: list) -> None:
    import json

    from click.testing import CliRunner

    from syncgraph.cli.app import cli

    comports.append(fake_port("/dev/ttyUSB9", 0x1A86, 0x55D4, "USB Single Serial"))
    r = CliRunner().invoke(cli, ["ports", "--json"])
    assert r.exit_code == 0
    data = json.loads(r.output)
    assert data == [{"device": "/dev/ttyUSB9", "vid_pid": "1A86:55D4", "chip": "WCH CH9102",
                     "description": "USB Single Serial", "serial_number": "X1", "candidate": True}]


def _script(tmp_path: Path, body: str) -> Path:
    p = tmp_path / "fake-emu"
    p.write_text("#!/bin/sh\n" + body)
    p.chmod(p.stat().st_mode | stat.S_IXUSR)
    return p


def test_query_parameters_become_long_options(tmp_path: Path, monkeypatch) -> None:
    exe = _script(tmp_path, "exec cat\n")
    monkeypatch.setenv("SYNCGRAPH_EMU", str(exe))
    cmd = emulator_command("emu://?modules=9&seed=1&plant=realistic&ideal-hz=4&verbose")
    assert cmd == [str(exe), "--modules", "9", "--seed", "1", "--plant", "realistic", "--ideal-hz", "4",
                   "--verbose", "--stdio"]
    with pytest.raises(LinkError, match="chosen by the emu:// transport"):
        emulator_command("emu://?tcp=5000")
    with pytest.raises(LinkError, match="not an emulator option"):
        emulator_command("emu://?Bad_Name=1")


def test_emu_url_is_a_pyserial_port_talking_to_the_child(tmp_path: Path, monkeypatch) -> None:
    exe = _script(tmp_path, 'echo "started with $*" >&2\nexec cat\n')
    monkeypatch.setenv("SYNCGRAPH_EMU", str(exe))
    port = serial.serial_for_url("emu://?modules=3", timeout=1.0)
    try:
        port.write(b"ping\x00")
        assert port.read(5) == b"ping\x00"
        assert "started with --modules 3 --stdio" in port.stderr_tail()
        pid = port.pid
    finally:
        port.close()
    with pytest.raises(OSError):
        os.kill(pid, 0)  # reaped: the child is gone


def test_emulator_that_exits_reports_its_stderr(tmp_path: Path, monkeypatch) -> None:
    exe = _script(tmp_path, 'echo "unknown option --bogus" >&2\nexit 3\n')
    monkeypatch.setenv("SYNCGRAPH_EMU", str(exe))
    port = serial.serial_for_url("emu://?bogus=1", timeout=2.0)
    with pytest.raises(serial.SerialException, match="exited with code 3: unknown option --bogus"):
        port.read(1)
    port.close()


def test_missing_emulator_says_run_make_build(monkeypatch, tmp_path: Path) -> None:
    from syncgraph.link import emu_binary

    monkeypatch.delenv("SYNCGRAPH_EMU", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(emu_binary, "repo_emulator", lambda: tmp_path / "absent")
    monkeypatch.setattr(emu_binary, "installed_emulators", lambda: [tmp_path / "bin" / "syncgraph-emu"])
    with pytest.raises(EmulatorNotFound, match=r"pip install \./host` builds and installs it, or run `make build`"):
        emu_binary.find_emulator()
    # Installed beside the interpreter (a venv that is not activated): found without PATH.
    (tmp_path / "bin").mkdir()
    (tmp_path / "bin" / "syncgraph-emu").write_text("#!/bin/sh\n")
    (tmp_path / "bin" / "syncgraph-emu").chmod(0o755)
    assert emu_binary.find_emulator() == tmp_path / "bin" / "syncgraph-emu"
    monkeypatch.setenv("SYNCGRAPH_EMU", str(tmp_path / "nothing"))
    with pytest.raises(EmulatorNotFound, match="not an executable"):
        emu_binary.find_emulator()


def test_open_link_names_the_url_on_failure() -> None:
    from syncgraph.link import open_link

    with pytest.raises(LinkError, match="cannot open /dev/does-not-exist"):
        open_link("/dev/does-not-exist")
