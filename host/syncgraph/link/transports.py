"""Open a byte stream to a device: a serial port path, ``socket://``, ``loop://``, ``emu://?…`` (a one-shot
emulator) or ``emu://NAME`` (a background emulator started with ``syncgraph emu start``)."""


from __future__ import annotations

import serial

from syncgraph.errors import LinkError, PortBusyError
from syncgraph.link import emu_server
from syncgraph.link.ports import auto_select
from syncgraph.link.socket_port import open_socket
from syncgraph.link.url_handler import register_url_handler

DEFAULT_BAUD = 921600
"""Coordinator UART rate (USB CDC and USB-Serial/JTAG ignore it)."""

READ_TIMEOUT_S = 0.02
"""pyserial read timeout; the session keeps its own deadlines, this only bounds one poll."""

RECONNECTABLE = ("socket://", "rfc2217://")
"""URL schemes that name a device which can come back after a loss (plus plain port paths)."""


def reconnectable(url: str | None) -> bool:
    """True if reopening ``url`` after a loss can reach the same device again.

    Serial port paths (``/dev/ttyUSB0``, ``/dev/serial/by-id/...``, ``COM5``), automatic
    selection (None), ``socket://`` and a background ``emu://NAME`` can; a one-shot
    ``emu://?…`` (a child process that is gone with its state) and ``loop://`` cannot.
    """
    if not url:
        return True
    low = url.lower()
    if "://" not in low:
        return True
    try:
        if emu_server.emu_name(url):
            return True
    except LinkError:
        return False
    return low.startswith(RECONNECTABLE)


def open_link(url: str | None, *, baudrate: int = DEFAULT_BAUD) -> serial.SerialBase:
    """Open ``url`` (None: the single ESP32 serial device attached) and return the pyserial port.

    ``socket://`` URLs get :class:`syncgraph.link.socket_port.Serial` (exact
    ``in_waiting``, nothing lost when the peer closes), and so does ``emu://NAME``, on
    the port its state names (the port's ``emulator_modules`` says how many modules it
    simulates); others go to pyserial.

    Serial port paths are opened exclusively.

    Raises:
        PortBusyError: another program holds the serial port.
        LinkError: the port cannot be opened (message names the URL and why),
            or automatic selection found no or several devices.
    """
    register_url_handler()
    if not url:
        url = auto_select()
    name = emu_server.emu_name(url)
    if name is not None:
        state = emu_server.lookup(name)
        try:
            port = open_socket(state.url, baudrate=baudrate, timeout=READ_TIMEOUT_S, write_timeout=5.0)
        except serial.SerialException as e:
            raise LinkError(f"cannot reach background emulator {name!r} at {state.url}: {e}") from None
        port.emulator_modules = state.modules  # type: ignore[attr-defined]
        return port
    try:
        if url.lower().startswith("socket://"):
            return open_socket(url, baudrate=baudrate, timeout=READ_TIMEOUT_S, write_timeout=5.0)
        if "://" not in url:
            # Exclusive (an advisory lock every pyserial user honours): two recordings interleaving
            # reads on one port would each get half the frames and blame the device.
            return serial.serial_for_url(url, baudrate=baudrate, timeout=READ_TIMEOUT_S, write_timeout=5.0,
                                         exclusive=True)
        return serial.serial_for_url(url, baudrate=baudrate, timeout=READ_TIMEOUT_S, write_timeout=5.0)
    except serial.SerialException as e:
        if "exclusively lock" in str(e):
            raise PortBusyError(f"port busy: {url} is used by another program") from None
        raise LinkError(f"cannot open {url}: {e}") from None
    except (ValueError, OSError) as e:
        raise LinkError(f"cannot open {url}: {e}") from None
