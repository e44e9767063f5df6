"""Hostile devices on 127.0.0.1 for the host's receive path, each in a child process of its own.

A peer runs in its own process so that what the host test measures (time, and
memory with tracemalloc) is the host's alone. ``python hostile_peers.py SCENARIO``
prints the port it listens on and serves clients until it is killed:

    polite        answers hello with info and every other request with ack (a well-behaved device)
    garbage       answers hello with --bytes random bytes, then 0x00 and the info
    no_delimiter  answers hello with --bytes bytes none of which is 0x00, then 0x00 and the info
    flood         floods junk from the first byte on (random delimited junk, foreign-version and
                  stray replies with random seqs); the info is slipped in between junk frames
    half_close    answers hello with the first half of the info frame, then shuts its sending side
    silent        reads everything, never writes

Used by tests/host/test_hostile_*.py and tests/reliability/host_campaign.py through :class:`PeerProcess`.
"""

from __future__ import annotations

import argparse
import random
import select
import socket
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "host"))

from cobs import cobs  # noqa: E402

from syncgraph.errors import DeviceLost, DeviceTimeout  # noqa: E402
from syncgraph.link import open_link  # noqa: E402
from syncgraph.proto import generated as g  # noqa: E402
from syncgraph.proto.framing import (Frame, FrameDecoder, crc32c, encode_body, encode_frame,  # noqa: E402
                                     encode_raw_frame)
from syncgraph.session.connection import Connection, FrameSink  # noqa: E402

SCENARIOS = ("polite", "garbage", "no_delimiter", "flood", "half_close", "silent")
BLOCK = 1 << 16


def info_frame(seq: int) -> bytes:
    """The info a coordinator (not the emulator: no lockstep probe follows) answers hello with."""
    info = g.Info(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT, firmware_version="hostile-peer",
                  role=g.Role.coordinator, modules=1, max_nodes=g.MAX_NODES, max_edges=g.MAX_EDGES, top=g.TOP,
                  tick_min_us=g.TICK_MIN_US, tick_max_us=g.TICK_MAX_US, tick_period_us=g.TICK_DEFAULT_US,
                  max_body=g.MAX_BODY, device_id=7)
    return encode_frame(info, seq)


def _foreign_version_reply(seq: int) -> bytes:
    """A CRC-good ack-shaped frame of protocol version 2: rejected, but its seq is trustworthy."""
    body = bytearray(encode_body(g.Ack.ID, seq, g.Ack().encode()))
    body[0] = (g.PROTOCOL_VERSION + 1) & 0xFF
    body[-4:] = crc32c(bytes(body[:-4])).to_bytes(4, "little")
    return cobs.encode(bytes(body)) + b"\x00"


def junk_block(rng: random.Random) -> bytes:
    """About 64 KB of flood: delimited random junk, foreign-version replies and stray acks."""
    out = bytearray()
    while len(out) < BLOCK:
        kind = rng.randrange(3)
        if kind == 0:
            out += rng.randbytes(rng.randint(1, 200)).replace(b"\x00", b"\x01") + b"\x00"
        elif kind == 1:
            out += _foreign_version_reply(rng.randrange(0x10000))
        else:
            out += encode_raw_frame(g.Ack.ID, rng.randrange(0x10000), g.Ack().encode())
    return bytes(out)


def _requests(c: socket.socket):  # noqa: ANN201  (a generator of decoded requests)
    dec = FrameDecoder()
    while True:
        try:
            data = c.recv(BLOCK)
        except OSError:
            return
        if not data:
            return
        for f in dec.feed(data):
            if isinstance(f, Frame):
                yield f


