"""Shared fixtures of the emulator's end-to-end tests."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from emu_client import emulator_path  # noqa: E402


@pytest.fixture(scope="session", autouse=True)
def _emulator_built() -> None:
    if not emulator_path().exists():
        pytest.fail(f"{emulator_path()} is missing: build it first (make build) or point SYNCGRAPH_EMU at it")
