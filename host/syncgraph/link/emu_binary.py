"""Locate the ``syncgraph-emu`` binary: $SYNCGRAPH_EMU, then PATH, then beside this Python's scripts
(where ``pip install`` puts it, found even when the environment is not activated), then the repo's
build tree."""

from __future__ import annotations

import os
import shutil
import sys
import sysconfig
from pathlib import Path

from syncgraph.errors import EmulatorNotFound

ENV_VAR = "SYNCGRAPH_EMU"


def repo_root() -> Path:
    """The source checkout this package lives in (host/syncgraph/ -> repo)."""
    return Path(__file__).resolve().parents[3]


def repo_emulator() -> Path:
    """Where ``make build`` puts the emulator."""
    return repo_root() / "build" / "sim_harness" / "syncgraph-emu"


def installed_emulators() -> list[Path]:
    """Where ``pip install`` puts the emulator: this environment's scripts, and beside its interpreter."""
    return [Path(sysconfig.get_path("scripts")) / "syncgraph-emu", Path(sys.executable).parent / "syncgraph-emu"]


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
    beside = installed_emulators()
    for p in [*beside, repo_emulator()]:
        if p.is_file() and os.access(p, os.X_OK):
            return p
    where = ", ".join(str(p.parent) for p in beside)
    raise EmulatorNotFound(f"syncgraph-emu not found (looked at ${ENV_VAR}, PATH, {where} and {repo_emulator()}); "
                           "`pip install ./host` builds and installs it, or run `make build` in the repository")
