"""The hello/info handshake, and the error that names both sides when they differ."""

from __future__ import annotations

from typing import Any

from cobs import cobs

from syncgraph.errors import DeviceError, DeviceTimeout, HandshakeError
from syncgraph.proto import generated as g
from syncgraph.session.connection import Connection


def _mismatch(dev_version: int, dev_fp: int, extra: str = "") -> HandshakeError:
    msg = (f"protocol mismatch: host speaks protocol {g.PROTOCOL_VERSION} schema fingerprint "
           f"0x{g.FINGERPRINT:08X}, device speaks protocol {dev_version} schema fingerprint 0x{dev_fp:08X}"
           f"{extra}; flash firmware built from the same schema as this host package (or update the host)")
    return HandshakeError("hello", msg, status="fingerprint_mismatch")


def peek_foreign_info(raw: bytes) -> tuple[int, int] | None:
    """(version, fingerprint) from a rejected frame that looks like an info reply of another version."""
    try:
        body = cobs.decode(raw.rstrip(b"\x00"))
    except cobs.DecodeError:
        return None
    if len(body) < 4 + 5 + 4 or body[1] != g.Info.ID:
        return None
    return body[0], int.from_bytes(body[5:9], "little")


def handshake(conn: Connection, attempts: int = 3) -> Any:
    """Send hello until the device answers; return its Info.

    Raises:
        HandshakeError: version or fingerprint differ (both sides named).
        DeviceTimeout: nothing answered.
    """
    hello = g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT)
    try:
        info = conn.request(hello, g.Info, retries=attempts - 1)
    except DeviceTimeout as e:
        bad = conn.last_bad_raw and peek_foreign_info(conn.last_bad_raw)
        if bad:
            raise _mismatch(bad[0], bad[1]) from None
        raise DeviceTimeout("hello", f"no answer to the handshake: {e}", status="timeout") from None
    except DeviceError as e:
        if e.status == "fingerprint_mismatch":
            raise HandshakeError("hello", f"device refused our schema fingerprint 0x{g.FINGERPRINT:08X} "
                                          f"(protocol {g.PROTOCOL_VERSION}): {e.reason}",
                                 status=e.status) from None
        raise
    if int(info.protocol_version) != g.PROTOCOL_VERSION or int(info.fingerprint) != g.FINGERPRINT:
        fw = f" (firmware {info.firmware_version!r})" if info.firmware_version else ""
        raise _mismatch(int(info.protocol_version), int(info.fingerprint), fw)
    return info
