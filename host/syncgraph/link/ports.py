"""Serial port discovery: which attached USB serial devices look like an ESP32 board."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from serial.tools import list_ports

from syncgraph.errors import PortSelectionError

KNOWN_USB_IDS: dict[tuple[int, int], str] = {
    (0x10C4, 0xEA60): "Silicon Labs CP210x",
    (0x1A86, 0x7523): "WCH CH340",
    (0x1A86, 0x55D4): "WCH CH9102",
    (0x1A86, 0x55D3): "WCH CH343",
    (0x303A, 0x1001): "Espressif USB-Serial/JTAG",
    (0x0403, 0x6001): "FTDI FT232R",
    (0x0403, 0x6010): "FTDI FT2232",
    (0x0403, 0x6014): "FTDI FT232H",
    (0x0403, 0x6015): "FTDI FT-X",
}
"""USB bridges found on ESP32 boards (VID, PID) -> chip name."""


@dataclass(frozen=True)
class PortInfo:
    """One serial port as ``syncgraph ports`` lists it."""

    device: str
    vid_pid: str | None
    chip: str | None
    description: str
    serial_number: str | None
    candidate: bool

    def to_json(self) -> dict:
        """Plain data for --json."""
        return asdict(self)


def list_serial_ports() -> list[PortInfo]:
    """Every serial port the OS reports, candidates (known USB bridges) first."""
    out = []
    for p in list_ports.comports():
        vid, pid = getattr(p, "vid", None), getattr(p, "pid", None)
        known = KNOWN_USB_IDS.get((vid, pid)) if vid is not None and pid is not None else None
        out.append(PortInfo(
            device=p.device,
            vid_pid=f"{vid:04X}:{pid:04X}" if vid is not None and pid is not None else None,
            chip=known,
            description=p.description or "",
            serial_number=getattr(p, "serial_number", None),
            candidate=known is not None,
        ))
    out.sort(key=lambda i: (not i.candidate, i.device))
    return out


def candidates() -> list[PortInfo]:
    """Ports whose USB ID is a known ESP32 serial bridge."""
    return [p for p in list_serial_ports() if p.candidate]


def auto_select() -> str:
    """The one ESP32 serial device attached.

    Raises:
        PortSelectionError: none or several were found; the message says which and what to do.
    """
    found = candidates()
    if len(found) == 1:
        return found[0].device
    if not found:
        ids = ", ".join(f"{n} {v:04X}:{p:04X}" for (v, p), n in KNOWN_USB_IDS.items())
        raise PortSelectionError("no ESP32 serial device found (known USB IDs: " + ids + "); plug one in, "
                                 "or pass --port (e.g. --port /dev/ttyUSB0 or --port 'emu://?modules=9')")
    names = ", ".join(f"{p.device} ({p.vid_pid} {p.chip})" for p in found)
    raise PortSelectionError(f"{len(found)} ESP32 serial devices found: {names}; choose one with --port")
