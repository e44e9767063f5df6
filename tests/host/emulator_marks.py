"""The skip mark for host tests that need the built emulator (a module of its
own: importing it from conftest breaks when another folder's conftest loaded first)."""

from __future__ import annotations

from pathlib import Path

import pytest

EMU = Path(__file__).resolve().parents[2] / "build" / "sim_harness" / "syncgraph-emu"


def _emulator_present() -> bool:
    from syncgraph.errors import EmulatorNotFound
    from syncgraph.link.emu_binary import find_emulator

    try:
        find_emulator()
        return True
    except EmulatorNotFound:
        return False


needs_emulator = pytest.mark.skipif(not _emulator_present(),
                                    reason=f"emulator not built ({EMU} is absent; run `make build`)")
