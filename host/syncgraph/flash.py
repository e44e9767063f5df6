"""Build and upload firmware with PlatformIO, then provision id and network key over serial.

The network key and id live in a host file (default
``~/.config/syncgraph/network.json``, mode 0600). A new network's key is
drawn at random and written to that file only once the first device has
accepted it, so a failed build, upload or provisioning leaves no key behind
that no device holds. Every module and the coordinator of one collective get
the same key. The key is never printed or logged: only a short fingerprint
(first 4 bytes of SHA-256) is shown so two machines can compare keys.

The firmware environments are read from ``platformio.ini`` (every
``[env:NAME]`` whose name starts with ``module`` or ``coordinator``), so a
board added there is flashable without touching this module.
"""

from __future__ import annotations

import configparser
import hashlib
import json
import os
import secrets
import shutil
import stat
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import serial

from syncgraph.errors import FlashError
from syncgraph.link.emu_binary import repo_root
from syncgraph.link.endpoints import require_local
from syncgraph.proto import generated as g
from syncgraph.session.device import connect

DEFAULT_NETWORK_FILE = Path.home() / ".config" / "syncgraph" / "network.json"
FIRMWARE_ENV_VAR = "SYNCGRAPH_FIRMWARE"
ROLES = ("module", "coordinator")


@dataclass(frozen=True)
class Network:
    """A collective's radio network id and key."""

    network_id: int
    key: bytes

    def key_fingerprint(self) -> str:
        """Short non-secret identifier of the key (safe to print)."""
        return hashlib.sha256(self.key).hexdigest()[:8]


def firmware_dir(explicit: str | Path | None = None) -> Path:
    """The PlatformIO project (the folder holding ``platformio.ini``).

    Looked for in this order: ``explicit`` (the CLI's ``--project``),
    ``$SYNCGRAPH_FIRMWARE``, then the ``firmware/`` folder of the source
    checkout this package runs from.

    Raises:
        FlashError: none of them holds a ``platformio.ini``; the message names
            every place looked at and what to pass instead.
    """
    tried: list[str] = []
    for label, value in (("--project", explicit), (f"${FIRMWARE_ENV_VAR}", os.environ.get(FIRMWARE_ENV_VAR))):
        if value:
            d = Path(value).expanduser()
            if (d / "platformio.ini").is_file():
                return d
            raise FlashError(f"{label} {d}: no platformio.ini there; pass the firmware/ folder of a syncgraph "
                             "checkout (the one holding platformio.ini)")
    d = repo_root() / "firmware"
    if (d / "platformio.ini").is_file():
        return d
    tried.append(str(d))
    raise FlashError("no syncgraph firmware project found (looked at --project, "
                     f"${FIRMWARE_ENV_VAR} and {', '.join(tried)}); the installed package carries no firmware "
                     "sources: `git clone` syncgraph and pass `--project PATH/TO/syncgraph/firmware` "
                     f"or set {FIRMWARE_ENV_VAR} to that folder")


def environments(project: Path) -> dict[str, str]:
    """Firmware environments of ``project/platformio.ini``: name -> role (module or coordinator).

    Raises:
        FlashError: the file cannot be parsed or defines no firmware environment.
    """
    ini = project / "platformio.ini"
    parser = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), interpolation=None, strict=False)
    try:
        parser.read_string(ini.read_text(encoding="utf-8"), source=str(ini))
    except (OSError, configparser.Error, UnicodeDecodeError) as e:
        raise FlashError(f"{ini}: cannot read the PlatformIO environments ({e})") from None
    envs: dict[str, str] = {}
    for section in parser.sections():
        if not section.startswith("env:"):
            continue
        name = section[4:]
        role = next((r for r in ROLES if name == r or name.startswith(r + "-")), None)
        if role is not None:
            envs[name] = role
    if not envs:
        raise FlashError(f"{ini}: no [env:module...] or [env:coordinator...] environment")
    return envs


def reset_board(port: str, settle_s: float = 0.6) -> bool:
    """Reset the board on ``port`` into its application, as esptool's hard reset does.

    The DevKit boards wire the USB bridge's RTS to EN (reset) and DTR to IO0
    (boot mode): RTS asserted with DTR released holds the chip in reset with
    IO0 high, so releasing RTS boots the flashed application. The native
    USB-Serial/JTAG port of the S3 and C6 decodes the same two lines into the
    same reset. Ports that are not local serial devices (``socket://``,
    ``emu://``) have no reset lines and are left alone.

    Returns:
        True if a reset was pulsed.

    Raises:
        FlashError: the serial port cannot be opened.
    """
    if "://" in port:
        return False
    try:
        s = serial.Serial()
        s.port = port
        s.dtr = False
        s.rts = True
        s.open()
    except (serial.SerialException, OSError, ValueError) as e:
        raise FlashError(f"cannot open {port} to reset the board: {e}") from None
    try:
        s.dtr = False
        s.rts = True
        time.sleep(0.1)
        s.rts = False
    finally:
        s.close()
    time.sleep(settle_s)  # the bootloader and the image's start-up, before the handshake
    return True


