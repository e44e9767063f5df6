"""Bad input on the serial link never crashes the emulator, and it keeps
answering afterwards; stdout carries protocol frames only."""
from __future__ import annotations

import random
import subprocess

from emu_client import EmuClient, complete_subgraph_edges, emulator_path
from syncgraph.proto import framing
from syncgraph.proto import generated as g


def good_hello_frame(seq: int) -> bytes:
    return framing.encode_frame(g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT), seq)


def test_random_bytes_and_truncated_frames_never_crash_it() -> None:
    rnd = random.Random(1234)
    with EmuClient(modules=3) as c:
        assert c.hello().role == g.Role.emulator
        garbage = []
        for _ in range(200):
            garbage.append(bytes(rnd.randrange(256) for _ in range(rnd.randrange(1, 300))))
        garbage.append(bytes(rnd.randrange(1, 256) for _ in range(5000)))  # oversize, no delimiter
        garbage.append(b"\x00" * 100)
        for i in range(50):  # truncated frames: a prefix of a good frame, then a delimiter
            f = good_hello_frame(1000 + i)
            garbage.append(f[: rnd.randrange(1, len(f) - 1)] + b"\x00")
        for i in range(20):  # one flipped bit (bad CRC or COBS)
            f = bytearray(good_hello_frame(2000 + i))
            pos = rnd.randrange(len(f) - 1)
            f[pos] ^= 1 << rnd.randrange(8)
            garbage.append(bytes(f) + b"\x00")
        # unknown message id, and a valid frame of a device-to-host message
        garbage.append(framing.encode_raw_frame(0x7E, 5, b"\x01\x02"))
        garbage.append(framing.encode_frame(g.Ack(), 6))
        for chunk in garbage:
            c.write(chunk)
        c.write(b"\x00")  # resynchronise
        info = c.hello()
        assert info.role == g.Role.emulator
        assert c.alive()
        # and it still works as a device: a table, a start, ticks with telemetry
        c.push_table([1000] * 6, complete_subgraph_edges(3, 100))
        c.start()
        c.step(20)
        assert len(c.telemetry) == 20
        stats = c.request(g.GetStats())
        assert isinstance(stats, g.Stats)
        assert stats.counters[g.Stat.serial_errors] > 0  # it saw the garbage and counted it
    assert c.proc.returncode == 0


def test_stdout_carries_nothing_but_frames() -> None:
    p = subprocess.run([str(emulator_path()), "--modules", "2", "--stdio"], input=good_hello_frame(1),
                       capture_output=True, timeout=20)
    assert p.returncode == 0
    frames = framing.FrameDecoder().feed(p.stdout)
    assert len(frames) == 1 and isinstance(frames[0], framing.Frame), p.stdout
    assert isinstance(frames[0].message, g.Info)
    assert b"syncgraph-emu" in p.stderr  # diagnostics go to stderr


def test_bad_command_line_is_refused_with_a_message() -> None:
    p = subprocess.run([str(emulator_path()), "--modules", "99", "--stdio"], capture_output=True, timeout=20)
    assert p.returncode == 2
    assert b"--modules" in p.stderr
    assert p.stdout == b""
