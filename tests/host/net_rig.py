"""Network rigs for host reliability tests: servers on 127.0.0.1 that observe what the host sends,
a TCP proxy that can be cut and restored, and the emulator as a TCP server.

Used by tests/reliability/test_host_*.py and host_campaign.py; everything binds to
127.0.0.1 only and is stopped by its ``close()`` (or ``with``).
"""

from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

sys.path.insert(0, str(Path(__file__).parent))

REPO = Path(__file__).resolve().parents[2]
EMU = REPO / "build" / "sim_harness" / "syncgraph-emu"


def _listen(port: int = 0) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", port))
    s.listen(8)
    return s


class CountingServer:
    """Accepts connections and counts every byte received; answers with ``answer(data)`` if given.

    Attributes:
        connections: connections accepted so far.
        received: bytes received, all connections together.
    """

    def __init__(self, answer: Callable[[bytes], bytes] | None = None,
                 make_answer: Callable[[], Callable[[bytes], bytes]] | None = None) -> None:
        self._sock = _listen()
        self.port = self._sock.getsockname()[1]
        self.url = f"socket://127.0.0.1:{self.port}"
        self.connections = 0
        self.received = bytearray()
        self._answer = answer
        self._make_answer = make_answer
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop:
            r, _, _ = select.select([self._sock], [], [], 0.05)
            if not r:
                continue
            c, _ = self._sock.accept()
            self.connections += 1
            answer = self._make_answer() if self._make_answer else self._answer
            threading.Thread(target=self._serve, args=(c, answer), daemon=True).start()

    def _serve(self, c: socket.socket, answer: Callable[[bytes], bytes] | None) -> None:
        with c:
            while not self._stop:
                r, _, _ = select.select([c], [], [], 0.05)
                if not r:
                    continue
                try:
                    data = c.recv(65536)
                except OSError:
                    return
                if not data:
                    return
                self.received += data
                if answer is not None:
                    out = answer(data)
                    if out:
                        c.sendall(out)

    def close(self) -> None:
        self._stop = True
        self._thread.join(2)
        self._sock.close()

    def __enter__(self) -> "CountingServer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def fake_device_server(**fake_kwargs: Any) -> CountingServer:
    """A CountingServer where each connection talks to a fresh FakeDevice(**fake_kwargs)."""
    from fake_device import FakeDevice

    def make() -> Callable[[bytes], bytes]:
        fake = FakeDevice(**fake_kwargs)

        def answer(data: bytes) -> bytes:
            fake.write(data)
            return fake.read(len(fake._out))  # noqa: SLF001

        return answer

    return CountingServer(make_answer=make)


class TcpProxy:
    """Forwards 127.0.0.1:``port`` to 127.0.0.1:``target``; :meth:`cut` drops everything and refuses
    new connections, :meth:`restore` listens again on the same port.

    Attributes:
        delivered: every byte forwarded towards the client, per connection, in order.
    """

    def __init__(self, target: int, port: int = 0) -> None:
        self.target = target
        self._sock: socket.socket | None = _listen(port)
        self.port = self._sock.getsockname()[1]
        self.url = f"socket://127.0.0.1:{self.port}"
        self.delivered: list[bytearray] = []
        self._pairs: list[tuple[socket.socket, socket.socket, bytearray]] = []
        self._lock = threading.Lock()
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop:
            socks: list[socket.socket] = []
            with self._lock:
                if self._sock is not None:
                    socks.append(self._sock)
                for a, b, _ in self._pairs:
                    socks += [a, b]
            if not socks:
                time.sleep(0.01)
                continue
            try:
                r, _, _ = select.select(socks, [], [], 0.02)
            except (OSError, ValueError):
                continue  # a socket was closed by cut() meanwhile
            for s in r:
                self._readable(s)

    def _readable(self, s: socket.socket) -> None:
        with self._lock:
            if s is self._sock:
                try:
                    client, _ = s.accept()
                except OSError:
                    return
                try:
                    upstream = socket.create_connection(("127.0.0.1", self.target), timeout=2)
                except OSError:  # nothing behind the proxy (the device is rebooting): hang up at once
                    client.close()
                    return
                self.delivered.append(bytearray())
                self._pairs.append((client, upstream, self.delivered[-1]))
                return
            for i, (client, upstream, delivered) in enumerate(self._pairs):
                if s is client or s is upstream:
                    other = upstream if s is client else client
                    try:
                        data = s.recv(65536)
                    except OSError:
                        data = b""
                    if not data:
                        self._drop(i)
                        return
                    try:
                        other.sendall(data)
                    except OSError:
                        self._drop(i)
                        return
                    if s is upstream:
                        delivered += data
                    return

    def _drop(self, i: int) -> None:
        for s in self._pairs.pop(i)[:2]:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()

    @property
    def clients(self) -> int:
        """Connections currently forwarded."""
        with self._lock:
            return len(self._pairs)

    def cut(self) -> None:
        """Drop every connection (both sides) and stop listening: the device has vanished."""
        with self._lock:
            while self._pairs:
                self._drop(0)
            if self._sock is not None:
                self._sock.close()
                self._sock = None

    def restore(self) -> None:
        """Listen again on the same port: the device is back."""
        with self._lock:
            if self._sock is None:
                self._sock = _listen(self.port)

    def close(self) -> None:
        self.cut()
        self._stop = True
        self._thread.join(2)

    def __enter__(self) -> "TcpProxy":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Emulator:
    """``syncgraph-emu --tcp PORT`` (or ``--pty``) as a child process; restartable on the same port."""

    def __init__(self, *args: str, mode: str = "tcp", port: int = 0) -> None:
        self.args = list(args)
        self.mode = mode
        self.port = port
        self.endpoint = ""
        self.proc: subprocess.Popen[bytes] | None = None
        self.start()

    def start(self) -> None:
        """Start (again); a tcp emulator keeps its port across restarts."""
        io = ["--tcp", str(self.port)] if self.mode == "tcp" else ["--pty"]
        self.proc = subprocess.Popen([str(EMU), *self.args, *io], stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, start_new_session=True)
        assert self.proc.stdout is not None
        r, _, _ = select.select([self.proc.stdout], [], [], 10)
        line = self.proc.stdout.readline().decode().strip() if r else ""
        if not line:
            self.kill()
            raise RuntimeError(f"syncgraph-emu {' '.join(self.args)} printed no endpoint")
        self.endpoint = line
        if self.mode == "tcp":
            self.port = int(line.rsplit(":", 1)[1])

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.port}" if self.mode == "tcp" else self.endpoint

    def kill(self) -> None:
        """SIGKILL: a device reset as abrupt as a power cut."""
        if self.proc is not None and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait(5)
        self.proc = None

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.kill()
        self.proc = None

    def __enter__(self) -> "Emulator":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def emulator_built() -> bool:
    return EMU.is_file() and os.access(EMU, os.X_OK)
