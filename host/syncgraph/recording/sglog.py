"""The ``.sglog`` raw frame log: every serial frame both ways, byte for byte, timestamped.

Layout (little-endian)::

    magic   8 bytes  b"SGLOG\\x00\\x01\\n"   (format 1)
    meta    u32 length + UTF-8 JSON          (url, fingerprint, host version, start time)
    records repeated until end of file:
            u8  direction   0 = from the device, 1 = to the device, 2 = host note
            u64 t_ns        host time (Unix ns) when received or sent
            u32 length
            length bytes    the frame exactly as on the wire (COBS body and its 0x00),
                            or for a note, UTF-8 JSON with a "type" (e.g. "gap": the link
                            was lost and came back; fields in syncgraph.session.reconnect;
                            "recording_end": where `record`'s recording ended, the frames
                            after it being the stop that followed)

Frames are logged before decoding, so frames the decoder rejects are kept too;
the bytes of a frame cut by a link loss are logged as one (undecodable) record.
The writer flushes each record, so a run cut short (device lost, Ctrl-C) leaves a
readable log; a truncated last record is ignored by the reader.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Iterator

from syncgraph.errors import SyncgraphError

MAGIC = b"SGLOG\x00\x01\n"
_REC = struct.Struct("<BQI")
FROM_DEVICE, TO_DEVICE, NOTE = 0, 1, 2
"""Record directions: a frame received, a frame sent, a host note (JSON)."""


class SglogError(SyncgraphError):
    """A file is not a syncgraph frame log."""


@dataclass(frozen=True)
class LoggedFrame:
    """One record from the log: a frame (direction 0/1) or a host note (direction 2, raw is JSON)."""

    direction: int
    t_ns: int
    raw: bytes

    def note(self) -> dict[str, Any] | None:
        """The note's JSON object, or None for a frame or a damaged note."""
        if self.direction != NOTE:
            return None
        try:
            d = json.loads(self.raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            return None
        return d if isinstance(d, dict) else None


class SglogWriter:
    """Appends frames to a new ``.sglog`` file; use as a context manager."""

    def __init__(self, path: str | Path, meta: dict[str, Any]) -> None:
        self.path = Path(path)
        self._f: BinaryIO | None = open(self.path, "wb")
        head = json.dumps(meta, sort_keys=True).encode("utf-8")
        self._f.write(MAGIC + struct.pack("<I", len(head)) + head)
        self._f.flush()
        self.frames = 0

    def frame(self, direction: int, t_ns: int, raw: bytes) -> None:
        """Log one frame (called by the connection for every frame in and out)."""
        if self._f is None:
            return
        self._f.write(_REC.pack(direction, t_ns, len(raw)) + raw)
        self.frames += 1

    def mark(self, t_ns: int, record: dict[str, Any]) -> None:
        """Log a host note (direction 2), e.g. a link gap; flushed at once."""
        if self._f is None:
            return
        raw = json.dumps(record, sort_keys=True).encode("utf-8")
        self._f.write(_REC.pack(NOTE, t_ns, len(raw)) + raw)
        self._f.flush()

    def flush(self) -> None:
        """Push buffered records to the file."""
        if self._f is not None:
            self._f.flush()

    def close(self) -> None:
        """Finish the file."""
        if self._f is not None:
            self._f.close()
            self._f = None

    def __enter__(self) -> "SglogWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_sglog(path: str | Path) -> tuple[dict[str, Any], list[LoggedFrame]]:
    """Read a whole log: its metadata and every complete frame record.

    Raises:
        SglogError: the file is missing or not a frame log.
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise SglogError(f"{p}: cannot read: {e.strerror or e}") from None
    if not data.startswith(MAGIC) or len(data) < len(MAGIC) + 4:
        raise SglogError(f"{p}: not a syncgraph frame log (bad magic)")
    (n,) = struct.unpack_from("<I", data, len(MAGIC))
    pos = len(MAGIC) + 4
    try:
        meta = json.loads(data[pos:pos + n].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SglogError(f"{p}: damaged metadata: {e}") from None
    pos += n
    return meta, list(_records(data, pos))


def _records(data: bytes, pos: int) -> Iterator[LoggedFrame]:
    while pos + _REC.size <= len(data):
        d, t, n = _REC.unpack_from(data, pos)
        pos += _REC.size
        if pos + n > len(data):
            return  # truncated tail of an interrupted run
        yield LoggedFrame(d, t, data[pos:pos + n])
        pos += n
