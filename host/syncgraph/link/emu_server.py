"""Emulators that keep their state: ``syncgraph emu start|list|stop`` and ``emu://NAME``.

A one-shot ``emu://?modules=9`` emulator lives as long as the one command that
opened it. A *background* emulator is ``syncgraph-emu --tcp 0`` started in its
own session, serving 127.0.0.1 only; its table, run state and counters outlive
every command that talks to it, and ``emu://NAME`` reaches it over TCP.

Each one has a state directory ``<root>/<NAME>/`` holding ``state.json`` (pid,
port, options, module count, start time), ``endpoint`` (the emulator's stdout:
the address it listens on) and ``stderr.log`` (its diagnostics). The root is
``$SYNCGRAPH_EMU_STATE``, else ``$XDG_RUNTIME_DIR/syncgraph/emu``, else
``~/.cache/syncgraph/emu``. An entry whose process is gone (killed, machine
rebooted, the pid reused by another program) is *stale*: every reader detects
it and removes it.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import shutil
import signal
import subprocess
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Iterator

from syncgraph.errors import LinkError
from syncgraph.link.emu_binary import find_emulator

STATE_ENV = "SYNCGRAPH_EMU_STATE"
DEFAULT_NAME = "default"
NAME_RE = re.compile(r"^[a-z0-9][a-z0-9-]{0,31}$")
TRANSPORT_OPTIONS = ("--stdio", "--pty", "--tcp", "--bind")
"""Chosen by the background emulator itself (TCP on loopback), never by the user."""

STARTUP_LINE = re.compile(r"^syncgraph-emu: (\d+) modules,", re.MULTILINE)
"""The emulator's first diagnostic once its world is powered on: it names the module count."""

START_TIMEOUT_S = 10.0
STOP_TIMEOUT_S = 3.0


class EmulatorOptionsError(LinkError):
    """The emulator refused the options it was started with (its own first error line is the message)."""


@dataclass(frozen=True)
class EmuState:
    """What ``state.json`` records about one background emulator."""

    name: str
    pid: int
    port: int
    options: list[str]
    modules: int
    started_unix_s: float
    startup_s: float
    binary: str
    proc_start: str | None

    @property
    def url(self) -> str:
        """The socket URL it serves."""
        return f"socket://127.0.0.1:{self.port}"


def state_root() -> Path:
    """Where background emulators keep their state directories."""
    env = os.environ.get(STATE_ENV)
    if env:
        return Path(env)
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    if runtime and Path(runtime).is_dir():
        return Path(runtime) / "syncgraph" / "emu"
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "syncgraph" / "emu"


def check_name(name: str) -> str:
    """Return ``name`` if it can name a background emulator (and an ``emu://NAME`` URL).

    Raises:
        LinkError: it cannot; the message says what a name may hold.
    """
    if not NAME_RE.match(name):
        raise LinkError(f"bad emulator name {name!r}: use 1-32 lower-case letters, digits and '-', "
                        "starting with a letter or digit")
    return name


