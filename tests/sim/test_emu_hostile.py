"""Hostile clients cannot stall the emulator: small variants of
hostile_campaign.py against the real binary on 127.0.0.1. Each asserts that
a valid hello is answered afterwards, that memory stays bounded, and that
SIGTERM ends the process; the timings are the campaign's to report."""
from __future__ import annotations

import signal
import socket
import subprocess
import threading
import time

import pytest
import serial

import hostile_campaign as hc
from emu_client import emulator_path

# Well above what the emulator needs (a few MB), far below what an unbounded
# buffer would reach after the floods below.
RSS_CAP_KB = 40 * 1024
SCALE = 0.05


def run(name: str) -> dict:
    return hc.run_case(name, SCALE, modules=3)


@pytest.mark.parametrize("name", ["random_bytes", "64mb_without_delimiter"])
def test_junk_on_the_line_then_hello_is_answered(name: str) -> None:
    r = run(name)
    assert r["sent_bytes"] > 0
    assert r["hello_answered"], r
    assert r["peak_rss_kb"] < RSS_CAP_KB, r
    assert r["exit_code"] == 0


def test_input_without_delimiter_does_not_grow_memory() -> None:
    # four times the flood, the same peak: input is bounded, not buffered
    small = hc.run_case("64mb_without_delimiter", SCALE, modules=3)
    large = hc.run_case("64mb_without_delimiter", 4 * SCALE, modules=3)
    assert small["hello_answered"] and large["hello_answered"]
    assert large["peak_rss_kb"] < small["peak_rss_kb"] + 2048, (small, large)


@pytest.mark.parametrize("name", ["flood_without_reading_then_half_close", "flood_and_stay",
                                  "flood_and_stay_realtime", "endless_steps_and_stay"])
def test_a_client_that_does_not_read_is_let_go_and_the_next_one_served(name: str) -> None:
    r = run(name)
    assert r["hello_answered"], r
    assert r["alive"], r
    assert r["peak_rss_kb"] < RSS_CAP_KB, r
    assert r["exit_code"] == 0


def test_a_second_client_is_refused_with_a_message_and_the_first_kept() -> None:
    r = run("second_client_refused")
    assert not r["second_answered"]
    assert r["second_told"] and "another client" in r["second_told"]
    assert r["first_still_served"]


def test_connect_disconnect_storm_leaves_it_serving() -> None:
    r = run("connect_disconnect_storm")
    assert r["hello_answered"], r
    assert r["exit_code"] == 0


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_signal_ends_it_while_a_client_floods_without_reading(sig: int) -> None:
    with hc.Emulator(modules=3) as emu:
        s = socket.create_connection(emu.address)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        s.sendall(hc.framing.encode_frame(hc.g.SimStep(ticks=0xFFFFFFFF), 1))
        s.shutdown(socket.SHUT_WR)  # the case that used to spin: half-closed, output full
        time.sleep(0.2)
        emu.proc.send_signal(sig)
        try:
            rc = emu.proc.wait(10)
        finally:
            s.close()
        assert rc == 0


def test_stdio_host_that_stops_reading_does_not_hang_the_emulator() -> None:
    # stdout is a pipe nobody reads: lockstep waits for the reader, then lets it go
    p = subprocess.Popen([str(emulator_path()), "--modules", "3", "--stdio"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    try:
        assert p.stdin is not None
        p.stdin.write(hc.framing.encode_frame(hc.g.SimStep(ticks=0xFFFFFFFF), 1))
        p.stdin.flush()
        assert p.wait(20) == 0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_a_pty_reader_that_stops_reading_does_not_end_the_emulator() -> None:
    p = subprocess.Popen([str(emulator_path()), "--modules", "2", "--pty"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(iter(p.stderr.readline, "")), daemon=True).start()
    try:
        assert p.stdout is not None
        path = p.stdout.readline().strip()
        with serial.Serial(path, 115200, timeout=0.2) as port:
            port.write(hc.framing.encode_frame(hc.g.SimStep(ticks=0xFFFFFFFF), 1))
            port.flush()
            # reads nothing: lockstep waits for it, then gives up on it
            deadline = time.monotonic() + 30
            while not any("stopped reading" in ln for ln in lines) and time.monotonic() < deadline:
                time.sleep(0.05)
        assert any("stopped reading" in ln for ln in lines), lines
        with serial.Serial(path, 115200, timeout=0.2) as port:
            port.write(b"\x00" + hc.hello_frame(7))
            dec = hc.framing.FrameDecoder()
            deadline = time.monotonic() + 10
            info = None
            while info is None and time.monotonic() < deadline:
                for f in dec.feed(port.read(4096)):
                    if isinstance(f, hc.framing.Frame) and isinstance(f.message, hc.g.Info) and f.seq == 7:
                        info = f.message
        assert info is not None
        assert p.poll() is None
    finally:
        p.terminate()
        p.wait(10)
