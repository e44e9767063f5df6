"""Exceptions raised by the syncgraph host package.

Every expected failure (bad input, a device that refuses, a missing tool) is one
of these, with a message that names what is wrong; the CLI prints the message on
one line and exits non-zero instead of showing a traceback.
"""

from __future__ import annotations


class SyncgraphError(Exception):
    """Base class of every expected syncgraph failure."""


class Interrupted(SyncgraphError):
    """The user stopped the command (Ctrl-C) after it saved what it had; the CLI exits 130."""


class RunExistsError(SyncgraphError):
    """A recording would replace the files of an earlier run (pass --force to allow it)."""


class TopologyError(SyncgraphError):
    """A topology file or object is invalid; nothing was sent to any device.

    Attributes:
        source: file name (or "<topology>" when built in Python).
        path: TOML path of the offending item, e.g. ``edges[3].weight``.
        line: 1-based line in the file when known, else None.
        problem: what is wrong, in words.
    """

    def __init__(self, problem: str, *, source: str | None = None, path: str | None = None,
                 line: int | None = None) -> None:
        self.source = source or "<topology>"
        self.path = path
        self.line = line
        # Clipped: a message quoting a hostile value must stay one readable line.
        self.problem = problem if len(problem) <= 300 else problem[:297] + "..."
        where = self.source
        if line is not None:
            where += f":{line}"
        if path:
            where += f": {path}"
        super().__init__(f"{where}: {self.problem}")


class CalibrationError(SyncgraphError):
    """A calibration curve is missing, malformed or cannot produce a frequency."""


class LinkError(SyncgraphError):
    """A transport could not be opened or failed (bad URL, missing emulator, I/O error)."""


class PortBusyError(LinkError):
    """A serial port is held open exclusively by another program (another syncgraph, a monitor)."""


class EmulatorNotFound(LinkError):
    """The syncgraph-emu binary could not be located."""


class PortSelectionError(LinkError):
    """No --port was given and automatic selection found no or several candidates."""


class DeviceError(SyncgraphError):
    """The device refused a request (NACK) or answered something unexpected.

    Attributes:
        request: name of the request that failed.
        status: the device's status name (e.g. ``table_bad_node``) or None.
        detail: index of the offending item reported by the device, or None.
        reason: the device's short reason text.
    """

    def __init__(self, request: str, message: str, *, status: str | None = None,
                 detail: int | None = None, reason: str = "") -> None:
        self.request = request
        self.status = status
        self.detail = detail
        self.reason = reason
        super().__init__(message)


class HandshakeError(DeviceError):
    """The device speaks another protocol version or schema fingerprint."""


class SchemaMismatchError(HandshakeError):
    """The peer was built from another schema (fingerprint) or speaks another protocol version.

    Nothing but the handshake was exchanged. The message names both sides.

    Attributes:
        host_version, host_fingerprint: what this host package speaks.
        device_version, device_fingerprint: what the device said in its info reply
            (None when it refused hello without an info reply).
        firmware: the device's firmware version string, or its refusal reason ("" if unknown).
    """

    def __init__(self, host_version: int, host_fingerprint: int, device_version: int | None,
                 device_fingerprint: int | None, firmware: str = "") -> None:
        self.host_version = host_version
        self.host_fingerprint = host_fingerprint
        self.device_version = device_version
        self.device_fingerprint = device_fingerprint
        self.firmware = firmware
        fw = f" (firmware {firmware!r})" if firmware else ""
        what = "schema fingerprint" if device_fingerprint != host_fingerprint else "protocol version"
        dv = "unknown" if device_version is None else str(device_version)
        dfp = "unknown" if device_fingerprint is None else f"0x{device_fingerprint:08X}"
        super().__init__(
            "hello",
            f"{what} mismatch: host speaks protocol {host_version} schema fingerprint 0x{host_fingerprint:08X}, "
            f"device speaks protocol {dv} schema fingerprint {dfp}{fw}; "
            "flash firmware built from the same schema as this host package (or update the host)",
            status="fingerprint_mismatch")


class DeviceTimeout(DeviceError):
    """No reply arrived in time, even after retries."""


class DeviceLost(SyncgraphError):
    """The device disappeared (port closed, USB re-enumeration, emulator exited)."""


class FlashError(SyncgraphError):
    """Building, uploading or provisioning firmware failed or is impossible here."""