def _proc_start(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (/proc), to tell it from a later process
    given the same pid; None where /proc is not there."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2:].split()
    return fields[19] if len(fields) > 19 else None


def _alive(state: EmuState) -> bool:
    """The recorded process still runs and is the one that was started (not a reused pid)."""
    with contextlib.suppress(ChildProcessError, OSError):
        os.waitpid(state.pid, os.WNOHANG)  # reap it if it is our own child and has ended
    try:
        stat = Path(f"/proc/{state.pid}/stat").read_text()
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel whether the pid exists at all
        try:
            os.kill(state.pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True
    if stat[stat.rindex(")") + 2:].split()[0] == "Z":
        return False
    return state.proc_start is None or _proc_start(state.pid) == state.proc_start


def _read_state(d: Path) -> EmuState | None:
    try:
        raw = json.loads((d / "state.json").read_text())
        return EmuState(**raw)
    except (OSError, ValueError, TypeError):
        return None


def _remove(d: Path) -> None:
    shutil.rmtree(d, ignore_errors=True)


@contextlib.contextmanager
def _locked() -> Iterator[Path]:
    """The state root, held under an exclusive lock (two `emu start` of one name cannot both win)."""
    root = state_root()
    root.mkdir(parents=True, exist_ok=True, mode=0o700)
    with open(root / ".lock", "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield root
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def lookup(name: str) -> EmuState:
    """The running background emulator ``name``.

    Raises:
        LinkError: there is none by that name, or it is no longer running (its stale
            state is removed); the message says how to start one.
    """
    check_name(name)
    with _locked() as root:
        d = root / name
        state = _read_state(d)
        if state is None:
            if d.exists():
                _remove(d)
            running = _running_names(root)
            raise LinkError(f"no background emulator named {name!r} (running: {running}); start one with "
                            f"`syncgraph emu start --name {name} --modules 9`, or use 'emu://?modules=9' "
                            "for a one-shot emulator")
        if not _alive(state):
            _remove(d)
            raise LinkError(f"background emulator {name!r} is no longer running (pid {state.pid} is gone; its "
                            f"stale state was removed); start it again with `syncgraph emu start --name {name} "
                            f"{' '.join(state.options)}`")
        return state


def _running_names(root: Path) -> str:
    """The running emulators' names for an error message ("none" if there are none)."""
    return ", ".join(s.name for s in _scan(root)[0]) or "none"


def _scan(root: Path) -> tuple[list[EmuState], list[str]]:
    """(running emulators, names of stale entries removed), under the lock."""
    running, stale = [], []
    for d in sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []:
        state = _read_state(d)
        if state is not None and _alive(state):
            running.append(state)
        else:
            stale.append(d.name)
            _remove(d)
    return running, stale


def list_emulators() -> tuple[list[EmuState], list[str]]:
    """Every running background emulator, and the stale entries found (and removed) on the way."""
    with _locked() as root:
        return _scan(root)


def start(name: str, options: list[str]) -> tuple[EmuState, bool]:
    """Start background emulator ``name`` with ``syncgraph-emu`` ``options``; return (its state,
    whether a stale entry of that name was cleaned first).

    Raises:
        LinkError: the name is taken by a running emulator, a transport option was given, or
            the binary cannot be found or started.
        EmulatorOptionsError: the emulator refused the options (message: its first error line).
    """
    check_name(name)
    for opt in options:
        if opt.split("=", 1)[0] in TRANSPORT_OPTIONS:
            raise LinkError(f"{opt}: a background emulator always serves TCP on 127.0.0.1 (the port is chosen "
                            "for it); leave out --stdio, --pty, --tcp and --bind")
    binary = str(find_emulator())
    with _locked() as root:
        d = root / name
        old = _read_state(d)
        if old is not None and _alive(old):
            raise LinkError(f"an emulator named {name!r} is already running (pid {old.pid}, {old.url}, options "
                            f"{' '.join(old.options) or 'none'}); stop it with `syncgraph emu stop {name}` or "
                            "choose another --name")
        cleaned = d.exists()
        _remove(d)
        d.mkdir(parents=True, mode=0o700)
        t0 = time.monotonic()
        with open(d / "endpoint", "wb") as out, open(d / "stderr.log", "wb") as err:
            try:
                # Its own session: the terminal's Ctrl-C and the end of this command do not reach it.
                proc = subprocess.Popen([binary, *options, "--tcp", "0"], stdin=subprocess.DEVNULL, stdout=out,
                                        stderr=err, start_new_session=True, close_fds=True)
            except OSError as e:
                _remove(d)
                raise LinkError(f"cannot start {binary}: {e.strerror or e}") from None
        try:
            port, modules = _wait_ready(proc, d)
        except BaseException:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
            _remove(d)
            raise
        state = EmuState(name=name, pid=proc.pid, port=port, options=list(options), modules=modules,
                         started_unix_s=time.time(), startup_s=time.monotonic() - t0, binary=binary,
                         proc_start=_proc_start(proc.pid))
        tmp = d / "state.json.part"
        tmp.write_text(json.dumps(asdict(state), indent=2) + "\n")
        tmp.replace(d / "state.json")
        return state, cleaned


def _wait_ready(proc: subprocess.Popen[bytes], d: Path) -> tuple[int, int]:
    """Wait for the listening address (stdout) and the powered-on line (stderr); (port, modules).

    Raises:
        EmulatorOptionsError: it exited with its usage status (2): its first line says why.
        LinkError: it exited otherwise, or was not ready within START_TIMEOUT_S.
    """
    deadline = time.monotonic() + START_TIMEOUT_S
    while True:
        endpoint = (d / "endpoint").read_text(errors="replace")
        log = (d / "stderr.log").read_text(errors="replace")
        m = STARTUP_LINE.search(log)
        if endpoint.endswith("\n") and m:
            port = int(endpoint.strip().rsplit(":", 1)[1])
            return port, int(m[1])
        code = proc.poll()
        if code is not None:
            first = log.strip().splitlines()[0] if log.strip() else f"exited with code {code}"
            first = first.removeprefix("syncgraph-emu: ")
            if code == 2:
                raise EmulatorOptionsError(f"syncgraph-emu refused its options: {first}")
            raise LinkError(f"syncgraph-emu exited with code {code} while starting: {first}")
        if time.monotonic() > deadline:
            raise LinkError(f"syncgraph-emu did not report ready within {START_TIMEOUT_S:g} s "
                            f"(stdout {endpoint.strip()!r}, stderr {log.strip()[:200]!r})")
        time.sleep(0.002)


def stop(name: str) -> EmuState | None:
    """Stop background emulator ``name`` (SIGTERM, then SIGKILL) and remove its state.

    Returns its state, or None if it had already gone (its stale state is removed).

    Raises:
        LinkError: no emulator has that name.
    """
    check_name(name)
    with _locked() as root:
        d = root / name
        state = _read_state(d)
        if state is None:
            if d.exists():
                _remove(d)
                return None
            running = _running_names(root)
            raise LinkError(f"no background emulator named {name!r} (running: {running})")
        if not _alive(state):
            _remove(d)
            return None
        _terminate(state)
        _remove(d)
        return state


def _terminate(state: EmuState) -> None:
    """SIGTERM (the emulator flushes and leaves within a second), SIGKILL if it does not."""
    with contextlib.suppress(ProcessLookupError):
        os.kill(state.pid, signal.SIGTERM)
    deadline = time.monotonic() + STOP_TIMEOUT_S
    while _alive(state):
        if time.monotonic() > deadline:
            with contextlib.suppress(ProcessLookupError):
                os.kill(state.pid, signal.SIGKILL)
            deadline = time.monotonic() + STOP_TIMEOUT_S
        time.sleep(0.01)


def emu_name(url: str) -> str | None:
    """The NAME of ``emu://NAME`` (None for a one-shot ``emu://?…`` URL or another scheme)."""
    if not url.lower().startswith("emu://"):
        return None
    rest = url[len("emu://"):]
    name = rest.split("?", 1)[0].rstrip("/")
    if not name:
        return None
    if "?" in rest:
        raise LinkError(f"{url}: a background emulator keeps the options it was started with; use emu://{name} "
                        "without a query (or 'emu://?modules=9&…' for a one-shot emulator)")
    return check_name(name)
