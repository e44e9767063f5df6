"""A peer built from another schema is refused with a distinct error.

The peer is a fake coordinator on a TCP socket (tests/host/fake_device.py behind
tests/host/net_rig.py) answering the handshake with another schema fingerprint or
another protocol version. Through the Python API it raises SchemaMismatchError;
through every device command of the real CLI (a subprocess) it exits non-zero with
one line naming both fingerprints and both protocol versions, without a traceback,
and the host sent nothing but hello.
"""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

from net_rig import REPO, fake_device_server  # noqa: E402

from syncgraph.errors import DeviceTimeout, HandshakeError, SchemaMismatchError  # noqa: E402
from syncgraph.proto import generated as g  # noqa: E402
from syncgraph.proto.framing import FrameDecoder  # noqa: E402
from syncgraph.session.device import connect  # noqa: E402

OTHER_FP = g.FINGERPRINT ^ 0x00A5_5A01
OTHER_VERSION = (g.PROTOCOL_VERSION + 1) & 0xFF
SYNCGRAPH = [sys.executable, "-m", "syncgraph"]


def sent_messages(raw: bytes) -> list[str]:
    return [type(f.message).NAME for f in FrameDecoder().feed(bytes(raw)) if hasattr(f, "message")]


@pytest.mark.parametrize("kind", ["fingerprint", "version"])
def test_api_raises_a_distinct_error_naming_both_sides(kind: str) -> None:
    fake = {"fingerprint": OTHER_FP} if kind == "fingerprint" else {"version": OTHER_VERSION}
    with fake_device_server(**fake) as srv:
        with pytest.raises(SchemaMismatchError) as ei:
            # With retries, a host that let the reply time out would send hello again.
            connect(srv.url, timeout_s=1.0, retries=2)
        sent = sent_messages(srv.received)
    e = ei.value
    assert isinstance(e, HandshakeError) and not isinstance(e, DeviceTimeout)
    assert (e.host_version, e.host_fingerprint) == (g.PROTOCOL_VERSION, g.FINGERPRINT)
    want_fp = OTHER_FP if kind == "fingerprint" else g.FINGERPRINT
    want_v = OTHER_VERSION if kind == "version" else g.PROTOCOL_VERSION
    assert (e.device_version, e.device_fingerprint) == (want_v, want_fp)
    msg = str(e)
    assert f"0x{g.FINGERPRINT:08X}" in msg and f"0x{want_fp:08X}" in msg
    assert f"host speaks protocol {g.PROTOCOL_VERSION}" in msg and f"device speaks protocol {want_v}" in msg
    # One hello and nothing else: refused from the reply (a timeout would have resent hello)
    # and before any other request reached the peer.
    assert sent == ["hello"], sent


def _commands(tmp: Path) -> dict[str, list[str]]:
    topo = tmp / "ok.toml"
    topo.write_text("modules = 2\nbase = 1000\n[[complete]]\nk = 10\n")
    return {
        "info": ["info"],
        "push": ["push", str(topo)],
        "record": ["record", "--seconds", "1", "--out", str(tmp / "run")],
        "start": ["start"], "stop": ["stop"], "estop": ["estop"], "arm": ["arm"],
        "deactivate": ["deactivate", "0"], "reactivate": ["reactivate", "0"],
        "calibrate": ["calibrate", "--modules", "1", "--out", str(tmp / "cal.json")],
        "flash": ["flash", "module", "--no-build", "--module-id", "1", "--network-file", str(tmp / "net.json")],
        "demo": ["demo", "--out", str(tmp / "demo"), "--no-experiments"],
    }


def _run(args: list[str], url: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, COLUMNS="400")  # one line, however long: no wrapping by rich/click
    return subprocess.run(SYNCGRAPH + args + ["--port", url], capture_output=True, text=True, timeout=60, env=env)


SUBPROCESS = {"info", "push", "record"}
"""Run as real processes; the other commands go through ``syncgraph.cli.main`` in this process
(the function the console script calls, returning its exit status), which is faster."""


def _in_process(args: list[str], url: str, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    from syncgraph.cli import main

    capsys.readouterr()
    code = main(args + ["--port", url])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_every_device_command_exits_non_zero_naming_both_fingerprints(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str],
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "400")
    cmds = _commands(tmp_path)
    with fake_device_server(fingerprint=OTHER_FP) as srv:
        with ThreadPoolExecutor(3) as pool:
            futures = {name: pool.submit(_run, args, srv.url) for name, args in cmds.items() if name in SUBPROCESS}
            results = {name: _in_process(args, srv.url, capsys) for name, args in cmds.items()
                       if name not in SUBPROCESS}
            results |= {name: (r.returncode, r.stdout, r.stderr) for name, f in futures.items()
                        for r in [f.result()]}
        sent = sent_messages(srv.received)
    assert set(results) == set(cmds)
    for name, (code, out, err) in results.items():
        text = out + err
        assert code != 0, (name, text)
        assert "Traceback" not in text, (name, text)
        line = err.strip()
        assert line.count("\n") == 0 and line.startswith("Error: schema fingerprint mismatch"), (name, text)
        for part in (f"0x{g.FINGERPRINT:08X}", f"0x{OTHER_FP:08X}", f"host speaks protocol {g.PROTOCOL_VERSION}",
                     f"device speaks protocol {g.PROTOCOL_VERSION}"):
            assert part in line, (name, part, line)
    assert set(sent) == {"hello"}, sent
    assert not any(tmp_path.glob("run.*"))  # record refused before writing anything


@pytest.mark.parametrize("cmd", ["info", "push"])
def test_cli_names_both_protocol_versions(tmp_path: Path, cmd: str) -> None:
    with fake_device_server(version=OTHER_VERSION) as srv:
        r = _run(_commands(tmp_path)[cmd], srv.url)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    for part in (f"host speaks protocol {g.PROTOCOL_VERSION}", f"device speaks protocol {OTHER_VERSION}",
                 f"0x{g.FINGERPRINT:08X}"):
        assert part in r.stderr, r.stderr
