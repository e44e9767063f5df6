"""The other serial endpoints: a pseudo-terminal any serial program can open,
a TCP socket on 127.0.0.1 (pyserial's socket:// URL), and the realtime clock."""
from __future__ import annotations

import os
import socket
import subprocess
import time

import serial

from emu_client import emulator_path
from syncgraph.proto import framing
from syncgraph.proto import generated as g
from syncgraph.proto import table_blob


def hello_frame(seq: int = 1) -> bytes:
    return framing.encode_frame(g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT), seq)


def read_frames(read, want: int, timeout: float = 10.0) -> list:
    dec = framing.FrameDecoder()
    out: list = []
    deadline = time.monotonic() + timeout
    while len(out) < want and time.monotonic() < deadline:
        data = read()
        if data:
            out += [f for f in dec.feed(data) if isinstance(f, framing.Frame)]
    return out


def start(*args: str) -> tuple[subprocess.Popen, str]:
    p = subprocess.Popen([str(emulator_path()), "--modules", "3", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    assert p.stdout is not None
    line = p.stdout.readline().strip()
    assert line, "the emulator printed no endpoint"
    return p, line


def test_pty_speaks_the_protocol_to_pyserial() -> None:
    p, path = start("--pty")
    try:
        assert path.startswith("/dev/")
        with serial.Serial(path, 115200, timeout=0.2) as port:
            port.write(hello_frame())
            frames = read_frames(lambda: port.read(4096), 1)
        assert isinstance(frames[0].message, g.Info)
        assert frames[0].message.role == g.Role.emulator
    finally:
        p.terminate()
        p.wait(10)


def test_tcp_on_loopback_and_reconnect() -> None:
    p, endpoint = start("--tcp", "0")
    try:
        host, port = endpoint.rsplit(":", 1)
        assert host == "127.0.0.1"
        for attempt in range(2):  # a second client after the first hung up
            with socket.create_connection((host, int(port)), timeout=5) as s:
                s.settimeout(0.2)
                s.sendall(hello_frame(attempt + 1))

                def recv() -> bytes:
                    try:
                        return s.recv(4096)
                    except TimeoutError:
                        return b""
                frames = read_frames(recv, 1)
            assert frames and isinstance(frames[0].message, g.Info)
            assert frames[0].seq == attempt + 1
    finally:
        p.terminate()
        p.wait(10)


def test_realtime_clock_ticks_on_its_own_and_refuses_sim_step() -> None:
    p = subprocess.Popen([str(emulator_path()), "--modules", "2", "--clock", "realtime", "--stdio"],
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, bufsize=0)
    try:
        blob = table_blob.encode_table(2, 75000, [1000] * 4, [])
        h = table_blob.table_hash(blob)
        msgs = [g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT),
                g.TableBegin(total_len=len(blob), hash=h), g.TableChunk(offset=0, data=blob),
                g.TableCommit(hash=h), g.RunControl(op=g.RunOp.start), g.SimStep(ticks=5)]
        assert p.stdin is not None and p.stdout is not None
        for i, m in enumerate(msgs):
            p.stdin.write(framing.encode_frame(m, i + 1))
        frames = []
        dec = framing.FrameDecoder()
        # Read until the sim_step answer and a few ticks have come; the deadline only keeps a
        # broken emulator from hanging the suite, nothing is asserted about how long it took.
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            data = os.read(p.stdout.fileno(), 65536)
            frames += [f for f in dec.feed(data) if isinstance(f, framing.Frame)]
            if any(f.seq == 6 and f.message.KIND == "reply" for f in frames) and \
                    sum(isinstance(f.message, g.Telemetry) for f in frames) >= 5:
                break
        replies = {f.seq: f.message for f in frames if f.message.KIND == "reply"}
        telemetry = [f.message for f in frames if isinstance(f.message, g.Telemetry)]
        assert isinstance(replies[6], g.Nack) and replies[6].status == g.Status.bad_state
        # The ticks came although sim_step was refused: the clock runs by itself, one tick period
        # of device time per tick, with no tick skipped or repeated.
        assert len(telemetry) >= 5
        ticks = [t.tick for t in telemetry]
        assert ticks == list(range(ticks[0], ticks[0] + len(ticks)))
        steps = {b.time_us - a.time_us for a, b in zip(telemetry, telemetry[1:])}
        assert steps == {75000}
    finally:
        p.terminate()
        p.wait(10)
