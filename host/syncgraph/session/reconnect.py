"""Getting a device back after the link is lost (USB re-enumeration, device reset, a cut TCP link).

While :meth:`Device.run_for <syncgraph.session.device.Device.run_for>` waits, a
lost link is reopened and handshaken again every :data:`RETRY_S` until it works
or ``Device.reconnect_s`` passes. What had arrived stays collected; the outage is
recorded as a *gap* (a dict, below) in the events (hence in the Recording and
RUN.json) and in the frame log as a ``gap`` note at the point of loss plus a
``gap_end`` note once the device is back (or given up). An optional restore hook (for
``record``: push the table again if the device lost it, start again) runs once
the handshake succeeds.

Gap fields: ``type`` ("gap"), ``reason`` (why the link was declared lost),
``lost_unix_s``, ``resumed_unix_s`` (None if the device never came back),
``outage_s``, ``attempts``, ``after_sample`` (telemetry samples received before
the gap, in the current collection), ``partial_bytes`` (bytes of a frame cut by
the loss, kept in the log), ``restore`` (what the hook did or why it failed),
``lockstep`` (device time advanced only when the host stepped it: the recording's time
axis is then carried across a reset in device time, not in host time).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, Callable

import serial

from syncgraph.errors import DeviceError, DeviceLost, LinkError, SchemaMismatchError
from syncgraph.session.handshake import handshake

if TYPE_CHECKING:
    from syncgraph.session.device import Device

RETRY_S = 0.1
"""Pause between two reopen attempts."""

HANDSHAKE_TIMEOUT_S = 0.4
"""Reply timeout of each hello while reconnecting (a device that just booted answers at once)."""

Restore = Callable[["Device"], str]
"""Called after a successful reconnect; returns a short note of what it did (stored in the gap)."""


def _close_quietly(port: Any) -> None:
    try:
        port.close()
    except (serial.SerialException, OSError):
        pass


def reconnect(dev: "Device", why: str) -> dict[str, Any]:
    """Reopen ``dev``'s link and handshake; record and return the gap.

    Raises:
        DeviceLost: the device did not come back within ``dev.reconnect_s`` (the gap,
            with ``resumed_unix_s`` None, is recorded all the same).
        SchemaMismatchError: something else answered (another schema): never talk to it.
    """
    if dev.reopen is None:
        raise DeviceLost(why)
    conn = dev.conn
    lost_unix = time.time()
    t0 = time.monotonic()
    gap: dict[str, Any] = {"type": "gap", "reason": why, "lost_unix_s": lost_unix, "resumed_unix_s": None,
                           "outage_s": None, "attempts": 0, "after_sample": len(conn.events.telemetry),
                           "partial_bytes": conn.partial_dropped, "restore": None,
                           "lockstep": bool(dev.lockstep)}
    _close_quietly(conn.port)
    _begin(dev, gap)
    last_error = why
    while time.monotonic() - t0 < dev.reconnect_s:
        gap["attempts"] += 1
        try:
            port = dev.reopen()
        except LinkError as e:
            last_error = str(e)
            time.sleep(RETRY_S)
            continue
        conn.attach(port)
        saved = conn.timeout_s
        conn.timeout_s = min(saved, HANDSHAKE_TIMEOUT_S)
        try:
            info = handshake(conn, attempts=2)
        except SchemaMismatchError:
            _close_quietly(port)
            raise
        except (DeviceError, DeviceLost) as e:
            last_error = str(e)
            _close_quietly(port)
            time.sleep(RETRY_S)
            continue
        finally:
            conn.timeout_s = saved
        dev.adopt(info)
        gap["resumed_unix_s"] = time.time()
        gap["outage_s"] = gap["resumed_unix_s"] - lost_unix
        if dev.restore is not None:
            try:
                gap["restore"] = dev.restore(dev)
            except DeviceLost as e:  # lost again while restoring: the next loop round starts over
                last_error = str(e)
                _close_quietly(conn.port)
                continue
            except DeviceError as e:
                gap["restore"] = f"failed: {e}"
        _end(dev, gap)
        return gap
    gap["outage_s"] = time.time() - lost_unix
    _end(dev, gap)
    raise DeviceLost(f"{why}; not back within {dev.reconnect_s:g} s ({gap['attempts']} attempts, last: "
                     f"{last_error})")


_AT_LOSS = ("type", "reason", "lost_unix_s", "partial_bytes")


def _begin(dev: "Device", gap: dict[str, Any]) -> None:
    """Record the gap where it happened: in the events now (updated in place later), and as a
    ``gap`` note in the frame log before any frame of the new link, so a replay places it exactly."""
    dev.conn.events.gaps.append(gap)
    dev.gaps.append(gap)
    dev.conn.mark({k: gap[k] for k in _AT_LOSS})


def _end(dev: "Device", gap: dict[str, Any]) -> None:
    """The ``gap_end`` note: when (or whether) the device came back and what was restored."""
    dev.conn.mark({"type": "gap_end", **{k: v for k, v in gap.items() if k not in _AT_LOSS and k != "after_sample"}})
