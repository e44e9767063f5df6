"""Serial framing and authenticated radio frames (see protocol/SPEC.md).

Serial:  body  = version:u8 | msg_id:u8 | seq:u16 | payload | crc:u32 (LE)
         frame = COBS(body) | 0x00, crc = CRC-32C over everything before it.
Radio:   frame = radio_header | body | tag:u64 LE, tag = SipHash-2-4(key, header | body).

The rules (and the order of checks, hence which error a bad frame gives) are
the same as the firmware's sg::SerialDecoder and sg::radio_open.
"""
from __future__ import annotations

import dataclasses
import hmac
import struct
from dataclasses import dataclass
from typing import Any

import crc32c as _crc32c
from cobs import cobs as _cobs

from . import generated as g
from .errors import ProtocolError
from .generated import Status
from .siphash import siphash24

_HDR = struct.Struct("<BBH")
_CRC = struct.Struct("<I")
_TAG = struct.Struct("<Q")
_MAX_ENCODED = g.MAX_SERIAL_FRAME - 1  # bytes between two delimiters


def crc32c(data: bytes) -> int:
    """CRC-32C (Castagnoli), as on the wire."""
    return _crc32c.crc32c(data)


# ---------------------------------------------------------------- serial
def encode_body(msg_id: int, seq: int, payload: bytes) -> bytes:
    """The unstuffed body: header, payload and CRC."""
    if not 0 <= seq <= 0xFFFF:
        raise ProtocolError(Status.bad_field, f"seq {seq!r} is not in 0..65535")
    if not 0 <= msg_id <= 0xFF:
        raise ProtocolError(Status.bad_field, f"msg_id {msg_id!r} is not in 0..255")
    if len(payload) > g.MAX_SERIAL_PAYLOAD:
        raise ProtocolError(Status.bad_length, f"payload of {len(payload)} bytes, at most {g.MAX_SERIAL_PAYLOAD}")
    head = _HDR.pack(g.PROTOCOL_VERSION, msg_id, seq) + bytes(payload)
    return head + _CRC.pack(crc32c(head))


def encode_raw_frame(msg_id: int, seq: int, payload: bytes) -> bytes:
    """COBS(body) followed by 0x00 for an already-encoded payload."""
    return _cobs.encode(encode_body(msg_id, seq, payload)) + b"\x00"


def encode_frame(msg: Any, seq: int) -> bytes:
    """The serial frame carrying message ``msg`` (a generated dataclass) with ``seq``."""
    if getattr(msg, "LINK", None) != "serial":
        raise ProtocolError(Status.unknown_message, f"{type(msg).__name__} is not a serial message")
    return encode_raw_frame(msg.ID, seq, msg.encode())


@dataclass(frozen=True, slots=True)
class Frame:
    """A frame that passed COBS, length, CRC and version checks and decoded."""

    msg_id: int
    seq: int
    payload: bytes
    message: Any  # the generated dataclass instance


@dataclass(frozen=True, slots=True)
class FrameError:
    """A rejected frame. msg_id and seq are set once the body was trustworthy
    (CRC good), so a device can NACK it with the right seq."""

    status: Status
    reason: str
    msg_id: int | None = None
    seq: int | None = None

    def exception(self) -> ProtocolError:
        return ProtocolError(self.status, self.reason)


def decode_chunk(chunk: bytes) -> Frame | FrameError:
    """Checks one frame's bytes (between delimiters, none of them 0x00)."""
    if len(chunk) > _MAX_ENCODED:
        return FrameError(Status.bad_length, f"frame of {len(chunk)} encoded bytes exceeds {_MAX_ENCODED}")
    try:
        body = _cobs.decode(chunk)
    except _cobs.DecodeError as exc:
        return FrameError(Status.bad_frame, f"COBS: {exc}")
    if len(body) < 8 or len(body) > g.MAX_BODY:
        return FrameError(Status.bad_length, f"body of {len(body)} bytes, must be 8..{g.MAX_BODY}")
    (wire_crc,) = _CRC.unpack_from(body, len(body) - 4)
    crc = crc32c(body[:-4])
    if crc != wire_crc:
        return FrameError(Status.bad_crc, f"CRC-32C 0x{crc:08X} does not match the frame's 0x{wire_crc:08X}")
    version, msg_id, seq = _HDR.unpack_from(body, 0)
    if version != g.PROTOCOL_VERSION:
        return FrameError(Status.bad_version, f"protocol version {version}, this host speaks {g.PROTOCOL_VERSION}",
                          msg_id, seq)
    payload = body[4:-4]
    cls = g.SERIAL_MESSAGES.get(msg_id)
    if cls is None:
        return FrameError(Status.unknown_message, f"no serial message has id 0x{msg_id:02X}", msg_id, seq)
    try:
        message = cls.decode(payload)
    except ProtocolError as exc:
        return FrameError(exc.status, exc.message, msg_id, seq)
    return Frame(msg_id, seq, payload, message)


