"""Teach pyserial the ``emu://`` URL: it looks for ``<package>.protocol_<scheme>`` in the
packages it is told about, and ours is ``syncgraph.link`` (see protocol_emu.py)."""

from __future__ import annotations

import serial

_PACKAGE = __name__.rsplit(".", 1)[0]


def register_url_handler() -> None:
    """Make pyserial find ``syncgraph.link.protocol_emu`` for ``emu://`` URLs (idempotent)."""
    if _PACKAGE not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(_PACKAGE)
