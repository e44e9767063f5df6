"""Build and upload firmware with PlatformIO, then provision id and network key over serial.

The network key and id live in a host file (default
``~/.config/syncgraph/network.json``, mode 0600), created with a random key the
first time; every module and the coordinator of one collective get the same
key. The key is never printed or logged: only a short fingerprint
(first 4 bytes of SHA-256) is shown so two machines can compare keys.
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import shutil
import stat
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from syncgraph.errors import FlashError
from syncgraph.link.emu_binary import repo_root
from syncgraph.proto import generated as g

ENVIRONMENTS = ("module", "coordinator")
DEFAULT_NETWORK_FILE = Path.home() / ".config" / "syncgraph" / "network.json"


@dataclass(frozen=True)
class Network:
    """A collective's radio network id and key."""

    network_id: int
    key: bytes

    def key_fingerprint(self) -> str:
        """Short non-secret identifier of the key (safe to print)."""
        return hashlib.sha256(self.key).hexdigest()[:8]


def firmware_dir() -> Path:
    """The PlatformIO project (``firmware/platformio.ini``) of this checkout.

    Raises:
        FlashError: the package is not running from a source checkout.
    """
    d = repo_root() / "firmware"
    if not (d / "platformio.ini").is_file():
        raise FlashError(f"no PlatformIO project at {d}/platformio.ini; flashing needs the syncgraph "
                         "source checkout (git clone), not only the installed package")
    return d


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


def load_network(path: str | Path = DEFAULT_NETWORK_FILE, create: bool = True) -> Network:
    """Read the network file, creating one with a random key if ``create`` and it is missing."""
    p = Path(path)
    if not p.exists():
        if not create:
            raise FlashError(f"no network file {p}")
        net = Network(secrets.randbelow(0xFFFF) + 1, secrets.token_bytes(g.KEY_BYTES))
        p.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as f:
            json.dump({"network_id": net.network_id, "key": net.key.hex()}, f)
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
    if env not in ENVIRONMENTS:
        raise FlashError(f"unknown firmware {env!r}; choose one of {', '.join(ENVIRONMENTS)}")
    pio = find_pio()
    proj = project or firmware_dir()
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
    from syncgraph.link.endpoints import require_local
    from syncgraph.session.device import connect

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