def find_pio() -> str:
    """The PlatformIO command line tool.

    Raises:
        FlashError: not installed; the message says how to get it.
    """
    for name in ("pio", "platformio"):
        p = shutil.which(name)
        if p:
            return p
        local = Path(sys.executable).parent / name
        if local.is_file() and os.access(local, os.X_OK):
            return str(local)
    raise FlashError("PlatformIO (`pio`) not found on PATH or next to this Python; install it with "
                     f"`{sys.executable} -m pip install platformio` (the first build then downloads the ESP32 "
                     "toolchain and ESP-IDF, which needs network access)")


def new_network() -> Network:
    """A fresh network id and random key (in memory; see :func:`save_network`)."""
    return Network(secrets.randbelow(0xFFFF) + 1, secrets.token_bytes(g.KEY_BYTES))


def save_network(net: Network, path: str | Path = DEFAULT_NETWORK_FILE) -> Path:
    """Write ``net`` to a new network file, readable by its owner only.

    Raises:
        FlashError: the file already exists (never overwritten) or cannot be written.
    """
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise FlashError(f"{p} already exists; it is never overwritten (move it away to start a new network)") from None
    except OSError as e:
        raise FlashError(f"cannot write the network file {p}: {e.strerror or e}") from None
    with os.fdopen(fd, "w") as f:
        json.dump({"network_id": net.network_id, "key": net.key.hex()}, f)
    return p


def load_network(path: str | Path = DEFAULT_NETWORK_FILE, create: bool = False) -> Network:
    """Read the network file; with ``create`` a missing file is created with a random key at once.

    ``syncgraph flash`` does not use ``create``: it writes a new network's file
    only after the first device accepted the key.
    """
    p = Path(path)
    if not p.exists():
        if not create:
            raise FlashError(f"no network file {p}")
        net = new_network()
        save_network(net, p)
        return net
    check_private(p)
    try:
        d = json.loads(p.read_text())
        key = bytes.fromhex(d["key"])
        nid = int(d["network_id"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise FlashError(f"{p}: not a network file ({type(e).__name__}); expected "
                         "{\"network_id\": N, \"key\": \"32 hex digits\"}") from None
    if len(key) != g.KEY_BYTES or not 0 <= nid <= 0xFFFF:
        raise FlashError(f"{p}: key must be {g.KEY_BYTES} bytes and network_id 0..65535")
    return Network(nid, key)


def check_private(p: Path) -> None:
    """Refuse a key file that other users could read or that another user owns (as ssh does).

    Raises:
        FlashError: naming the file, its mode, and the command that fixes it.
    """
    if os.name != "posix":
        return
    try:
        st = p.stat()
    except OSError as e:
        raise FlashError(f"{p}: cannot read: {e.strerror or e}") from None
    if st.st_uid != os.getuid():
        raise FlashError(f"{p}: owned by user id {st.st_uid}, not by you ({os.getuid()}); a network key file "
                         "must be yours alone")
    if st.st_mode & 0o077:
        raise FlashError(f"{p}: permissions {stat.S_IMODE(st.st_mode):04o} let other users read the network key; "
                         f"run `chmod 600 {p}` (and consider the key known to them: make a new network)")


def build_and_upload(env: str, port: str, project: Path | None = None) -> None:
    """Run ``pio run -e ENV -t upload --upload-port PORT`` in the firmware project.

    Raises:
        FlashError: unknown environment, PlatformIO missing, or the build/upload failed.
    """
    proj = project or firmware_dir()
    envs = environments(proj)
    if env not in envs:
        raise FlashError(f"unknown firmware {env!r}; {proj / 'platformio.ini'} defines {', '.join(sorted(envs))}")
    pio = find_pio()
    cmd = [pio, "run", "-e", env, "-t", "upload", "--upload-port", port]
    try:
        rc = subprocess.call(cmd, cwd=proj)
    except OSError as e:
        raise FlashError(f"cannot run {pio}: {e.strerror or e}") from None
    if rc != 0:
        raise FlashError(f"`{' '.join(cmd)}` failed with exit code {rc} (see its output above; a first build "
                         "needs network access to download the ESP32 toolchain)")


def provision(port: str, module_id: int, net: Network, *, insecure_remote: bool = False) -> dict:
    """Store module id, network id and key on the freshly flashed device; return its info (no key).

    A ``socket://`` port on another machine is refused before connecting unless ``insecure_remote``.
    """
    if not 0 <= module_id < g.MAX_MODULES:
        raise FlashError(f"module id {module_id} outside 0..{g.MAX_MODULES - 1}")
    require_local(port, insecure_remote=insecure_remote)
    # A board resets when its port opens; the handshake retries cover its boot time.
    with connect(port, timeout_s=2.0, retries=4) as dev:
        dev.provision(module_id, net.network_id, net.key)
        out = dev.describe()
    out["network_id"] = net.network_id
    out["key_fingerprint"] = net.key_fingerprint()
    return out
