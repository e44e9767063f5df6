"""``syncgraph network``: make and inspect the file holding a collective's network id and key.

The key itself is never printed: only its fingerprint, so two machines can
compare keys without showing them.
"""

from __future__ import annotations

import json
import os
import secrets
import stat
from pathlib import Path

import click

from syncgraph.cli.common import emit_json, json_option, out
from syncgraph.errors import FlashError
from syncgraph.flash import DEFAULT_NETWORK_FILE, Network, load_network
from syncgraph.proto import generated as g

_FILE = click.option("--file", "path", type=click.Path(dir_okay=False, path_type=Path), default=None,
                     help="network file (default ~/.config/syncgraph/network.json)")


@click.group()
def network() -> None:
    """Make or inspect the network id/key file that `flash` provisions devices with."""


@network.command("new")
@_FILE
@click.option("--network-id", type=click.IntRange(1, 0xFFFF), default=None, help="network id (default: random)")
@json_option
def new(path: Path | None, network_id: int | None, as_json: bool) -> None:
    """Create a network file with a fresh random key, readable by you alone (mode 0600).

    An existing file is never replaced: devices provisioned with its key would stop
    hearing anything signed with the new one.
    """
    p = path or DEFAULT_NETWORK_FILE
    net = Network(network_id or secrets.randbelow(0xFFFF) + 1, secrets.token_bytes(g.KEY_BYTES))
    p.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    try:
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise FlashError(f"{p} exists; not replacing it (devices provisioned with its key would be cut off); "
                         "pass --file for another one") from None
    with os.fdopen(fd, "w") as f:
        json.dump({"network_id": net.network_id, "key": net.key.hex()}, f)
    _report(p, net, as_json)


@network.command("show")
@_FILE
@json_option
def show(path: Path | None, as_json: bool) -> None:
    """Print the network id and key fingerprint (refusing a file other users can read)."""
    p = path or DEFAULT_NETWORK_FILE
    _report(p, load_network(p, create=False), as_json)


def _report(p: Path, net: Network, as_json: bool) -> None:
    mode = f"{stat.S_IMODE(p.stat().st_mode):04o}"
    if as_json:
        emit_json({"file": str(p), "network_id": net.network_id, "key_fingerprint": net.key_fingerprint(),
                   "mode": mode})
        return
    out.print(f"{p}: network {net.network_id}, key fingerprint {net.key_fingerprint()}, mode {mode}")


COMMANDS = [network]
