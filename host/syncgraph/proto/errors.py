"""Exceptions of the wire layer. Each carries the :class:`Status` a device
would answer, so host code can branch on ``err.status`` and show ``str(err)``."""
from __future__ import annotations

from .status import Status


class ProtocolError(Exception):
    """Something on or for the wire is wrong: bad bytes, a bad field value,
    or a NACK from the device. ``status`` names the reason, ``str()`` explains it."""

    def __init__(self, status: Status | int, message: str, detail: int | None = None) -> None:
        self.detail = detail  # index of the offending item (edge, node, byte) when there is one
        try:
            self.status: Status = Status(status)
        except ValueError:
            self.status = status  # type: ignore[assignment]  # unlisted code from a newer peer
        self.message = message
        name = getattr(self.status, "name", f"status {int(status)}")
        super().__init__(f"{name}: {message}")


class FingerprintMismatchError(ProtocolError):
    """The peer speaks another schema (or protocol version); nothing else may be exchanged."""

    def __init__(self, host_version: int, host_fingerprint: int, device_version: int, device_fingerprint: int) -> None:
        self.host_version = host_version
        self.host_fingerprint = host_fingerprint
        self.device_version = device_version
        self.device_fingerprint = device_fingerprint
        super().__init__(
            Status.fingerprint_mismatch,
            f"host speaks protocol {host_version} schema 0x{host_fingerprint:08X}, "
            f"device speaks protocol {device_version} schema 0x{device_fingerprint:08X}; "
            "update the host package or the firmware so both are built from the same schema",
        )
