"""The skip mark and URLs for host tests that run on the built emulator (a module of
its own: importing it from conftest breaks when another folder's conftest loaded first)."""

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

IDEAL = "plant=ideal&ideal-hz=4&radio=ideal&encoder=ideal"
"""Emulator options whose leg speed is exactly 4 * cmp / TOP rev/s and whose radio is lossless."""


def emulator_url(modules: int = 4, extra: str = "") -> str:
    """An ``emu://`` URL for the ideal emulator with ``modules`` modules (plus query options)."""
    return f"emu://?modules={modules}&{IDEAL}" + (f"&{extra}" if extra else "")
