"""A minimal protocol client for the emulator's end-to-end tests.

Talks the real serial protocol to ``syncgraph-emu --stdio`` through the
generated codec (host/syncgraph/proto) only, so these tests do not depend on
the host's session layer. Events (telemetry, logs) are collected in arrival
order; every request waits for the reply that echoes its seq.
"""
from __future__ import annotations

import math
import queue
import subprocess
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from syncgraph.proto import framing
from syncgraph.proto import generated as g
from syncgraph.proto import table_blob

ROOT = Path(__file__).resolve().parents[2]


def emulator_path() -> Path:
    """The syncgraph-emu binary, found as the host finds it ($SYNCGRAPH_EMU, PATH,
    build/sim_harness/); the repository build path if none exists yet."""
    from syncgraph.errors import EmulatorNotFound
    from syncgraph.link.emu_binary import find_emulator

    try:
        return find_emulator()
    except EmulatorNotFound:
        return ROOT / "build" / "sim_harness" / "syncgraph-emu"


class EmuError(AssertionError):
    pass


class EmuClient:
    """One emulator subprocess speaking the protocol on its stdin/stdout."""

    def __init__(self, *args: str, modules: int = 9, seed: int = 1) -> None:
        exe = emulator_path()
        if not exe.exists():
            raise FileNotFoundError(f"{exe} not built (make build, or set SYNCGRAPH_EMU)")
        self.cmd = [str(exe), "--modules", str(modules), "--seed", str(seed), *args, "--stdio"]
        self.proc = subprocess.Popen(self.cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, bufsize=0)
        self.modules = modules
        self._seq = 0
        self._replies: queue.Queue[Any] = queue.Queue()
        self.telemetry: list[g.Telemetry] = []
        self.telemetry_payloads: list[bytes] = []
        self.events: list[Any] = []
        self.frame_errors: list[framing.FrameError] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self._stderr: list[bytes] = []
        self._err_reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._err_reader.start()

    # ------------------------------------------------------------ plumbing
    def _read(self) -> None:
        dec = framing.FrameDecoder()
        assert self.proc.stdout is not None
        while True:
            data = self.proc.stdout.read(65536)
            if not data:
                self._replies.put(None)
                return
            for f in dec.feed(data):
                if isinstance(f, framing.FrameError):
                    with self._lock:
                        self.frame_errors.append(f)
                    continue
                kind = getattr(f.message, "KIND", "")
                if isinstance(f.message, g.Telemetry):
                    with self._lock:
                        self.telemetry.append(f.message)
                        self.telemetry_payloads.append(f.payload)
                elif kind == "event":
                    with self._lock:
                        self.events.append(f.message)
                else:
                    self._replies.put(f)

    def _read_stderr(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self._stderr.append(line)

    def stderr_text(self) -> str:
        return b"".join(self._stderr).decode(errors="replace")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def write(self, data: bytes) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(data)
        self.proc.stdin.flush()

    def next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFFFF
        return self._seq

    def request(self, msg: Any, timeout: float = 10.0) -> Any:
        """Sends msg and returns the decoded reply with the same seq."""
        seq = self.next_seq()
        self.write(framing.encode_frame(msg, seq))
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise EmuError(f"no reply to {type(msg).__name__} (seq {seq}) within {timeout} s;"
                               f" stderr: {self.stderr_text()[-2000:]}")
            try:
                f = self._replies.get(timeout=left)
            except queue.Empty:
                continue
            if f is None:
                raise EmuError(f"emulator exited (rc {self.proc.poll()}) while waiting for "
                               f"{type(msg).__name__}; stderr: {self.stderr_text()[-2000:]}")
            if f.seq == seq:
                return f.message

    def ok(self, msg: Any, timeout: float = 10.0) -> None:
        """Sends msg and requires an ack."""
        reply = self.request(msg, timeout)
        if not isinstance(reply, g.Ack):
            raise EmuError(f"{type(msg).__name__} refused: {reply}")

    # ------------------------------------------------------------ protocol steps
    def hello(self) -> g.Info:
        info = self.request(g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT))
        if not isinstance(info, g.Info):
            raise EmuError(f"hello answered with {info}")
        return info

    def push_table(self, bases: Sequence[int], edges: Sequence[tuple[int, int, float]],
                   tick_period_us: int = 75000) -> int:
        blob = table_blob.encode_table(self.modules, tick_period_us, list(bases), list(edges))
        h = table_blob.table_hash(blob)
        self.ok(g.TableBegin(total_len=len(blob), hash=h))
        for off in range(0, len(blob), g.MAX_CHUNK):
            self.ok(g.TableChunk(offset=off, data=blob[off:off + g.MAX_CHUNK]))
        self.ok(g.TableCommit(hash=h))
        return h

    def start(self) -> None:
        self.ok(g.RunControl(op=g.RunOp.start))

    def step(self, ticks: int, timeout: float = 120.0) -> None:
        self.ok(g.SimStep(ticks=ticks), timeout)

    def close(self) -> int:
        if self.proc.stdin and not self.proc.stdin.closed:
            try:
                self.proc.stdin.close()
            except BrokenPipeError:
                pass
        try:
            return self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise EmuError("emulator did not exit after stdin closed") from None

    def __enter__(self) -> EmuClient:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.alive():
            try:
                self.close()
            except EmuError:
                pass

    # ------------------------------------------------------------ telemetry as arrays
    def angles(self) -> np.ndarray:
        """Telemetry angles in radians, shape (ticks, nodes)."""
        with self._lock:
            a = np.array([t.angle for t in self.telemetry], dtype=np.float64)
        return a * (2 * math.pi / g.ANGLE_COUNTS)

    def comparators(self) -> np.ndarray:
        with self._lock:
            return np.array([t.cmp for t in self.telemetry], dtype=np.int64)

    def flags(self) -> np.ndarray:
        with self._lock:
            return np.array([t.node_flags for t in self.telemetry], dtype=np.int64)


def complete_subgraph_edges(modules: int, k: float) -> list[tuple[int, int, float]]:
    """All-to-all edges inside the left (even nodes) and right (odd nodes) subgraphs, weight k/N."""
    w = k / modules
    edges = []
    for side in (0, 1):
        for i in range(modules):
            for j in range(modules):
                if i != j:
                    edges.append((2 * j + side, 2 * i + side, w))
    return edges


def order_r(theta: np.ndarray) -> np.ndarray:
    """Order parameter r of each row of angles (radians)."""
    return np.abs(np.exp(1j * theta).mean(axis=-1))


def mean_phase(theta: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * theta).mean(axis=-1))


def wrap_pi(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi
