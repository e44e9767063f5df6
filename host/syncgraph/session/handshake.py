"""The hello/info handshake, and the error that names both sides when they differ.

The device always answers hello with info, whose layout is frozen across
protocol versions (SPEC.md, "Handshake and fingerprint"). So a peer of another schema is recognised from
its info reply: decoded normally when only the fingerprint differs, read from the
rejected frame's bytes when the protocol version differs (the decoder refuses its
version byte). Either way :class:`~syncgraph.errors.SchemaMismatchError` names
both versions and both fingerprints, and nothing else is sent.
"""

from __future__ import annotations

from typing import Any

from cobs import cobs

from syncgraph.errors import DeviceError, DeviceTimeout, SchemaMismatchError
from syncgraph.proto import generated as g
from syncgraph.proto.framing import crc32c
from syncgraph.session.connection import Connection


def _mismatch(dev_version: int, dev_fp: int, firmware: str = "") -> SchemaMismatchError:
    return SchemaMismatchError(g.PROTOCOL_VERSION, g.FINGERPRINT, dev_version, dev_fp, firmware)


def peek_foreign_info(raw: bytes) -> tuple[int, int, str] | None:
    """(version, fingerprint, firmware) from a rejected frame that is an info reply of another version.

    Only the frozen prefix of info is read (protocol_version u8, fingerprint u32,
    firmware_version: u8 count + text); the CRC must be good, so line noise is never
    mistaken for a foreign device.
    """
    try:
        body = cobs.decode(raw.rstrip(b"\x00"))
    except cobs.DecodeError:
        return None
    if len(body) < 4 + 5 + 4 or body[1] != g.Info.ID:
        return None
    if crc32c(body[:-4]) != int.from_bytes(body[-4:], "little"):
        return None
    payload = body[4:-4]
    version, fp = payload[0], int.from_bytes(payload[1:5], "little")
    n = payload[5] if len(payload) > 5 else 0
    firmware = payload[6:6 + n].decode("utf-8", "replace") if len(payload) >= 6 + n else ""
    return version, fp, firmware


def handshake(conn: Connection, attempts: int = 3) -> Any:
    """Send hello until the device answers; return its Info.

    Raises:
        SchemaMismatchError: version or fingerprint differ (both sides named).
        DeviceTimeout: nothing answered.
        DeviceError: the device answered something else or refused.
    """
    hello = g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT)
    try:
        info = conn.request(hello, g.Info, retries=attempts - 1)
    except DeviceTimeout as e:
        bad = conn.last_bad_raw and peek_foreign_info(conn.last_bad_raw)
        if bad:
            raise _mismatch(*bad) from None
        raise DeviceTimeout("hello", f"no answer to the handshake: {e}", status="timeout") from None
    except DeviceError as e:
        bad = conn.last_bad_raw and peek_foreign_info(conn.last_bad_raw)
        if bad:
            raise _mismatch(*bad) from None
        if e.status == "fingerprint_mismatch":
            # A device that refuses hello itself (not what SPEC.md asks) tells us only its reason.
            raise SchemaMismatchError(g.PROTOCOL_VERSION, g.FINGERPRINT, None, None, e.reason) from None
        raise
    if int(info.protocol_version) != g.PROTOCOL_VERSION or int(info.fingerprint) != g.FINGERPRINT:
        raise _mismatch(int(info.protocol_version), int(info.fingerprint), str(info.firmware_version or ""))
    return info
