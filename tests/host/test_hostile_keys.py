"""Key hygiene on the host: recordings never hold the key, key files others can read are refused,
provisioning never sends the key to another machine by accident, and the campaign's key scan
really finds a key in every form it claims to."""

from __future__ import annotations

import base64
import json
import os
import socket
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))

import key_scan  # noqa: E402
from hostile_peers import PeerProcess  # noqa: E402

from syncgraph.cli.app import cli  # noqa: E402
from syncgraph.errors import FlashError, LinkError  # noqa: E402
from syncgraph.flash import Network, load_network  # noqa: E402
from syncgraph.link.endpoints import remote_host, require_local  # noqa: E402
from syncgraph.proto import generated as g  # noqa: E402
from syncgraph.proto.framing import Frame, FrameDecoder  # noqa: E402
from syncgraph.recording.sglog import NOTE, SglogWriter, read_sglog  # noqa: E402
from syncgraph.session.connection import TX  # noqa: E402
from syncgraph.session.device import connect  # noqa: E402

KEY = bytes.fromhex("5be1c0ffee5ca1ab1e7e57ab1ef1a9d0")  # no 0x00, so it would survive COBS unchanged


def test_provisioning_through_a_recorded_connection_leaves_no_key_in_the_log(tmp_path: Path) -> None:
    log = tmp_path / "prov.sglog"
    with PeerProcess("polite") as peer, SglogWriter(log, {"url": peer.url}) as sink:
        with connect(peer.url, sink=sink, reconnect_s=0) as dev:
            dev.provision(3, 4321, KEY)
    found = key_scan.scan([log], {KEY})
    assert found["files"] == 1 and found["matches"] == 0, found["hits"]
    _, records = read_sglog(log)
    sent = [f.message for r in records if r.direction == TX for f in FrameDecoder().feed(r.raw)
            if isinstance(f, Frame) and isinstance(f.message, g.Provision)]
    assert len(sent) == 1 and sent[0].key == bytes(16) and sent[0].device_id == 3 and sent[0].network_id == 4321
    notes = [r.note() for r in records if r.direction == NOTE]
    assert any(n and n["type"] == "redacted" and n["fields"] == ["key"] for n in notes)


@pytest.mark.parametrize("form", ["raw", "hex", "HEX:colons", "py-bytes", "c-array", "byte-list", "base64-0",
                                  "base64-1", "base64-2"])
def test_the_key_scan_finds_the_key_in_each_form(tmp_path: Path, form: str) -> None:
    hx = KEY.hex()
    text = {
        "hex": f"key={hx}", "HEX:colons": ":".join(hx[i:i + 2] for i in range(0, 32, 2)).upper(),
        "py-bytes": repr(KEY), "c-array": ", ".join(f"0x{b:02X}" for b in KEY),
        "byte-list": json.dumps(list(KEY)),
        **{f"base64-{p}": base64.b64encode(b"x" * p + KEY + b"tail").decode() for p in range(3)},
    }
    f = tmp_path / "run.log"
    f.write_bytes(b"\x00junk" + KEY + b"junk" if form == "raw" else f"line\n{text[form]}\n".encode())
    assert key_scan.scan([tmp_path], {KEY})["matches"] >= 1


def test_the_key_scan_gathers_the_test_keys_and_network_files(tmp_path: Path) -> None:
    repo = Path(__file__).resolve().parents[2]
    sources = [p for d in ("tests", "protocol/vectors") for p in (repo / d).rglob("*")
               if p.suffix in (".py", ".cpp", ".hpp", ".json")]
    keys = key_scan.keys_in_sources(sources)
    assert bytes(range(0xA0, 0xB0)) in keys  # the core rigs' and the fuzz harness's key (a C++ loop)
    assert KEY in keys  # this file's
    (tmp_path / "net.json").write_text(json.dumps({"network_id": 1, "key": "11" * 16}))
    assert key_scan.keys_in_network_files([tmp_path]) == {bytes([0x11]) * 16}
    (tmp_path / "run.log").write_text("11" * 16)
    found = key_scan.scan([tmp_path], key_scan.keys_in_network_files([tmp_path]))
    assert found["network_files_skipped"] == 1 and found["files"] == 1 and found["matches"] >= 1


