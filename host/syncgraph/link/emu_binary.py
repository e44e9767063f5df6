"""Locate the ``syncgraph-emu`` binary: $SYNCGRAPH_EMU, then PATH, then the repo's build tree."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from syncgraph.errors import EmulatorNotFound

ENV_VAR = "SYNCGRAPH_EMU"


def repo_root() -> Path:
    """The source checkout this package lives in (host/syncgraph/ -> repo)."""
    return Path(__file__).resolve().parents[3]


def repo_emulator() -> Path:
    """Where ``make build`` puts the emulator."""
    return repo_root() / "build" / "sim_harness" / "syncgraph-emu"


def find_emulator() -> Path:
    """Return the emulator binary to start.

    Raises:
        EmulatorNotFound: none of the places holds an executable; the message lists them.
    """
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env)
        if p.is_file() and os.access(p, os.X_OK):
            return p
        raise EmulatorNotFound(f"${ENV_VAR} points to {env}, which is not an executable file")
    found = shutil.which("syncgraph-emu")
    if found:
        return Path(found)
    local = repo_emulator()
    if local.is_file() and os.access(local, os.X_OK):
        return local
    raise EmulatorNotFound(f"syncgraph-emu not found (looked at ${ENV_VAR}, PATH and {local}); "
                           "run `make build` in the repository first")
