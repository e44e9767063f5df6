"""Open a byte stream to a device: a serial port path, ``socket://``, ``loop://`` or ``emu://``."""

from __future__ import annotations

import serial

from syncgraph.errors import LinkError
from syncgraph.link import register_url_handler
from syncgraph.link.ports import auto_select

DEFAULT_BAUD = 921600
"""Coordinator UART rate (USB CDC and USB-Serial/JTAG ignore it)."""

READ_TIMEOUT_S = 0.02
"""pyserial read timeout; the session keeps its own deadlines, this only bounds one poll."""


def open_link(url: str | None, *, baudrate: int = DEFAULT_BAUD) -> serial.SerialBase:
    """Open ``url`` (None: the single ESP32 serial device attached) and return the pyserial port.

    Raises:
        LinkError: the port cannot be opened (message names the URL and why),
            or automatic selection found no or several devices.
    """
    register_url_handler()
    if not url:
        url = auto_select()
    try:
        return serial.serial_for_url(url, baudrate=baudrate, timeout=READ_TIMEOUT_S, write_timeout=5.0)
    except serial.SerialException as e:
        raise LinkError(f"cannot open {url}: {e}") from None
    except (ValueError, OSError) as e:
        raise LinkError(f"cannot open {url}: {e}") from None