MAX_PENDING = _MAX_ENCODED
"""Most bytes a receiver keeps of a frame whose 0x00 has not come yet: the encoded
length of the largest valid frame. A longer run cannot become a frame, so keeping
it would only let a peer that never sends 0x00 grow our memory."""


@dataclass(frozen=True, slots=True)
class Overlong:
    """A run of more than :data:`MAX_PENDING` bytes without 0x00, dropped up to its delimiter."""

    dropped: int
    """Bytes thrown away (the delimiter not counted)."""

    def error(self) -> FrameError:
        """The rejection a decoder reports for this run (``bad_length``, as SPEC.md asks)."""
        return FrameError(Status.bad_length, f"{self.dropped} bytes without a 0x00 dropped "
                                             f"(a frame has at most {MAX_PENDING} encoded bytes)")


class FrameSplitter:
    """Cuts a byte stream at every 0x00, in time linear in the bytes fed and memory bounded by ``cap``.

    ``feed`` returns, in order, each complete frame's raw bytes *with* its 0x00
    (an idle delimiter comes out as ``b"\\x00"``) and an :class:`Overlong` for
    every run that outgrew ``cap``. Only the bytes just fed are searched for the
    delimiter, and a frame is copied once when it completes, so a slow trickle
    or a flood without delimiters costs the same per byte as good frames.

    Attributes:
        overlong_runs: runs dropped for want of a delimiter.
        dropped_bytes: bytes in those runs.
        peak_pending: most bytes ever held for an unfinished frame (never above ``cap``).
    """

    def __init__(self, cap: int = MAX_PENDING) -> None:
        self.cap = cap
        self._pending = bytearray()
        self._skipping = False  # inside an over-long run: everything up to the next 0x00 goes
        self._skipped = 0
        self.overlong_runs = 0
        self.dropped_bytes = 0
        self.peak_pending = 0

    @property
    def pending(self) -> int:
        """Bytes received since the last delimiter (kept or, in an over-long run, dropped)."""
        return self._skipped if self._skipping else len(self._pending)

    def feed(self, data: bytes | bytearray | memoryview) -> list[bytes | Overlong]:
        """Take the next bytes of the stream; return what they completed (see the class)."""
        out: list[bytes | Overlong] = []
        if not isinstance(data, (bytes, bytearray)):
            data = bytes(data)
        view = memoryview(data)
        start, n = 0, len(view)
        while start < n:
            end = data.find(0, start)  # C speed, and only over bytes not searched before
            stop = n if end < 0 else end
            if end >= 0 and not self._skipping and not self._pending and stop - start <= self.cap:
                out.append(bytes(view[start:end + 1]))  # the whole frame is in this chunk: one copy
            else:
                self._take(view, start, stop)
                if end >= 0:
                    out.append(self._finish())
            if end < 0:
                break
            start = end + 1
        return out

    def take_partial(self) -> bytes:
        """Hand over the kept bytes of an unfinished frame (empty in an over-long run) and start afresh."""
        raw = bytes(self._pending)
        self.reset()
        return raw

    def reset(self) -> None:
        """Forget the unfinished frame (after a reconnect, or once it is handed over); counters stay."""
        self._pending = bytearray()
        self._skipping = False
        self._skipped = 0

    def _take(self, view: memoryview, start: int, stop: int) -> None:
        k = stop - start
        if self._skipping:
            self._skipped += k
        elif len(self._pending) + k > self.cap:
            self._skipping = True
            self._skipped = len(self._pending) + k
            self._pending = bytearray()  # released, not just emptied: its capacity could be the cap
        elif k:
            self._pending += view[start:stop]
            self.peak_pending = max(self.peak_pending, len(self._pending))

    def _finish(self) -> bytes | Overlong:
        if self._skipping:
            item: bytes | Overlong = Overlong(self._skipped)
            self.overlong_runs += 1
            self.dropped_bytes += self._skipped
        else:
            self._pending.append(0)
            item = bytes(self._pending)
        self.reset()
        return item


