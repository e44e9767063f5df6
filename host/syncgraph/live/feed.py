"""Filling a :class:`~syncgraph.live.state.LiveState`: from a device session tick by tick, or from a recording.

A session hands its telemetry over in bulk when a wait ends; a live view needs every tick
as it arrives. :class:`TelemetryTap` sits where the session's frame log sits (it is a
frame sink, and passes every frame on to the real log, if any), decodes the telemetry
frames with the host's own frame and telemetry decoders, and feeds the state.

:func:`replay` plays a recording through the same state at its own pace (or faster),
and :func:`watch` keeps a device's clock going (lockstep emulators advance only when
asked) while the tap feeds the views.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from syncgraph.live.state import LiveState
from syncgraph.proto import generated as g
from syncgraph.proto.errors import ProtocolError
from syncgraph.proto.framing import Frame, decode_chunk
from syncgraph.recording.model import Recording, from_telemetry
from syncgraph.recording.sglog import FROM_DEVICE

if TYPE_CHECKING:
    from syncgraph.session.connection import FrameSink
    from syncgraph.session.device import Device

Update = Callable[[LiveState], None]
"""A view: called after the state took one or more new ticks."""


class TelemetryTap:
    """A frame sink that feeds every telemetry frame to ``state`` and then calls ``update``.

    Args:
        state: the state to feed.
        update: called after each telemetry frame (views throttle their own drawing).
        inner: the frame log every frame and note is passed on to (None: no log).
    """

    def __init__(self, state: LiveState, update: Update, inner: "FrameSink | None" = None) -> None:
        self.state = state
        self.update = update
        self.inner = inner
        self.undecodable = 0
        """Telemetry frames whose payload did not decode (they change nothing in the state)."""

    def frame(self, direction: int, t_ns: int, raw: bytes) -> None:
        """Log the frame, then feed it to the state if it is telemetry from the device."""
        if self.inner is not None:
            self.inner.frame(direction, t_ns, raw)
        if direction != FROM_DEVICE or len(raw) < 2:
            return
        item = decode_chunk(raw[:-1])  # raw ends with the frame's 0x00 delimiter
        if item.msg_id != g.Telemetry.ID:
            return
        if not isinstance(item, Frame):  # CRC good, payload bad: the session counts it as a frame error too
            self.undecodable += 1
            return
        self.state.feed(from_telemetry([bytes(item.payload)], [t_ns / 1e9]))
        self.update(self.state)

    def mark(self, t_ns: int, record: dict[str, Any]) -> None:
        """Pass a host note on to the log; a link gap is counted."""
        mark = getattr(self.inner, "mark", None)
        if mark is not None:
            mark(t_ns, record)
        if record.get("type") == "gap":
            self.state.note_gap()
            self.update(self.state)

    def flush(self) -> None:
        flush = getattr(self.inner, "flush", None)
        if flush is not None:
            flush()


def replay(rec: Recording, state: LiveState, update: Update, speed: float = 1.0,
           sleep: Callable[[float], None] = time.sleep, clock: Callable[[], float] = time.monotonic) -> int:
    """Play ``rec`` into ``state`` one sample at a time, ``speed`` times its device time (0: at once).

    A device reset inside the recording (time going back) and a link gap cost one tick of
    waiting, not the lost time. Returns the samples played; ``state.finished`` is set at the end.
    """
    if not (speed >= 0 and math.isfinite(speed)):
        raise ValueError(f"replay speed must be a finite number >= 0, got {speed!r}")
    gaps_at = sorted(int(gp.get("after_sample", 0)) for gp in rec.gaps)
    # One tick: the median step, so a gap or a reset does not set the pace.
    tick_s = float(np.median(np.diff(rec.time_s))) if len(rec) > 1 else 0.0
    tick_s = tick_s if tick_s > 0 else 0.0
    start = clock()
    due_s = 0.0  # device seconds played so far, counted forward only
    for i in range(len(rec)):
        if i:
            dt = float(rec.time_s[i] - rec.time_s[i - 1])
            due_s += dt if 0 < dt <= 10 * tick_s else tick_s
        if speed > 0:
            wait = start + due_s / speed - clock()
            if wait > 0:
                sleep(wait)
        while gaps_at and gaps_at[0] <= i:
            gaps_at.pop(0)
            state.note_gap()
        state.feed(rec, i, i + 1)
        update(state)
    state.finished = True
    update(state)
    return len(rec)


def watch(dev: "Device", state: LiveState, update: Update, seconds: float | None = None, speed: float = 1.0,
          counters_every_s: float = 1.0, clock: Callable[[], float] = time.monotonic,
          sleep: Callable[[float], None] = time.sleep) -> float:
    """Watch ``dev`` for ``seconds`` of device time (None: until interrupted); returns the device seconds watched.

    A lockstep emulator is stepped one tick at a time, paced to ``speed`` times real time
    (0: as fast as it goes); hardware and realtime emulators run on their own clock. The
    device's counters are read every ``counters_every_s`` wall seconds. The session's frame
    sink is kept: every frame still reaches it.
    """
    if not (speed >= 0 and math.isfinite(speed)):
        raise ValueError(f"speed must be a finite number >= 0, got {speed!r}")
    tap = TelemetryTap(state, update, inner=dev.conn.sink)
    dev.set_sink(tap)
    tick_s = dev.tick_period_us / 1e6
    # Lockstep: one tick per step, so the views move every tick; otherwise pump in short waits.
    chunk_s = tick_s if dev.lockstep else max(tick_s, 0.1)
    start = clock()
    done_s = 0.0
    next_counters = start
    try:
        while seconds is None or done_s < seconds - 1e-9:
            step = chunk_s if seconds is None else min(chunk_s, seconds - done_s)
            dev.run_for(step, step_s=step)
            done_s += step
            now = clock()
            if now >= next_counters:
                state.set_device_counters(dev.link_counters())
                update(state)
                next_counters = now + counters_every_s
            if dev.lockstep and speed > 0:
                wait = start + done_s / speed - clock()
                if wait > 0:
                    sleep(wait)
    finally:
        dev.set_sink(tap.inner)
    return done_s


def latest_order(dev: "Device") -> tuple[float, float] | None:
    """(r_left, r_right) of the newest telemetry the session holds but has not handed over, or None.

    Cheap enough for a progress bar: it decodes one payload, with the host's telemetry decoder.
    """
    pending = dev.conn.events.telemetry
    if not pending:
        return None
    try:
        rec = from_telemetry([pending[-1]])
    except ProtocolError:
        return None
    return float(rec.r_left[0]), float(rec.r_right[0])
