"""Request/reply over a framed byte stream: sequence numbers, deadlines, retries, events.

Single-threaded on purpose: every read happens inside :meth:`Connection.pump`,
called while waiting for a reply or while waiting in device time, so events
(telemetry, learner decisions, logs) are collected in arrival order without
locks, and a sglog sees exactly the bytes in the order they came.

What a peer can make this side hold is bounded whatever it sends: one read of
at most :data:`READ_CHUNK` bytes, one unfinished frame of at most
:data:`~syncgraph.proto.framing.MAX_PENDING` bytes (a longer run without 0x00 is
dropped up to its delimiter, counted, and noted in the sink instead of logged),
and one reply: only the reply to the request being waited for is kept. Secret
fields of outgoing frames (the network key in ``provision``) are zeroed in the
copy a sink receives, so a recording never holds them.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import serial

from syncgraph.errors import DeviceError, DeviceLost, DeviceTimeout
from syncgraph.proto import generated as g
from syncgraph.proto.framing import FrameSplitter, Overlong, decode_chunk, encode_frame


class FrameSink(Protocol):
    """Receives every raw frame (including its 0x00) with direction and host time.

    A sink may also have ``mark(t_ns, record: dict)`` for host notes such as a link gap.
    """

    def frame(self, direction: int, t_ns: int, raw: bytes) -> None: ...


RX, TX, MARK = 0, 1, 2
"""Directions in a frame log: from the device, to the device, a host note (JSON, e.g. a gap)."""

IDEMPOTENT = g.IDEMPOTENT_REQUESTS
"""Requests that are safe to send again when a reply is lost (the schema marks them)."""


READ_CHUNK = 65536
"""Most bytes one :meth:`Connection.pump` takes from the port, however many are waiting."""

SECRET_FIELDS = ("key",)
"""Fields of outgoing messages that no sink may see (zeroed in the logged copy)."""


def redacted(msg: Any) -> tuple[Any, list[str]]:
    """``msg`` with every secret field zeroed, and the names of the fields that were."""
    names = [f.name for f in dataclasses.fields(msg)
             if f.name in SECRET_FIELDS and isinstance(getattr(msg, f.name), bytes)] \
        if dataclasses.is_dataclass(msg) else []
    if not names:
        return msg, []
    blank = {n: bytes(len(getattr(msg, n))) for n in names}
    return dataclasses.replace(msg, **blank), names


def status_name(code: int) -> str:
    """Schema name of a status code (``table_bad_node``), or the number if unknown."""
    try:
        return g.Status(code).name
    except ValueError:
        return f"status {code}"


@dataclass
class Events:
    """Device events collected since the last :meth:`Connection.take_events`.

    ``gaps`` are link losses (dicts, see :meth:`syncgraph.session.device.Device.run_for`)
    with ``after_sample``: how many of ``telemetry`` had arrived before the loss.
    """

    telemetry: list[bytes] = field(default_factory=list)
    telemetry_rx_s: list[float] = field(default_factory=list)
    learner: list[Any] = field(default_factory=list)
    logs: list[Any] = field(default_factory=list)
    frame_errors: int = 0
    gaps: list[dict[str, Any]] = field(default_factory=list)


@dataclass(frozen=True)
class Rejected:
    """A reply-shaped frame with a good CRC that this host could not accept (e.g. another
    protocol version), kept so the request waiting for its seq fails at once instead of
    timing out; its bytes are in :attr:`Connection.last_bad_raw`."""

    error: Any


class Connection:
    """Framed request/reply on a pyserial port.

    Args:
        port: an open pyserial port (short read timeout).
        timeout_s: how long a request waits for its reply with no byte arriving.
        retries: extra attempts for idempotent requests after a timeout.
        sink: optional raw-frame log (a :class:`~syncgraph.recording.sglog.SglogWriter`).
    """

    def __init__(self, port: serial.SerialBase, *, timeout_s: float = 1.0, retries: int = 2,
                 sink: FrameSink | None = None) -> None:
        self.port = port
        self.timeout_s = timeout_s
        self.retries = retries
        self.sink = sink
        self.events = Events()
        self.on_event: Callable[[Any], None] | None = None
        self._splitter = FrameSplitter()
        self._seq = 0
        self._awaiting: int | None = None
        self._replies: dict[int, Any] = {}
        self.bytes_rx = 0
        self.frames_rx = 0
        self.telemetry_rx = 0
        """Good telemetry frames since this connection was made (across reconnects)."""
        self.frame_errors = 0
        """Frames rejected by the decoder since this connection was made."""
        self.overlong_runs = 0
        """Runs longer than any frame (no 0x00) dropped since this connection was made."""
        self.overlong_bytes = 0
        """Bytes in those runs."""
        self.stale_replies = 0
        """Replies (or rejected reply-shaped frames) for no request being waited for, dropped."""
        self.telemetry_at_reply = 0
        """:attr:`telemetry_rx` when the last reply arrived: compare with a device counter in that reply."""
        self.last_frame_error: Any = None
        self.last_bad_raw: bytes | None = None
        self.last_rx_monotonic = time.monotonic()
        self.lost: str | None = None
        self.partial_dropped = 0
        """Bytes of a frame cut by the last loss (logged as one undecodable RX record)."""
        self._rejected: dict[int, Rejected] = {}

    @property
    def peak_pending(self) -> int:
        """Most bytes ever held for an unfinished frame on the current port (at most MAX_PENDING)."""
        return self._splitter.peak_pending

    def attach(self, port: serial.SerialBase) -> None:
        """Continue on a new port (after a reconnect): fresh decoder state, events and counters kept."""
        self.port = port
        self._splitter = FrameSplitter()
        self._replies.clear()
        self._rejected.clear()
        self.lost = None
        self.last_rx_monotonic = time.monotonic()

    def mark(self, record: dict[str, Any]) -> None:
        """Write a host note (e.g. ``{"type": "gap", ...}``) to the sink, if it takes notes."""
        mark = getattr(self.sink, "mark", None)
        if mark is not None:
            mark(time.time_ns(), record)

    # ---------------------------------------------------------------- sending
    def next_seq(self) -> int:
        """A fresh request sequence number (u16, wraps)."""
        self._seq = (self._seq + 1) & 0xFFFF
        return self._seq

    def send(self, msg: Any, seq: int) -> None:
        """Write one request frame (the sink gets it with secret fields zeroed, and a note saying so)."""
        raw = encode_frame(msg, seq)
        if self.sink is not None:
            shown, hidden = redacted(msg)
            if hidden:
                self.mark({"type": "redacted", "message": msg.NAME, "seq": seq, "fields": hidden})
                self.sink.frame(TX, time.time_ns(), encode_frame(shown, seq))
            else:
                self.sink.frame(TX, time.time_ns(), raw)
        try:
            self.port.write(raw)
            self.port.flush()
        except (serial.SerialException, OSError) as e:
            raise self._lost(f"write failed: {e}") from None

    def _lost(self, why: str) -> DeviceLost:
        self.lost = why
        self.partial_dropped = self._splitter.pending
        partial = self._splitter.take_partial()
        if partial and self.sink is not None:
            # The bytes of a frame cut by the loss: logged too, so the log holds every byte received.
            self.sink.frame(RX, time.time_ns(), partial)
        return DeviceLost(f"device lost ({getattr(self.port, 'port', None) or 'link'}): {why}")

    # ---------------------------------------------------------------- receiving
    def pump(self, wait_s: float) -> int:
        """Read what arrives within ``wait_s`` (at least one poll), dispatch it; return bytes read."""
        if self.lost:
            raise DeviceLost(f"device lost: {self.lost}")
        failure: Exception | None = None
        data = bytearray()
        try:
            n = self.port.in_waiting
            if wait_s > 0 or n > 0:
                data += self.port.read(min(max(n, 1), READ_CHUNK))
            while data and len(data) < READ_CHUNK and (more := self.port.in_waiting):
                data += self.port.read(min(more, READ_CHUNK - len(data)))
        except (serial.SerialException, OSError) as e:
            failure = e  # bytes read before the failure are still dispatched (and logged) below
        if data:
            self.last_rx_monotonic = time.monotonic()
            self._ingest(data)
        if failure is not None:
            raise self._lost(f"read failed: {failure}") from None
        return len(data)

    def _ingest(self, data: bytes | bytearray) -> None:
        self.bytes_rx += len(data)
        now_ns = time.time_ns()
        for raw in self._splitter.feed(data):
            if isinstance(raw, Overlong):
                self.overlong_runs += 1
                self.overlong_bytes += raw.dropped
                self._count_error(raw.error())
                # A note, not the bytes: a peer must not be able to fill the log with junk.
                self.mark({"type": "overlong", "bytes": raw.dropped})
                continue
            if self.sink is not None:
                self.sink.frame(RX, now_ns, raw)
            if len(raw) > 1 and not self._dispatch(decode_chunk(raw[:-1]), now_ns):
                self.last_bad_raw = raw

    def _count_error(self, item: Any) -> None:
        self.events.frame_errors += 1
        self.frame_errors += 1
        self.last_frame_error = item

    def _dispatch(self, item: Any, now_ns: int) -> bool:
        """Route one decoded frame; False if it was a frame error."""
        msg_id = getattr(item, "msg_id", None)
        cls = g.SERIAL_MESSAGES.get(msg_id) if msg_id is not None else None
        if cls is None or not hasattr(item, "payload"):
            self._count_error(item)
            seq = getattr(item, "seq", None)
            if seq is not None and (cls is None or cls.KIND == "reply"):
                # CRC good, so seq is trustworthy: the request waiting for it can fail now, not time out.
                self._keep_reply(self._rejected, seq, Rejected(item))
            return False
        self.frames_rx += 1
        if cls is g.Telemetry:
            # Kept raw: decoded in bulk by the numpy fast path when a recording is built.
            self.telemetry_rx += 1
            self.events.telemetry.append(bytes(item.payload))
            self.events.telemetry_rx_s.append(now_ns / 1e9)
            return True
        msg = _message(item, cls)
        if msg is None:
            return False
        if cls.KIND == "event":
            if cls is g.LearnerEvent:
                self.events.learner.append(msg)
            elif cls is g.Log:
                self.events.logs.append(msg)
            if self.on_event is not None:
                self.on_event(msg)
        elif self._keep_reply(self._replies, item.seq, msg):
            self.telemetry_at_reply = self.telemetry_rx
        return True

    def _keep_reply(self, into: dict[int, Any], seq: int, reply: Any) -> bool:
        """Keep a reply only for the request being waited for: a peer sending replies for every
        seq (or a late answer to an attempt given up on) must not pile them up."""
        if seq != self._awaiting:
            self.stale_replies += 1
            return False
        into[seq] = reply
        return True

    def take_events(self) -> Events:
        """Hand over the events collected so far and start a new collection."""
        ev, self.events = self.events, Events()
        return ev

    # ---------------------------------------------------------------- requests
    def request(self, msg: Any, expect: type | None = None, *, timeout_s: float | None = None,
                retries: int | None = None, idle: bool = False) -> Any:
        """Send ``msg`` and return its reply (``expect``, else an Ack).

        The timeout counts from the send; with ``idle=True`` it counts from the
        last byte received instead (for sim_step, whose telemetry flows until its ack).

        Raises:
            DeviceError: the device answered NACK (status name, detail and reason in the message).
            DeviceTimeout: no reply within the idle timeout, after retries for idempotent requests.
            DeviceLost: the link failed.
        """
        name = msg.NAME
        expect = expect or g.Ack
        tries = 1 + ((self.retries if retries is None else retries) if name in IDEMPOTENT else 0)
        limit = self.timeout_s if timeout_s is None else timeout_s
        for _attempt in range(tries):
            seq = self.next_seq()
            self._awaiting = seq
            try:
                self.send(msg, seq)
                reply = self._wait(seq, limit, idle)
            finally:
                self._awaiting = None
            if reply is None:
                continue
            if isinstance(reply, Rejected):
                err = reply.error
                raise DeviceError(name, f"device answered {name} with a frame this host cannot accept: "
                                        f"{getattr(err.status, 'name', err.status)}: {err.reason}",
                                  status=getattr(err.status, "name", str(err.status)), reason=err.reason)
            if isinstance(reply, g.Nack):
                status = status_name(int(reply.status))
                detail = None if reply.detail == 0xFFFF else int(reply.detail)
                where = f" (item {detail})" if detail is not None else ""
                raise DeviceError(name, f"device rejected {name}: {status}{where}: {reply.reason or 'no reason'}",
                                  status=status, detail=detail, reason=reply.reason)
            if not isinstance(reply, expect):
                raise DeviceError(name, f"device answered {name} with {type(reply).NAME}, expected {expect.NAME}")
            return reply
        raise DeviceTimeout(name, f"no reply to {name} from {getattr(self.port, 'port', 'device')} within "
                                  f"{limit:g} s ({tries} attempt{'s' if tries > 1 else ''}); is the device "
                                  "connected, powered and running syncgraph firmware?", status="timeout")

    def _wait(self, seq: int, limit_s: float, idle: bool) -> Any:
        """Pump until the reply to ``seq`` arrives or the time limit passes."""
        last = time.monotonic()
        self._rejected.pop(seq, None)
        while True:
            if seq in self._replies:
                return self._replies.pop(seq)
            if seq in self._rejected:
                return self._rejected.pop(seq)
            if self.pump(0.02) and idle:
                last = time.monotonic()
            elif time.monotonic() - last > limit_s:
                self._replies.pop(seq, None)
                return None


def _message(item: Any, cls: type) -> Any:
    """The decoded message of a frame (decoding here if the decoder did not)."""
    msg = getattr(item, "message", None)
    if msg is not None:
        return msg
    try:
        return cls.decode(bytes(item.payload))
    except Exception:
        return None