def _send_no_delimiter(c: socket.socket, n: int) -> None:
    block = bytes(range(1, 256)) * (BLOCK // 255 + 1)
    while n > 0:
        part = block[:min(n, BLOCK)]
        c.sendall(part)
        n -= len(part)


def _send_garbage(c: socket.socket, n: int, rng: random.Random) -> None:
    while n > 0:
        part = rng.randbytes(min(n, BLOCK))
        c.sendall(part)
        n -= len(part)


def serve(c: socket.socket, scenario: str, nbytes: int, seed: int) -> None:
    rng = random.Random(seed)
    if scenario == "flood":
        _flood(c, rng)
        return
    for req in _requests(c):
        if scenario == "silent":
            continue
        if not isinstance(req.message, g.Hello):
            c.sendall(encode_frame(g.Ack(), req.seq))
            continue
        reply = info_frame(req.seq)
        if scenario == "garbage":
            _send_garbage(c, nbytes, rng)
            _junk_done()
            c.sendall(b"\x00" + reply)
        elif scenario == "no_delimiter":
            _send_no_delimiter(c, nbytes)
            _junk_done()
            c.sendall(b"\x00" + reply)
        elif scenario == "half_close":
            c.sendall(reply[:len(reply) // 2])
            c.shutdown(socket.SHUT_WR)
        else:
            c.sendall(reply)


def _junk_done() -> None:
    """Tell the parent when the last junk byte was handed to the kernel (CLOCK_MONOTONIC is system-wide)."""
    print(f"junk_done {time.monotonic()!r}", flush=True)


def _flood(c: socket.socket, rng: random.Random) -> None:
    """Junk without pause; each request's answer goes out between two junk frames."""
    answers: list[bytes] = []
    lock = threading.Lock()
    done = threading.Event()

    def read() -> None:
        for req in _requests(c):
            with lock:
                answers.append(info_frame(req.seq) if isinstance(req.message, g.Hello)
                               else encode_frame(g.Ack(), req.seq))
        done.set()

    threading.Thread(target=read, daemon=True).start()
    blocks = [junk_block(rng) for _ in range(4)]
    i = 0
    try:
        while not done.is_set():
            with lock:
                out, answers[:] = b"".join(answers), []
            c.sendall(b"\x00" + out + blocks[i % len(blocks)] if out else blocks[i % len(blocks)])
            i += 1
    except OSError:
        pass


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", choices=SCENARIOS)
    ap.add_argument("--bytes", type=int, default=1 << 20, help="hostile bytes before the reply")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", 0))
    s.listen(4)
    print(s.getsockname()[1], flush=True)
    while True:
        c, _ = s.accept()
        threading.Thread(target=_serve_and_close, args=(c, a.scenario, a.bytes, a.seed), daemon=True).start()


def _serve_and_close(c: socket.socket, scenario: str, nbytes: int, seed: int) -> None:
    with c:
        try:
            serve(c, scenario, nbytes, seed)
            if scenario == "half_close":  # keep the read side open until the client hangs up
                while c.recv(BLOCK):
                    pass
        except OSError:
            pass


class PeerProcess:
    """``hostile_peers.py SCENARIO`` as a child process; ``url`` is its socket:// address."""

    def __init__(self, scenario: str, *, nbytes: int = 1 << 20, seed: int = 1) -> None:
        self.proc = subprocess.Popen([sys.executable, __file__, scenario, "--bytes", str(nbytes), "--seed", str(seed)],
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        assert self.proc.stdout is not None
        r, _, _ = select.select([self.proc.stdout], [], [], 20)
        line = self.proc.stdout.readline().decode().strip() if r else ""
        if not line.isdigit():
            self.close()
            raise RuntimeError(f"hostile peer {scenario} did not start")
        self.url = f"socket://127.0.0.1:{line}"

    def junk_done(self, wait_s: float = 5.0) -> float | None:
        """time.monotonic() at which the peer finished sending its junk (None if it did not say)."""
        assert self.proc.stdout is not None
        r, _, _ = select.select([self.proc.stdout], [], [], wait_s)
        line = self.proc.stdout.readline().decode().split() if r else []
        return float(line[1]) if len(line) == 2 and line[0] == "junk_done" else None

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(5)

    def __enter__(self) -> "PeerProcess":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def hello_through(url: str, *, timeout_s: float = 5.0, trace_memory: bool = False, read_on_s: float = 0.0,
                  sink: FrameSink | None = None) -> dict[str, Any]:
    """Open ``url``, send one hello and wait for its info; what the host's receive path went through.

    ``read_on_s`` keeps reading that long after the answer (a flood goes on). With
    ``trace_memory`` the peak of Python allocations in this process is measured
    (tracemalloc slows allocation down, so timing runs go without it).
    """
    port = open_link(url)
    conn = Connection(port, timeout_s=timeout_s, retries=0, sink=sink)
    if trace_memory:
        tracemalloc.start()
    t0 = time.monotonic()
    try:
        conn.request(g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT), g.Info)
        outcome = "reply"
    except DeviceLost:
        outcome = "lost"
    except DeviceTimeout:
        outcome = "timeout"
    answered = time.monotonic()
    took = answered - t0
    kept_most = len(conn._replies) + len(conn._rejected)  # noqa: SLF001
    end = time.monotonic() + read_on_s
    try:
        while time.monotonic() < end:
            conn.pump(0.02)
            kept_most = max(kept_most, len(conn._replies) + len(conn._rejected))  # noqa: SLF001
    except DeviceLost:
        pass
    peak = tracemalloc.get_traced_memory()[1] if trace_memory else None
    if trace_memory:
        tracemalloc.stop()
    port.close()
    return {"outcome": outcome, "seconds": took, "answered_at": answered, "peak_traced_bytes": peak,
            "peak_pending_bytes": conn.peak_pending, "overlong_runs": conn.overlong_runs,
            "overlong_bytes": conn.overlong_bytes, "frame_errors": conn.frame_errors,
            "stale_replies": conn.stale_replies, "replies_kept_most": kept_most, "bytes_rx": conn.bytes_rx}


if __name__ == "__main__":
    sys.exit(main())