class FrameDecoder:
    """Splits a byte stream into frames (see :class:`FrameSplitter`); resynchronises at every 0x00.

    ``feed`` returns, in order, a :class:`Frame` for every good frame and a
    :class:`FrameError` for every rejected one. An idle 0x00 yields nothing.
    """

    def __init__(self) -> None:
        self.splitter = FrameSplitter()

    def feed(self, data: bytes) -> list[Frame | FrameError]:
        out: list[Frame | FrameError] = []
        for raw in self.splitter.feed(data):
            if isinstance(raw, Overlong):
                out.append(raw.error())
            elif len(raw) > 1:
                out.append(decode_chunk(raw[:-1]))
        return out

    def reset(self) -> None:
        self.splitter.reset()


# ---------------------------------------------------------------- radio
def seal_body(header: g.RadioHeader, body: bytes, key: bytes) -> bytes:
    """header | body | tag for an already-encoded body."""
    if len(key) != g.KEY_BYTES:
        raise ProtocolError(Status.bad_field, f"network key must be {g.KEY_BYTES} bytes, got {len(key)}")
    if len(body) > g.MAX_RADIO_BODY:
        raise ProtocolError(Status.bad_length, f"radio body of {len(body)} bytes, at most {g.MAX_RADIO_BODY}")
    signed = header.encode() + bytes(body)
    return signed + _TAG.pack(siphash24(key, signed))


def seal(header: g.RadioHeader, msg: Any, key: bytes) -> bytes:
    """A sealed radio frame; header.kind is set from the message."""
    if getattr(msg, "LINK", None) != "radio":
        raise ProtocolError(Status.unknown_message, f"{type(msg).__name__} is not a radio message")
    header = dataclasses.replace(header, kind=g.RadioKind(msg.ID))
    return seal_body(header, msg.encode(), key)


def open_radio_body(frame: bytes, key: bytes, network_id: int) -> tuple[g.RadioHeader, bytes]:
    """Checks length, version, network, tag and kind; returns (header, body)."""
    n = len(frame)
    lo = g.RADIO_HEADER_SIZE + g.RADIO_TAG_SIZE
    if n < lo or n > g.MAX_RADIO:
        raise ProtocolError(Status.bad_length, f"radio frame of {n} bytes, must be {lo}..{g.MAX_RADIO}")
    if frame[0] != g.RADIO_VERSION:
        raise ProtocolError(Status.bad_version, f"radio version {frame[0]}, this host speaks {g.RADIO_VERSION}")
    net = frame[2] | (frame[3] << 8)
    if net != network_id:
        raise ProtocolError(Status.wrong_network, f"frame of network {net}, expected {network_id}")
    signed = bytes(frame[:-8])
    want = _TAG.pack(siphash24(key, signed))
    if not hmac.compare_digest(want, bytes(frame[-8:])):
        raise ProtocolError(Status.bad_tag, "authentication tag does not verify (wrong key or altered frame)")
    if frame[1] not in g.RADIO_MESSAGES:
        raise ProtocolError(Status.unknown_message, f"no radio message has kind {frame[1]}")
    header = g.RadioHeader.decode(signed[:g.RADIO_HEADER_SIZE])
    return header, signed[g.RADIO_HEADER_SIZE:]


def open_radio(frame: bytes, key: bytes, network_id: int) -> tuple[g.RadioHeader, Any]:
    """Checks a radio frame and decodes its body; raises ProtocolError on any fault.

    Replays are not checked here: feed the header to a :class:`ReplayGuard`.
    """
    header, body = open_radio_body(frame, key, network_id)
    return header, g.RADIO_MESSAGES[header.kind].decode(body)


class ReplayGuard:
    """Per-sender replay window: (epoch, counter) must strictly increase."""

    def __init__(self) -> None:
        self.floor = 0
        self.last: tuple[int, int] | None = None

    def check(self, epoch: int, counter: int) -> Status:
        if epoch < self.floor or (self.last is not None and (epoch, counter) <= self.last):
            return Status.replayed
        return Status.ok

    def accept(self, epoch: int, counter: int) -> None:
        if self.check(epoch, counter) == Status.ok:
            self.last = (epoch, counter)

    def reset_floor(self, min_epoch: int) -> None:
        self.floor = min_epoch
        self.last = None