def _net_file(tmp_path: Path, mode: int) -> Path:
    p = tmp_path / "network.json"
    p.write_text(json.dumps({"network_id": 7, "key": KEY.hex()}))
    p.chmod(mode)
    return p


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o660])
def test_a_network_file_others_can_read_is_refused_with_the_fix(tmp_path: Path, mode: int) -> None:
    p = _net_file(tmp_path, mode)
    with pytest.raises(FlashError) as e:
        load_network(p)
    assert f"{mode:04o}" in str(e.value) and f"chmod 600 {p}" in str(e.value)
    assert KEY.hex() not in str(e.value)


def test_a_private_network_file_is_used(tmp_path: Path) -> None:
    assert load_network(_net_file(tmp_path, 0o600)) == Network(7, KEY)


@pytest.mark.parametrize("url,remote", [
    ("socket://127.0.0.1:5000", None), ("socket://127.8.9.10:5000", None), ("socket://[::1]:5000", None),
    ("socket://localhost:5000", None), ("/dev/ttyUSB0", None), ("emu://?modules=2", None), (None, None),
    ("socket://10.1.2.3:5000", "10.1.2.3"), ("rfc2217://192.168.0.9:23", "192.168.0.9"),
    ("socket://robot.lab:5000", "robot.lab"), ("socket://0.0.0.0:5000", "0.0.0.0"),
    ("socket://localhost.evil.example:1", "localhost.evil.example"),
])
def test_which_urls_count_as_this_machine(url: str | None, remote: str | None) -> None:
    assert remote_host(url) == remote


@pytest.fixture
def no_network(monkeypatch: pytest.MonkeyPatch) -> list[object]:
    """Every outgoing connection attempt is recorded and fails, so nothing can leave the machine."""
    attempts: list[object] = []

    def refuse(self: socket.socket, address: object) -> None:
        attempts.append(address)
        raise ConnectionRefusedError("test: no connection allowed")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket.socket, "connect_ex", refuse)
    return attempts


def _flash(tmp_path: Path, *extra: str) -> object:
    net = _net_file(tmp_path, 0o600)
    return CliRunner().invoke(cli, ["flash", "module", "--module-id", "1", "--no-build", "--network-file", str(net),
                                    *extra])


def test_provisioning_to_another_machine_is_refused_before_any_connection(tmp_path: Path, no_network) -> None:
    r = _flash(tmp_path, "--port", "socket://10.1.2.3:5000")
    assert r.exit_code == 1 and "--insecure-remote" in r.output and "10.1.2.3" in r.output
    assert no_network == []
    with pytest.raises(LinkError):
        require_local("socket://10.1.2.3:5000", insecure_remote=False)


def test_insecure_remote_lets_provisioning_try_the_remote_host(tmp_path: Path, no_network) -> None:
    r = _flash(tmp_path, "--port", "socket://10.1.2.3:5000", "--insecure-remote")
    assert r.exit_code == 1 and "cannot open socket://10.1.2.3:5000" in r.output
    assert [a[0] for a in no_network] == ["10.1.2.3"]  # tried (and stopped by the fixture), not refused


def test_provisioning_over_loopback_works_without_the_flag(tmp_path: Path) -> None:
    with PeerProcess("polite") as peer:
        r = _flash(tmp_path, "--port", peer.url, "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["network_id"] == 7 and KEY.hex() not in r.output


def test_network_new_makes_a_private_file_and_never_replaces_one(tmp_path: Path) -> None:
    p = tmp_path / "cfg" / "network.json"
    r = CliRunner().invoke(cli, ["network", "new", "--file", str(p), "--json"])
    assert r.exit_code == 0, r.output
    made = json.loads(r.output)
    assert made["mode"] == "0600" and oct(p.stat().st_mode & 0o777) == "0o600"
    key = json.loads(p.read_text())["key"]
    assert key not in r.output and len(bytes.fromhex(key)) == g.KEY_BYTES
    again = CliRunner().invoke(cli, ["network", "new", "--file", str(p)])
    assert again.exit_code == 1 and "not replacing" in again.output
    assert json.loads(p.read_text())["key"] == key
    os.chmod(p, 0o644)
    shown = CliRunner().invoke(cli, ["network", "show", "--file", str(p)])
    assert shown.exit_code == 1 and "chmod 600" in shown.output
