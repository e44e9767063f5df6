"""The host's receive path against hostile peers: it answers, it stays bounded, it notices a hang-up.

Each peer is a child process on 127.0.0.1 (tests/host/hostile_peers.py); the
host side is the real socket:// port and Connection. Bounds are asserted
structurally (bytes held for an unfinished frame, replies kept, traced memory),
never as durations: the campaign script prints the timings.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from hostile_peers import PeerProcess, hello_through  # noqa: E402

from syncgraph.proto import generated as g  # noqa: E402
from syncgraph.proto.framing import MAX_PENDING, FrameSplitter, Overlong, encode_frame  # noqa: E402
from syncgraph.recording.sglog import NOTE, SglogWriter, read_sglog  # noqa: E402
from syncgraph.session.connection import RX  # noqa: E402

MEMORY_CAP = 1 << 20
"""Traced Python memory a hostile exchange may peak at: a 64 KB read, one capped frame, small change."""


class CountingBytes(bytes):
    """bytes that add up how far each search for the delimiter may look."""

    searched = 0

    def find(self, sub, start=0, *rest):  # type: ignore[override]  # noqa: ANN001, ANN002
        CountingBytes.searched += len(self) - start
        return super().find(sub, start, *rest)


def test_the_splitter_searches_each_byte_once_however_the_stream_is_cut() -> None:
    frame = encode_frame(g.Ack(), 3)
    stream = b"\x01" * 5000 + b"\x00" + frame
    sp = FrameSplitter()
    CountingBytes.searched = 0
    out = []
    for i in range(len(stream)):  # a byte at a time: the worst case of the old whole-buffer search
        out += sp.feed(CountingBytes(stream[i:i + 1]))
    assert CountingBytes.searched == len(stream)
    assert out == [Overlong(5000), frame]
    assert sp.peak_pending <= MAX_PENDING and sp.overlong_runs == 1 and sp.dropped_bytes == 5000


def test_a_frame_of_exactly_the_largest_size_is_kept_and_one_byte_more_is_dropped() -> None:
    sp = FrameSplitter()
    biggest = b"\x05" * MAX_PENDING
    assert sp.feed(biggest[:100]) == [] and sp.feed(biggest[100:] + b"\x00") == [biggest + b"\x00"]
    assert sp.peak_pending == MAX_PENDING
    half = b"\x05" * (MAX_PENDING // 2)
    assert sp.feed(half) == [] and sp.feed(half + b"\x05\x05") == [] and sp.pending > MAX_PENDING
    assert sp.feed(b"\x00") == [Overlong(2 * len(half) + 2)]
    assert sp.peak_pending == MAX_PENDING  # the over-long run was never held


@pytest.mark.parametrize("scenario,nbytes", [("no_delimiter", 8 << 20), ("garbage", 2 << 20)])
def test_a_reply_after_megabytes_of_junk_is_processed_with_bounded_memory(scenario: str, nbytes: int) -> None:
    with PeerProcess(scenario, nbytes=nbytes) as peer:
        r = hello_through(peer.url, timeout_s=30.0, trace_memory=True)
    assert r["outcome"] == "reply"
    assert r["bytes_rx"] > nbytes
    assert r["peak_pending_bytes"] <= MAX_PENDING
    assert r["peak_traced_bytes"] < MEMORY_CAP
    if scenario == "no_delimiter":
        assert r["overlong_runs"] == 1 and r["overlong_bytes"] == nbytes


def test_a_flood_of_stray_replies_keeps_at_most_the_awaited_one() -> None:
    with PeerProcess("flood") as peer:
        r = hello_through(peer.url, timeout_s=30.0, trace_memory=True, read_on_s=1.0)
    assert r["outcome"] == "reply"
    assert r["stale_replies"] > 1000 and r["frame_errors"] > 1000
    assert r["replies_kept_most"] <= 1
    assert r["peak_traced_bytes"] < MEMORY_CAP


def test_a_peer_that_half_closes_mid_frame_is_lost_at_once_and_its_bytes_are_logged(tmp_path: Path) -> None:
    log = tmp_path / "half.sglog"
    with PeerProcess("half_close") as peer, SglogWriter(log, {}) as sink:
        r = hello_through(peer.url, timeout_s=60.0, sink=sink)
    assert r["outcome"] == "lost"  # not a timeout: the end of the stream is seen, not waited out
    _, frames = read_sglog(log)
    rx = [f.raw for f in frames if f.direction == RX]
    assert rx and not rx[-1].endswith(b"\x00")  # the cut frame, kept as received


def test_a_silent_peer_gives_a_timeout_not_a_hang() -> None:
    with PeerProcess("silent") as peer:
        r = hello_through(peer.url, timeout_s=0.3)
    assert r["outcome"] == "timeout" and r["bytes_rx"] == 0


def test_an_overlong_run_is_a_note_in_the_log_not_its_bytes(tmp_path: Path) -> None:
    log = tmp_path / "long.sglog"
    with PeerProcess("no_delimiter", nbytes=1 << 20) as peer, SglogWriter(log, {}) as sink:
        r = hello_through(peer.url, timeout_s=30.0, sink=sink)
    assert r["outcome"] == "reply"
    assert log.stat().st_size < 10_000
    _, frames = read_sglog(log)
    notes = [f.note() for f in frames if f.direction == NOTE]
    assert {"type": "overlong", "bytes": 1 << 20} in notes
