"""Waiting in device time while the link may fail: the loops behind ``Device.run_for``.

A loss (the port fails, or a lockstep step or a stall probe gets no answer) is
handed to :func:`syncgraph.session.reconnect.reconnect` when the session can
reopen its link; otherwise it ends the wait as :class:`~syncgraph.errors.DeviceLost`.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Callable

from syncgraph.errors import DeviceError, DeviceLost, DeviceTimeout
from syncgraph.proto import generated as g
from syncgraph.session.reconnect import reconnect

if TYPE_CHECKING:
    from syncgraph.session.device import Device

Progress = Callable[[float, float], None]


def lost(dev: "Device", e: DeviceError | DeviceLost) -> None:
    """Reconnect after ``e`` if ``dev`` can, else raise it as DeviceLost."""
    if dev.reopen is None:
        if isinstance(e, DeviceLost):
            raise e
        raise DeviceLost(f"device lost ({dev.url}): {e}") from None
    reconnect(dev, str(e))


def run_lockstep(dev: "Device", ticks_total: int, step_s: float, progress: Progress | None) -> None:
    """sim_step ``ticks_total`` ticks in batches of about ``step_s``; a batch cut by a loss is stepped again."""
    batch = max(1, int(round(step_s * 1e6 / dev.tick_period_us)))
    done = 0
    while done < ticks_total:
        n = min(batch, ticks_total - done)
        try:
            dev.sim_step(n)
        except (DeviceLost, DeviceTimeout) as e:
            lost(dev, e)
            continue
        done += n
        if progress:
            progress(done * dev.tick_period_us / 1e6, ticks_total * dev.tick_period_us / 1e6)


def run_wall(dev: "Device", seconds: float, progress: Progress | None) -> None:
    """Pump the link for ``seconds`` of wall clock; probe a silent link (it may be frozen, not closed)."""
    start = time.monotonic()
    end = start + seconds
    last_report = start
    stall = dev.stall_s if dev.stall_s is not None else max(1.0, 20 * dev.tick_period_us / 1e6)
    while (now := time.monotonic()) < end:
        try:
            dev.conn.pump(min(0.05, end - now))
            if dev.reopen is not None and time.monotonic() - dev.conn.last_rx_monotonic > stall:
                dev.conn.request(g.GetStats(), g.Stats, timeout_s=min(0.5, stall), retries=1)
        except (DeviceLost, DeviceTimeout) as e:
            lost(dev, e)
        if progress and now - last_report > 0.2:
            progress(now - start, seconds)
            last_report = now
    if progress:
        progress(seconds, seconds)
