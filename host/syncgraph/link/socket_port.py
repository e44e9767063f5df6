"""``socket://HOST:PORT`` without pyserial's two weaknesses for a long recording.

pyserial's socket port reports ``in_waiting`` as 0 or 1 (so a reader must go a
byte at a time) and, when the peer closes, raises from ``read`` and throws away
the bytes that call had already received. This subclass counts the bytes really
waiting (FIONREAD) and hands over what arrived before the end of the stream; the
*next* read raises ``SerialException('socket disconnected')``. Everything else
(URL options, writes, close) is pyserial's.
"""

from __future__ import annotations

import fcntl
import select
import struct
import termios

from serial.serialutil import PortNotOpenError, SerialException, Timeout
from serial.urlhandler.protocol_socket import Serial as _PyserialSocket


class Serial(_PyserialSocket):
    """pyserial socket port with exact ``in_waiting`` and no bytes lost at end of stream."""

    def open(self) -> None:
        """Connect (pyserial's open) and start a fresh stream."""
        self._eof = False
        super().open()

    @property
    def in_waiting(self) -> int:
        """Bytes readable now (0 also at end of stream; ``read`` then raises)."""
        if not self.is_open or self._socket is None:
            raise PortNotOpenError()
        buf = fcntl.ioctl(self._socket.fileno(), termios.FIONREAD, b"\0\0\0\0")
        return int(struct.unpack("i", buf)[0])

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes within the timeout; raises once the stream has ended and nothing is left."""
        if not self.is_open or self._socket is None:
            raise PortNotOpenError()
        if getattr(self, "_eof", False):
            raise SerialException("socket disconnected")
        out = bytearray()
        timeout = Timeout(self._timeout)
        while len(out) < size:
            try:
                ready, _, _ = select.select([self._socket], [], [], timeout.time_left())
                if not ready:
                    break
                chunk = self._socket.recv(size - len(out))
            except (BlockingIOError, InterruptedError):
                continue
            except OSError as e:
                if out:  # hand over what arrived; the next read reports the failure
                    self._eof = True
                    break
                raise SerialException(f"read failed: {e}") from None
            if not chunk:
                if out:
                    self._eof = True
                    break
                self._eof = True
                raise SerialException("socket disconnected")
            out += chunk
            if timeout.expired():
                break
        return bytes(out)

    def fileno(self) -> int:
        """The socket's descriptor (for select)."""
        if self._socket is None:
            raise PortNotOpenError()
        return self._socket.fileno()


def open_socket(url: str, **kwargs: object) -> Serial:
    """Open ``socket://HOST:PORT[?options]`` with this port class (same arguments as serial_for_url)."""
    port = Serial(None, **kwargs)  # type: ignore[arg-type]
    port.port = url
    port.open()
    return port


__all__ = ["Serial", "open_socket"]
