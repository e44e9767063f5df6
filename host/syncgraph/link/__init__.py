"""Transports: serial ports, sockets and the emulator, all as pyserial ports.

Importing this package registers the ``emu://`` URL handler with pyserial
(``serial.protocol_handler_packages``), so ``serial.serial_for_url("emu://...")``
works from any code once ``syncgraph`` is imported.
"""

from __future__ import annotations

import serial


def register_url_handler() -> None:
    """Make pyserial find ``syncgraph.link.protocol_emu`` for ``emu://`` URLs (idempotent)."""
    if __name__ not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(__name__)


register_url_handler()

from syncgraph.link.ports import PortInfo, auto_select, candidates, list_serial_ports  # noqa: E402
from syncgraph.link.transports import open_link  # noqa: E402

__all__ = ["PortInfo", "auto_select", "candidates", "list_serial_ports", "open_link", "register_url_handler"]
