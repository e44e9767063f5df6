"""Fuzzing the host side: the serial frame decoder and the session's receive path under garbage.

Properties:
* random bytes, fed in any split, never raise and never yield a valid frame;
* garbage bursts between good frames lose at most one good frame per burst, and
  every frame that comes out is one that was sent, in order;
* every message id with a valid CRC and a random payload decodes or is rejected, never raises;
* the host session (Connection) fed garbage raises nothing, counts no frame, keeps no
  telemetry and invents no reply.
"""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from syncgraph.proto import generated as g
from syncgraph.proto.framing import Frame, FrameDecoder, FrameError, encode_frame, encode_raw_frame
from syncgraph.session.connection import Connection

SETTINGS = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def feed_split(data: bytes, cuts: list[int]) -> list:
    dec = FrameDecoder()
    out: list = []
    pos = 0
    for c in sorted(c % (len(data) + 1) for c in cuts) + [len(data)]:
        out += dec.feed(data[pos:c])
        pos = c
    return out


@SETTINGS
@given(st.binary(max_size=4000), st.lists(st.integers(0, 10**6), max_size=8))
def test_random_bytes_never_raise_and_never_give_a_frame(data: bytes, cuts: list[int]) -> None:
    items = feed_split(data, cuts)
    assert all(isinstance(i, FrameError) for i in items)
    # Splitting the stream differently changes nothing.
    assert [(i.status, i.msg_id) for i in items] == [(i.status, i.msg_id) for i in FrameDecoder().feed(data)]


TELEMETRY = g.Telemetry(tick=5, time_us=375000, table_hash=0xDEADBEEF, state=1, angle=(1, 2, 3, 4),
                        cmp=(1000, 900, 1100, 0), node_flags=(1, 1, 1, 0), r_left=100, psi_left=200,
                        r_right=300, psi_right=400)
MESSAGES = [TELEMETRY, g.Ack(), g.Nack(status=g.Status.bad_state, detail=3, reason="nope"),
            g.Log(level=1, text="hello\x00world")] if hasattr(g, "Log") else [TELEMETRY, g.Ack()]
GOOD = [encode_frame(m, seq) for seq, m in enumerate(MESSAGES)]


@SETTINGS
@given(st.lists(st.tuples(st.integers(0, len(GOOD) - 1), st.binary(max_size=60)), min_size=1, max_size=30))
def test_garbage_bursts_lose_at_most_one_frame_each_and_add_none(plan: list[tuple[int, bytes]]) -> None:
    stream = bytearray()
    sent: list[bytes] = []
    bursts = 0
    for which, junk in plan:
        if junk:
            bursts += 1
            stream += junk
        stream += GOOD[which]
        sent.append(GOOD[which])
    got = [i for i in FrameDecoder().feed(bytes(stream)) if isinstance(i, Frame)]
    assert len(got) >= len(sent) - bursts
    # Every frame out is a sent one, in order (a subsequence of what was sent).
    it = iter(sent)
    for f in got:
        raw = encode_raw_frame(f.msg_id, f.seq, f.payload)
        assert any(raw == s for s in it), "a frame came out that was never sent"


@SETTINGS
@given(st.sampled_from(sorted(g.SERIAL_MESSAGES)), st.binary(max_size=g.MAX_SERIAL_PAYLOAD),
       st.integers(0, 0xFFFF))
def test_every_message_with_a_valid_crc_and_random_payload_decodes_or_is_rejected(msg_id: int, payload: bytes,
                                                                                   seq: int) -> None:
    items = FrameDecoder().feed(encode_raw_frame(msg_id, seq, payload))
    assert len(items) == 1 and isinstance(items[0], (Frame, FrameError))
    if isinstance(items[0], Frame):  # it decoded: then it re-encodes to the same payload
        assert items[0].message.encode() == payload


class GarbagePort:
    """A pyserial-like port that hands out ``data`` and swallows writes."""

    def __init__(self, data: bytes) -> None:
        self.data = bytearray(data)
        self.port = "garbage://"
        self.timeout = 0.0

    @property
    def in_waiting(self) -> int:
        return len(self.data)

    def read(self, size: int = 1) -> bytes:
        out = bytes(self.data[:size])
        del self.data[:size]
        return out

    def write(self, data: bytes) -> int:
        return len(data)

    def flush(self) -> None:
        pass


@SETTINGS
@given(st.binary(max_size=3000))
def test_the_session_ignores_garbage(data: bytes) -> None:
    conn = Connection(GarbagePort(data), timeout_s=0.05, retries=0)  # type: ignore[arg-type]
    while conn.port.data:  # type: ignore[attr-defined]
        conn.pump(0.0)
    assert conn.frames_rx == 0 and conn.telemetry_rx == 0
    assert conn.events.telemetry == [] and conn._replies == {}  # noqa: SLF001


@SETTINGS
@given(st.lists(st.binary(max_size=40), min_size=1, max_size=20))
def test_the_session_counts_exactly_the_good_telemetry_between_garbage(junks: list[bytes]) -> None:
    stream = bytearray()
    for j in junks:
        stream += j + b"\x00" + encode_frame(TELEMETRY, 1)  # delimited junk: no good frame may be lost
    conn = Connection(GarbagePort(bytes(stream)), timeout_s=0.05, retries=0)  # type: ignore[arg-type]
    while conn.port.data:  # type: ignore[attr-defined]
        conn.pump(0.0)
    assert conn.telemetry_rx == len(junks) == len(conn.events.telemetry)
