"""Transports: serial ports, sockets and the emulator, all as pyserial ports.

Importing this package registers the ``emu://`` URL handler with pyserial
(``serial.protocol_handler_packages``), so ``serial.serial_for_url("emu://...")``
works from any code once ``syncgraph`` is imported.
"""

from __future__ import annotations

from syncgraph.link.ports import PortInfo, auto_select, candidates, list_serial_ports
from syncgraph.link.transports import open_link
from syncgraph.link.url_handler import register_url_handler

register_url_handler()

__all__ = ["PortInfo", "auto_select", "candidates", "list_serial_ports", "open_link", "register_url_handler"]
