"""Shared fixtures of the host tests.

Where a test needs a device, it gets the real core: the emulator (``emulator``,
``emu_dev``), with the ideal plant, radio and encoders so results have closed
forms. The Python fake (``fake``, ``fake_dev``, ``fake_port_factory``) is only for
what the real core cannot be made to do: speak another schema, fall silent,
vanish or reset in the middle of a run, or refuse a table the host accepts.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from emulator_marks import EMU, emulator_url, needs_emulator  # noqa: E402,F401  (re-exported for older imports)
from fake_device import FakeDevice  # noqa: E402

from syncgraph.session.device import Device, connect  # noqa: E402

@pytest.fixture
def emulator():  # noqa: ANN201
    """Open emulators with ``emulator(modules, extra_query)``; all are closed after the test."""
    opened: list[Device] = []

    def open_(modules: int = 4, extra: str = "") -> Device:
        dev = connect(emulator_url(modules, extra), timeout_s=5.0)
        opened.append(dev)
        return dev

    yield open_
    for dev in opened:
        dev.close()


@pytest.fixture
def emu_dev(emulator) -> Device:  # noqa: ANN001
    return emulator(4)


@pytest.fixture
def fake() -> FakeDevice:
    return FakeDevice()


@pytest.fixture
def fake_dev(fake: FakeDevice):  # noqa: ANN201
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


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Tests marked ``slow`` (pytest.ini: "excluded from the default run") run only when a ``-m``
    expression is given (``pytest -m slow``); otherwise they show as skipped, with how to run them."""
    if config.getoption("markexpr"):
        return
    skip = pytest.mark.skip(reason="slow: run with `pytest -m slow`")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
