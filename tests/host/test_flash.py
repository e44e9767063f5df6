"""`syncgraph flash`: environments from platformio.ini, the board reset, where the firmware is,
and a network key that is written only once a device accepted it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

import syncgraph.flash as fl
from syncgraph.cli.app import cli
from syncgraph.errors import FlashError
from syncgraph.proto import generated as g

from emulator_marks import needs_emulator

REPO = Path(__file__).resolve().parents[2]


def run(*args: str):  # noqa: ANN201
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_every_firmware_environment_of_platformio_ini_is_known() -> None:
    envs = fl.environments(REPO / "firmware")
    assert envs == {"module": "module", "coordinator": "coordinator", "module-s3": "module",
                    "coordinator-s3": "coordinator", "module-c6": "module", "coordinator-c6": "coordinator"}


def test_an_environment_added_to_platformio_ini_becomes_flashable(tmp_path: Path) -> None:
    (tmp_path / "platformio.ini").write_text("[env:native]\nplatform = native\n"
                                             "[env:module-mine]\nboard = x ; my board\n")
    assert fl.environments(tmp_path) == {"module-mine": "module"}
    (tmp_path / "platformio.ini").write_text("[env:native]\nplatform = native\n")
    with pytest.raises(FlashError, match="no \\[env:module"):
        fl.environments(tmp_path)


def test_unknown_environment_names_the_ones_defined() -> None:
    r = run("flash", "module-s4", "--port", "/dev/null", "--module-id", "1")
    assert r.exit_code == 2
    assert "module-s4" in r.output and "coordinator-c6" in r.output


def test_firmware_folder_lookup_says_what_to_pass(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv(fl.FIRMWARE_ENV_VAR, str(tmp_path))
    with pytest.raises(FlashError, match=f"\\${fl.FIRMWARE_ENV_VAR} .*no platformio.ini"):
        fl.firmware_dir()
    monkeypatch.delenv(fl.FIRMWARE_ENV_VAR)
    monkeypatch.setattr(fl, "repo_root", lambda: tmp_path)  # as when installed from a wheel
    with pytest.raises(FlashError) as e:
        fl.firmware_dir()
    assert "--project" in str(e.value) and fl.FIRMWARE_ENV_VAR in str(e.value)
    assert fl.firmware_dir(REPO / "firmware") == REPO / "firmware"


class RecordingSerial:
    """Stands in for pyserial's Serial: records every DTR/RTS level and open/close."""

    log: list[tuple[str, object]] = []

    def __init__(self) -> None:
        self._dtr = self._rts = None
        self.port = None

    def _set(self, name: str, v: object) -> None:
        RecordingSerial.log.append((name, v))

    dtr = property(lambda s: s._dtr, lambda s, v: (setattr(s, "_dtr", v), s._set("dtr", v)))
    rts = property(lambda s: s._rts, lambda s, v: (setattr(s, "_rts", v), s._set("rts", v)))

    def open(self) -> None:
        self._set("open", self.port)

    def close(self) -> None:
        self._set("close", self.port)


def test_reset_holds_en_low_with_io0_high_then_releases(monkeypatch) -> None:
    import serial

    RecordingSerial.log = []
    monkeypatch.setattr(serial, "Serial", RecordingSerial)
    monkeypatch.setattr(fl.time, "sleep", lambda s: None)
    assert fl.reset_board("/dev/ttyUSB7") is True
    log = RecordingSerial.log
    opened = log.index(("open", "/dev/ttyUSB7"))
    # Before the port opens the lines are preset (no glitch into the bootloader: IO0 stays high).
    assert ("dtr", False) in log[:opened] and ("rts", True) in log[:opened]
    after = log[opened:]
    assert after[-1] == ("close", "/dev/ttyUSB7")
    last_rts = [v for k, v in after if k == "rts"]
    assert last_rts[-2:] == [True, False]  # EN held low, then released: the application boots
    assert all(v is False for k, v in after if k == "dtr")  # never into download mode


def test_network_ports_are_not_reset(monkeypatch) -> None:
    import serial

    monkeypatch.setattr(serial, "Serial", lambda: pytest.fail("no serial port may be opened"))
    assert fl.reset_board("socket://127.0.0.1:5") is False
    assert fl.reset_board("emu://?modules=1") is False


def test_failed_build_writes_no_network_file(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(fl.sys, "executable", str(tmp_path / "python"))
    net_file = tmp_path / "n.json"
    r = run("flash", "module", "--port", "/dev/null", "--module-id", "2", "--network-file", str(net_file),
            "--project", str(REPO / "firmware"))
    assert r.exit_code == 1
    assert "PlatformIO" in r.output and "pip install platformio" in r.output and "network access" in r.output
    assert not net_file.exists()


def test_failed_provisioning_writes_no_network_file(fake_port_factory, tmp_path: Path) -> None:
    net_file = tmp_path / "n.json"
    r = run("flash", "module", "--port", "emu://x", "--module-id", "5", "--no-build", "--network-file",
            str(net_file), "--json")
    assert r.exit_code == 1 and "provision" in r.output  # the fake refuses provision: error names the request
    sent = [m for m in fake_port_factory[-1].requests if isinstance(m, g.Provision)]
    assert sent and sent[0].device_id == 5
    assert sent[0].key.hex() not in r.output
    assert not net_file.exists()


def test_existing_network_file_is_used_and_kept(fake_port_factory, tmp_path: Path) -> None:
    net_file = tmp_path / "n.json"
    known = fl.Network(77, bytes(range(g.KEY_BYTES)))
    fl.save_network(known, net_file)
    before = net_file.read_bytes()
    run("flash", "module", "--port", "emu://x", "--module-id", "5", "--no-build", "--network-file", str(net_file))
    sent = [m for m in fake_port_factory[-1].requests if isinstance(m, g.Provision)]
    assert sent and sent[0].key == known.key and sent[0].network_id == 77
    assert net_file.read_bytes() == before


@needs_emulator
def test_successful_provisioning_saves_the_new_key_owner_only(tmp_path: Path) -> None:
    net_file = tmp_path / "sub" / "n.json"
    r = run("flash", "coordinator", "--port", "emu://?modules=2", "--no-build", "--network-file", str(net_file),
            "--json")
    assert r.exit_code == 0, r.output
    saved = json.loads(net_file.read_text())
    assert oct(net_file.stat().st_mode & 0o777) == "0o600"
    assert saved["key"] not in r.output
    out = json.loads(r.output)
    assert out["key_fingerprint"] == fl.Network(saved["network_id"], bytes.fromhex(saved["key"])).key_fingerprint()


def test_board_is_reset_after_provisioning_so_it_boots_with_its_identity(monkeypatch, tmp_path: Path) -> None:
    calls: list[str] = []
    monkeypatch.setattr(fl, "provision", lambda port, mid, net, **kw: calls.append(f"provision {port} {mid}") or {})
    monkeypatch.setattr(fl, "reset_board", lambda port: calls.append(f"reset {port}") or True)
    r = run("flash", "module-c6", "--port", "/dev/ttyACM3", "--module-id", "4", "--no-build", "--network-file",
            str(tmp_path / "n.json"), "--json")
    assert r.exit_code == 0, r.output
    assert calls == ["provision /dev/ttyACM3 4", "reset /dev/ttyACM3"]
    assert json.loads(r.output)["reset"] is True
    calls.clear()
    run("flash", "module-c6", "--port", "/dev/ttyACM3", "--module-id", "4", "--no-build", "--no-reset",
        "--network-file", str(tmp_path / "n.json"))
    assert calls == ["provision /dev/ttyACM3 4"]
