"""Shared fixtures of the host tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from fake_device import FakeDevice  # noqa: E402

from emulator_marks import EMU, needs_emulator  # noqa: E402,F401  (re-exported for older imports)


@pytest.fixture
def fake() -> FakeDevice:
    return FakeDevice()


@pytest.fixture
def fake_dev(fake: FakeDevice):  # noqa: ANN201
    from syncgraph.session.device import Device

    dev = Device(fake, url="fake://", timeout_s=0.3, retries=0)
    yield dev
    dev.close()


@pytest.fixture
def fake_port_factory(monkeypatch):  # noqa: ANN201
    """Make every connect() in the process get a fresh FakeDevice; returns the list of fakes made."""
    import syncgraph.session.device as device

    made: list[FakeDevice] = []

    def _open(url, **kw):  # noqa: ANN001, ANN202
        f = FakeDevice()
        f.port = str(url)
        made.append(f)
        return f

    monkeypatch.setattr(device, "open_link", _open)
    return made
