"""pyserial URL handler ``emu://``: the emulator as a child process on a pipe.

``serial.serial_for_url("emu://?modules=9&seed=1&plant=realistic&ideal-hz=4")``
starts ``syncgraph-emu --modules 9 --seed 1 --plant realistic --ideal-hz 4 --stdio``
and reads and writes its stdout and stdin. Every query parameter is passed as the
long option of the same name; a parameter without a value (``?verbose``) becomes
a bare flag. The transport option is always ``--stdio``. Closing the port closes
the emulator's stdin, then terminates it if it does not leave by itself.
"""

from __future__ import annotations

import fcntl
import os
import re
import select
import subprocess
import tempfile
import termios
import struct
import time
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from syncgraph.errors import LinkError
from syncgraph.link.emu_binary import find_emulator
from syncgraph.link.emu_server import STARTUP_LINE

_OPTION = re.compile(r"^[a-z][a-z0-9-]*$")
_TRANSPORTS = {"stdio", "pty", "tcp"}


def emulator_command(url: str) -> list[str]:
    """The command line ``emu://...`` stands for (binary first).

    Raises:
        LinkError: the URL is not emu:// or names a malformed or transport option.
    """
    parts = urllib.parse.urlsplit(url)
    if parts.scheme.lower() != "emu":
        raise LinkError(f"not an emu:// URL: {url!r}")
    if parts.netloc:
        raise LinkError(f"{url}: emu://NAME names a background emulator, reached through "
                        "syncgraph.link.open_link (or syncgraph.connect), not a child process")
    args: list[str] = []
    for name, value in urllib.parse.parse_qsl(parts.query, keep_blank_values=True):
        if not _OPTION.match(name):
            raise LinkError(f"{url}: {name!r} is not an emulator option name")
        if name in _TRANSPORTS:
            raise LinkError(f"{url}: option {name!r} is chosen by the emu:// transport (always --stdio)")
        args += [f"--{name}"] + ([value] if value != "" else [])
    return [str(find_emulator())] + args + ["--stdio"]


class Serial(SerialBase):
    """pyserial port whose bytes go to and come from a ``syncgraph-emu --stdio`` child."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        self._proc: subprocess.Popen[bytes] | None = None
        self._stderr: tempfile._TemporaryFileWrapper[bytes] | None = None  # type: ignore[name-defined]
        self.command: list[str] = []
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]

    # -------------------------------------------------------------- lifecycle
    def open(self) -> None:
        """Start the emulator. Raises SerialException (with the reason) if it cannot start."""
        if self.is_open:
            raise SerialException("emu:// port is already open")
        if self._port is None:
            raise SerialException("emu:// port needs a URL")
        try:
            self.command = emulator_command(str(self._port))
        except LinkError as e:
            raise SerialException(str(e)) from None
        self._stderr = tempfile.TemporaryFile(prefix="syncgraph-emu-", suffix=".stderr")
        try:
            self._proc = subprocess.Popen(self.command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          stderr=self._stderr, bufsize=0)
        except OSError as e:
            raise SerialException(f"cannot start {self.command[0]}: {e.strerror or e}") from None
        self.is_open = True

    def close(self) -> None:
        """Close stdin (the emulator's cue to exit), then terminate it if needed."""
        proc, self._proc = self._proc, None
        self.is_open = False
        if proc is None:
            return
        for stream in (proc.stdin, proc.stdout):
            try:
                if stream:
                    stream.close()
            except OSError:
                pass
        try:
            proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            proc.terminate()
            try:
                proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    @property
    def pid(self) -> int | None:
        """Process id of the emulator child, or None when closed."""
        return self._proc.pid if self._proc else None

    def stderr_tail(self, limit: int = 400) -> str:
        """Last bytes the emulator wrote to stderr, for error messages."""
        if self._stderr is None:
            return ""
        self._stderr.seek(0, os.SEEK_END)
        size = self._stderr.tell()
        self._stderr.seek(max(0, size - limit))
        return self._stderr.read().decode("utf-8", "replace").strip()

    @property
    def emulator_modules(self) -> int | None:
        """The module count the emulator reported once powered on (None before, or if it did not)."""
        if self._stderr is None:
            return None
        self._stderr.seek(0)
        m = STARTUP_LINE.search(self._stderr.read(4096).decode("utf-8", "replace"))
        return int(m[1]) if m else None

    def startup_error(self) -> str | None:
        """Why the emulator would not start: its own first error line when it refused its options
        (exit status 2), else None (still running, or it ended for another reason)."""
        if self._proc is None:
            return None
        try:
            code = self._proc.wait(timeout=0.5)
        except subprocess.TimeoutExpired:
            return None
        return self.stderr_head().removeprefix("syncgraph-emu: ") if code == 2 else None

    def stderr_head(self) -> str:
        """The first line the emulator wrote to stderr (its own error, before any usage text)."""
        if self._stderr is None:
            return ""
        self._stderr.seek(0)
        return self._stderr.readline(400).decode("utf-8", "replace").strip()

    def _gone(self) -> SerialException:
        code = None
        if self._proc is not None:
            try:  # EOF usually comes a moment before the exit status
                code = self._proc.wait(timeout=0.5)
            except subprocess.TimeoutExpired:
                code = None
        tail = self.stderr_tail()
        if code == 2:  # a usage error: its first line names the option, the usage text follows
            tail = self.stderr_head()
        how = f"exited with code {code}" if code is not None else "closed its output"
        return SerialException(f"emulator {how}" + (f": {tail}" if tail else ""))

    # -------------------------------------------------------------- I/O
    def _fds(self) -> tuple[int, int]:
        if not self.is_open or self._proc is None or self._proc.stdout is None or self._proc.stdin is None:
            raise PortNotOpenError()
        return self._proc.stdout.fileno(), self._proc.stdin.fileno()

    @property
    def in_waiting(self) -> int:
        """Bytes readable without blocking."""
        rfd, _ = self._fds()
        buf = fcntl.ioctl(rfd, termios.FIONREAD, b"\0\0\0\0")
        return int(struct.unpack("i", buf)[0])

    def read(self, size: int = 1) -> bytes:
        """Read up to ``size`` bytes, waiting at most ``timeout`` seconds (None: forever)."""
        rfd, _ = self._fds()
        deadline = None if self._timeout is None else time.monotonic() + self._timeout
        out = bytearray()
        while len(out) < size:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            ready, _, _ = select.select([rfd], [], [], wait)
            if not ready:
                break
            chunk = os.read(rfd, size - len(out))
            if not chunk:
                if out:
                    break
                raise self._gone()
            out += chunk
            if deadline is not None and time.monotonic() >= deadline:
                break
        return bytes(out)

    def write(self, data: bytes) -> int:  # type: ignore[override]
        """Write all of ``data`` to the emulator's stdin."""
        _, wfd = self._fds()
        view = memoryview(bytes(data))
        try:
            while view:
                n = os.write(wfd, view)
                view = view[n:]
        except (BrokenPipeError, ConnectionResetError):
            raise self._gone() from None
        return len(data)

    def reset_input_buffer(self) -> None:
        """Discard bytes already waiting."""
        while self.is_open and self.in_waiting:
            os.read(self._fds()[0], self.in_waiting)

    def reset_output_buffer(self) -> None:
        """Nothing is buffered on our side of the pipe."""

    # Line settings mean nothing on a pipe.
    def _reconfigure_port(self, *args: object, **kwargs: object) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_break_state(self) -> None:
        pass
