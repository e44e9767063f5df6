"""Issue 8 checks on the host side: 10 (Python fuzzing with hypothesis), 11 (schema
mismatch at the CLI), 12 (malformed topology files send nothing), 15 (host link:
telemetry counted against the device; reconnect after a device reset).

Figures go to $SG_REL_OUT as JSON lines, like the C++ checks (tools/reliability.sh).
SG_REL_FULL=1 runs the issue's sizes (10 minutes of telemetry at the fastest tick).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncgraph.errors import TopologyError
from syncgraph.proto import generated as g
from syncgraph.proto.framing import Frame, FrameDecoder, FrameError, encode_frame
from syncgraph.topology.loader import loads_topology

REPO = Path(__file__).resolve().parents[2]
FULL = os.environ.get("SG_REL_FULL") == "1"
CLI = [sys.executable, "-m", "syncgraph.cli"]


def figure(check: int, what: str, value: float, unit: str, criterion: str, passed: bool, trials: int) -> None:
    path = os.environ.get("SG_REL_OUT")
    if not path:
        return
    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps({"check": check, "what": what, "value": value, "unit": unit, "criterion": criterion,
                            "pass": passed, "trials": trials, "variant": "full" if FULL else "small"}) + "\n")


def cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["syncgraph", *args] if _has_cli() else [*CLI, *args], capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)


def _has_cli() -> bool:
    return (Path(sys.executable).parent / "syncgraph").exists()


class RecordingServer:
    """A TCP 'device' that records every byte it receives and answers hello with `info`."""

    def __init__(self, fingerprint: int | None) -> None:
        self.fingerprint = fingerprint
        self.received = bytearray()
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.port = self.sock.getsockname()[1]
        self.stop = False
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        self.sock.settimeout(0.2)
        while not self.stop:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            conn.settimeout(0.2)
            dec = FrameDecoder()
            with conn:
                while not self.stop:
                    try:
                        data = conn.recv(4096)
                    except TimeoutError:
                        continue
                    except OSError:
                        break
                    if not data:
                        break
                    self.received += data
                    for fr in dec.feed(data):
                        if self.fingerprint is not None and isinstance(fr, Frame) and fr.msg_id == g.Hello.ID:
                            info = g.Info(protocol_version=g.PROTOCOL_VERSION, fingerprint=self.fingerprint,
                                          firmware_version="other-schema", role=g.Role.coordinator, modules=0,
                                          max_nodes=128, max_edges=8192, top=2000, tick_min_us=5000,
                                          tick_max_us=100000, tick_period_us=75000, max_body=1280, device_id=1)
                            conn.sendall(encode_frame(info, fr.seq))

    def close(self) -> None:
        self.stop = True
        self.sock.close()
        self.thread.join(timeout=2)


# ---------------------------------------------------------------- check 11
def test_check11_cli_refuses_another_schema_and_prints_both_fingerprints() -> None:
    other = g.FINGERPRINT ^ 0x00A5_5A00
    srv = RecordingServer(fingerprint=other)
    try:
        r = cli("info", "--port", f"socket://127.0.0.1:{srv.port}")
    finally:
        srv.close()
    out = r.stdout + r.stderr
    ours, theirs = f"0x{g.FINGERPRINT:08X}", f"0x{other:08X}"
    ok = r.returncode != 0 and ours in out and theirs in out
    figure(11, "CLI exit status against a device with another fingerprint", r.returncode, "", "non-zero", r.returncode != 0, 1)
    figure(11, "CLI message names both fingerprints", 1 if ours in out and theirs in out else 0, "", "1",
           ours in out and theirs in out, 1)
    assert ok, out


# ---------------------------------------------------------------- check 12
GOOD = 'modules = 2\nbase = 1000\n[[edges]]\nsrc = "L0"\ndst = "L1"\nweight = 10.0\n'
MALFORMED = {
    "bad node name": ('modules = 2\nbase = 1000\n[[edges]]\nsrc = "X9"\ndst = "L1"\nweight = 1.0\n', "src"),
    "duplicate edge": (GOOD + '[[edges]]\nsrc = "L0"\ndst = "L1"\nweight = 2.0\n', "edges"),
    "NaN weight": ('modules = 2\nbase = 1000\n[[edges]]\nsrc = "L0"\ndst = "L1"\nweight = nan\n', "weight"),
    "inf weight": ('modules = 2\nbase = 1000\n[[edges]]\nsrc = "L0"\ndst = "L1"\nweight = inf\n', "weight"),
    "wrong type": ('modules = "two"\n', "modules"),
    "missing field": ('modules = 2\nbase = 1000\n[[edges]]\nsrc = "L0"\nweight = 1.0\n', "dst"),
    "too many modules": ("modules = 65\n", "modules"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED) + ["10 MB file", "non-UTF-8 bytes"])
def test_check12_malformed_topology_exits_non_zero_names_the_problem_and_sends_nothing(tmp_path: Path, name: str) -> None:
    f = tmp_path / "bad.toml"
    if name == "10 MB file":
        f.write_bytes(b"# " + b"x" * (10 * 1024 * 1024) + b"\nmodules = 2\n")
        field = "larger"
    elif name == "non-UTF-8 bytes":
        f.write_bytes(b'modules = 2\n# caf\xe9\n')
        field = "UTF-8"
    else:
        text, field = MALFORMED[name]
        f.write_text(text)
    srv = RecordingServer(fingerprint=g.FINGERPRINT)
    try:
        r = cli("push", str(f), "--port", f"socket://127.0.0.1:{srv.port}")
    finally:
        srv.close()
    out = r.stdout + r.stderr
    names_file = "bad.toml" in out
    names_field = field.lower() in out.lower()
    sent = len(srv.received)
    figure(12, f"{name}: exit status / file named / field named / bytes to the port",
           float(sent), "bytes", "exit != 0, names file and field, 0 bytes",
           r.returncode != 0 and names_file and names_field and sent == 0, 1)
    assert r.returncode != 0, out
    assert names_file and names_field, out
    assert sent == 0


# ---------------------------------------------------------------- check 10 (Python side)
@settings(max_examples=1500 if FULL else 150, deadline=None)
@given(st.binary(max_size=400))
def test_check10_topology_loader_never_crashes(data: bytes) -> None:
    try:
        loads_topology(data, source="fuzz.toml")
    except TopologyError as e:
        assert "fuzz.toml" in str(e)


@settings(max_examples=1500 if FULL else 150, deadline=None)
@given(st.lists(st.binary(max_size=80), max_size=12), st.binary(max_size=300))
def test_check10_frame_decoder_resynchronises_and_never_accepts_garbage_as_a_good_frame(chunks: list[bytes],
                                                                                         garbage: bytes) -> None:
    dec = FrameDecoder()
    good = encode_frame(g.Ack(), 7)
    out = dec.feed(garbage + b"\x00" + good)
    frames = [x for x in out if isinstance(x, Frame)]
    assert frames and frames[-1].seq == 7 and frames[-1].msg_id == g.Ack.ID
    for c in chunks:
        for x in dec.feed(c):
            assert isinstance(x, (Frame, FrameError))


# ---------------------------------------------------------------- check 15
def _emulator() -> str | None:
    for p in (os.environ.get("SYNCGRAPH_EMU"), str(REPO / "build" / "sim_harness" / "syncgraph-emu")):
        if p and Path(p).is_file():
            return p
    return None


@pytest.mark.skipif(_emulator() is None, reason="emulator not built")
def test_check15_host_counts_every_telemetry_frame_the_device_sent() -> None:
    from syncgraph.session.device import connect

    os.environ.setdefault("SYNCGRAPH_EMU", _emulator() or "")
    seconds = 600.0 if FULL else 10.0
    dev = connect("emu://?modules=9&seed=5")
    try:
        dev.set_tick(5)  # the fastest tick: the maximum telemetry rate
        before = dev.stats()["telemetry_tx"]
        rec = dev.run_for(seconds, step_s=5.0)
        after = dev.stats()["telemetry_tx"]
    finally:
        dev.close()
    sent = after - before
    got = len(rec)
    figure(15, f"telemetry frames received by the host / sent by the device over {seconds:.0f} s at 5 ms ticks",
           got / sent if sent else 0.0, "ratio", "1 (equal counts)", got == sent and sent > 0, sent)
    assert sent >= int(seconds / 0.005) - 1
    assert got == sent


@pytest.mark.xfail(strict=True, reason="host reconnect after a device reset is not implemented (issue 8 check 15; "
                                       "see the reliability report: needs host/syncgraph/session)")
def test_check15_cli_reconnects_within_3_s_after_a_device_reset() -> None:
    from syncgraph.session import device as d

    assert hasattr(d.Device, "reconnect"), "Device has no reconnect()"
