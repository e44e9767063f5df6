"""Hostile clients against the real emulator binary over TCP on 127.0.0.1.

Each case starts a fresh ``syncgraph-emu --tcp 0``, attacks it, then measures
the time until a valid ``hello`` is answered (on the attacking connection
where it can still speak, else by a new client) and the emulator's peak RSS
(VmHWM). Then it sends SIGTERM and measures how long the emulator takes to
exit. Run it directly for the full-size campaign; it prints one JSON object:

    .venv/bin/python tests/sim/hostile_campaign.py [--scale 1.0] [--modules 9]

The pytest variants (test_emu_hostile.py) run the same cases at a small scale
and assert the behaviour, not the timings.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from emu_client import emulator_path  # noqa: E402
from syncgraph.proto import framing  # noqa: E402
from syncgraph.proto import generated as g  # noqa: E402

MB = 1 << 20


def hello_frame(seq: int) -> bytes:
    return framing.encode_frame(g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT), seq)


class Emulator:
    """One emulator process listening on a free port of 127.0.0.1."""

    def __init__(self, *args: str, modules: int = 9) -> None:
        self.proc = subprocess.Popen([str(emulator_path()), "--modules", str(modules), *args, "--tcp", "0"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline().strip()
        if not line:
            err = self.proc.stderr.read() if self.proc.stderr else ""
            raise RuntimeError(f"the emulator printed no endpoint: {err}")
        host, port = line.rsplit(":", 1)
        self.address = (host, int(port))

    def peak_rss_kb(self) -> int:
        for line in Path(f"/proc/{self.proc.pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
        raise RuntimeError("no VmHWM in /proc status")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def terminate(self) -> float:
        """Sends SIGTERM; returns the seconds until the process exited (10 s at most, then killed)."""
        t0 = time.monotonic()
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            return float("inf")
        return time.monotonic() - t0

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.alive():
            self.proc.kill()
            self.proc.wait()


def read_until_info(sock: socket.socket, seq: int, deadline: float) -> tuple[bool, list[Any]]:
    """Reads frames until the Info answering seq; returns (answered, the other frames seen)."""
    dec = framing.FrameDecoder()
    others: list[Any] = []
    while time.monotonic() < deadline:
        sock.settimeout(max(0.01, min(0.2, deadline - time.monotonic())))
        try:
            data = sock.recv(1 << 16)
        except (TimeoutError, socket.timeout):
            continue
        except OSError:
            return False, others
        if not data:
            return False, others
        for f in dec.feed(data):
            if isinstance(f, framing.Frame) and isinstance(f.message, g.Info) and f.seq == seq:
                return True, others
            others.append(f)
    return False, others


def hello_on(sock: socket.socket, seq: int, timeout: float = 10.0) -> bool:
    sock.sendall(b"\x00" + hello_frame(seq))
    return read_until_info(sock, seq, time.monotonic() + timeout)[0]


def new_client_hello(address: tuple[str, int], timeout: float = 10.0) -> tuple[float, int]:
    """Connects until a client is served and its hello answered. Returns the
    seconds it took and how many attempts were refused first."""
    t0 = time.monotonic()
    deadline = t0 + timeout
    refused = 0
    seq = 100
    while time.monotonic() < deadline:
        seq += 1
        try:
            with socket.create_connection(address, timeout=1) as s:
                if hello_on(s, seq, timeout=min(2.0, deadline - time.monotonic())):
                    return time.monotonic() - t0, refused
        except OSError:
            pass
        refused += 1
        time.sleep(0.02)
    return float("inf"), refused


def send_for_a_while(sock: socket.socket, data: bytes, total: int) -> int:
    """Sends total bytes in chunks of data; stops early if the emulator closes the connection."""
    sent = 0
    sock.settimeout(10)
    try:
        while sent < total:
            sock.sendall(data)
            sent += len(data)
    except OSError:
        pass
    return sent


# ------------------------------------------------------------------ the cases

def case_random_bytes(emu: Emulator, scale: float) -> dict[str, Any]:
    rnd = random.Random(1)
    chunk = bytes(rnd.randrange(256) for _ in range(1 << 16))
    with socket.create_connection(emu.address) as s:
        sent = send_for_a_while(s, chunk, int(16 * MB * scale))
        t0 = time.monotonic()
        ok = hello_on(s, 1)
        return {"sent_bytes": sent, "hello_answered": ok, "hello_s": time.monotonic() - t0 if ok else None}


def case_no_delimiter(emu: Emulator, scale: float) -> dict[str, Any]:
    chunk = b"\x41" * (1 << 16)
    with socket.create_connection(emu.address) as s:
        sent = send_for_a_while(s, chunk, int(64 * MB * scale))
        t0 = time.monotonic()
        ok = hello_on(s, 1)
        return {"sent_bytes": sent, "hello_answered": ok, "hello_s": time.monotonic() - t0 if ok else None}


def hello_flood(n: int) -> bytes:
    return b"".join(hello_frame(1000 + i % 60000) for i in range(n))


def case_flood_then_half_close(emu: Emulator, scale: float) -> dict[str, Any]:
    flood = hello_flood(4096)
    s = socket.create_connection(emu.address)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # reads nothing and buffers little
        sent = send_for_a_while(s, flood, int(8 * MB * scale))
        try:
            s.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        t, refused = new_client_hello(emu.address)
        return {"sent_bytes": sent, "hello_answered": t != float("inf"), "hello_s": t, "refused_first": refused}
    finally:
        s.close()


def case_flood_and_stay(emu: Emulator, scale: float) -> dict[str, Any]:
    flood = hello_flood(4096)
    s = socket.create_connection(emu.address)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        sent = send_for_a_while(s, flood, int(8 * MB * scale))
        t, refused = new_client_hello(emu.address)
        return {"sent_bytes": sent, "hello_answered": t != float("inf"), "hello_s": t, "refused_first": refused}
    finally:
        s.close()


def case_steps_and_stay(emu: Emulator, scale: float) -> dict[str, Any]:
    """Asks for 2^32-1 lockstep ticks (telemetry without end) and never reads."""
    s = socket.create_connection(emu.address)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        s.sendall(framing.encode_frame(g.SimStep(ticks=0xFFFFFFFF), 1))
        time.sleep(0.5 * scale)
        t, refused = new_client_hello(emu.address)
        return {"hello_answered": t != float("inf"), "hello_s": t, "refused_first": refused}
    finally:
        s.close()


def case_second_client_refused(emu: Emulator, scale: float) -> dict[str, Any]:
    with socket.create_connection(emu.address) as first:
        assert hello_on(first, 1)
        t0 = time.monotonic()
        with socket.create_connection(emu.address, timeout=5) as second:
            second.sendall(hello_frame(2))
            answered, frames = read_until_info(second, 2, time.monotonic() + 5)
        told = [f.message.text for f in frames if isinstance(f, framing.Frame) and isinstance(f.message, g.Log)]
        refused_s = time.monotonic() - t0
        still = hello_on(first, 3)
    return {"second_answered": answered, "second_told": told[0] if told else None, "refused_s": refused_s,
            "first_still_served": still}


def case_connect_storm(emu: Emulator, scale: float) -> dict[str, Any]:
    rnd = random.Random(2)
    n = max(20, int(500 * scale))
    for i in range(n):
        try:
            s = socket.create_connection(emu.address, timeout=2)
        except OSError:
            continue
        if i % 3 == 0:
            try:
                s.sendall(bytes(rnd.randrange(256) for _ in range(rnd.randrange(1, 200))))
            except OSError:
                pass
        if i % 5 == 0:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")  # reset
        s.close()
    t, refused = new_client_hello(emu.address)
    return {"connections": n, "hello_answered": t != float("inf"), "hello_s": t, "refused_first": refused}


CASES: dict[str, tuple[Callable[[Emulator, float], dict[str, Any]], tuple[str, ...]]] = {
    "random_bytes": (case_random_bytes, ()),
    "64mb_without_delimiter": (case_no_delimiter, ()),
    "flood_without_reading_then_half_close": (case_flood_then_half_close, ()),
    "flood_and_stay": (case_flood_and_stay, ()),
    "flood_and_stay_realtime": (case_flood_and_stay, ("--clock", "realtime")),
    "endless_steps_and_stay": (case_steps_and_stay, ()),
    "second_client_refused": (case_second_client_refused, ()),
    "connect_disconnect_storm": (case_connect_storm, ()),
}


def run_case(name: str, scale: float, modules: int) -> dict[str, Any]:
    fn, args = CASES[name]
    with Emulator(*args, modules=modules) as emu:
        result = fn(emu, scale)
        result["peak_rss_kb"] = emu.peak_rss_kb()
        result["alive"] = emu.alive()
        result["sigterm_exit_s"] = emu.terminate()
        result["exit_code"] = emu.proc.returncode
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every flood size (1 = 64 MB run)")
    ap.add_argument("--modules", type=int, default=9)
    ap.add_argument("--case", action="append", choices=sorted(CASES), help="run only these cases")
    a = ap.parse_args(argv)
    results = {name: run_case(name, a.scale, a.modules) for name in (a.case or CASES)}
    print(json.dumps({"scale": a.scale, "modules": a.modules, "criteria": {"hello_s_max": 1.0},
                      "cases": results}, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
