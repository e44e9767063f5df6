"""A recording: the telemetry of a run as numpy arrays, plus learner events and logs.

The one container of telemetry on the host: a device session returns it, files
store it, plots draw it and the experiments analyse it (joining the runs of a
trial with :meth:`Recording.extend` and naming instants with :meth:`Recording.mark`).

Arrays are indexed ``[sample]`` or ``[sample, node]`` with nodes in wire order
(``node = 2 * module + side``); :meth:`Recording.angles_of` picks a subgraph.
Angles are radians in [0, 2*pi); order parameters are r in [0, 1] and psi in
[0, 2*pi).

One time axis per recording: ``time_s`` and ``tick`` only ever increase, across
link gaps and device resets. A device that reset starts counting again from its
boot; its samples are moved by a carried offset (see :func:`continue_time_axis`)
so that they follow the samples before the gap, and ``segment`` says which
stretch between gaps each sample belongs to. ``device_time_s`` and ``device_tick``
keep what the device itself sent.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from syncgraph import phases
from syncgraph.proto import generated as g
from syncgraph.proto.telemetry import decode_telemetry_batch

TWO_PI = 2.0 * math.pi


@dataclass
class Recording:
    """Telemetry of one run.

    Attributes:
        modules: modules in the table (nodes = 2 * modules).
        time_s: device time of each tick, seconds.
        tick: device tick index.
        table_hash: active table hash per sample.
        state: state flags (StateFlag bits) per sample.
        angles: (T, nodes) leg angles, radians in [0, 2*pi).
        comparators: (T, nodes) comparator sent per node.
        flags: (T, nodes) NodeFlag bits.
        r_left, psi_left, r_right, psi_right: order parameter of each subgraph.
        host_rx_s: host receive time (Unix seconds) of each sample.
        learner_events: one dict per learner decision, its fields plus ``t_s``: the device time of
            its tick, placed on the telemetry's tick/time line (NaN with fewer than two samples).
        logs: device log lines (dicts with level and text).
        gaps: link losses during the run (see :mod:`syncgraph.session.reconnect`), each with
            ``after_sample`` (index of the first sample after the gap), ``last_tick`` /
            ``first_tick`` around it (None at an end) and ``device_reset`` (the tick went back).
        marks: named instants added by the host, (device time, label, payload) tuples.
        segment: stretch between link gaps of each sample (0 before the first gap, +1 at each).
        device_tick, device_time_s: tick and time exactly as the device sent them (they start
            again after a device reset; ``tick`` and ``time_s`` carry on).
    """

    modules: int
    time_s: np.ndarray
    tick: np.ndarray
    table_hash: np.ndarray
    state: np.ndarray
    angles: np.ndarray
    comparators: np.ndarray
    flags: np.ndarray
    r_left: np.ndarray
    psi_left: np.ndarray
    r_right: np.ndarray
    psi_right: np.ndarray
    host_rx_s: np.ndarray
    learner_events: list[dict[str, Any]] = field(default_factory=list)
    logs: list[dict[str, Any]] = field(default_factory=list)
    gaps: list[dict[str, Any]] = field(default_factory=list)
    marks: list[tuple[float, str, Any]] = field(default_factory=list)
    segment: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    device_tick: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    device_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        # Recordings built without a time axis of their own (a model, a test, one segment) are
        # one segment in the device's own time.
        t = len(self)
        if self.segment.shape[0] != t:
            self.segment = np.zeros(t, np.int64)
        if self.device_tick.shape[0] != t:
            self.device_tick = np.asarray(self.tick, np.int64).copy()
        if self.device_time_s.shape[0] != t:
            self.device_time_s = np.asarray(self.time_s, np.float64).copy()

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    @property
    def nodes(self) -> int:
        """Nodes per sample."""
        return 2 * self.modules

    @property
    def active(self) -> np.ndarray:
        """(T, nodes) bool: the node's module is active."""
        return (self.flags & int(g.NodeFlag.active)) != 0

    @property
    def active_modules(self) -> np.ndarray:
        """(T, modules) bool: the module is active (its two legs share one flag)."""
        a = self.active
        return a[:, 0::2] & a[:, 1::2]

    def angles_of(self, side: int) -> np.ndarray:
        """(T, modules) angles of one subgraph (0 left, 1 right)."""
        return self.angles[:, side::2]

    @property
    def left(self) -> np.ndarray:
        """(T, modules) left-leg angles."""
        return self.angles_of(0)

    @property
    def right(self) -> np.ndarray:
        """(T, modules) right-leg angles."""
        return self.angles_of(1)

    def phase_difference(self) -> np.ndarray:
        """psi_left - psi_right wrapped to (-pi, pi]."""
        return phases.phase_difference(self.psi_left, self.psi_right, signed=True)

    def duration_s(self) -> float:
        """Device time from the first sample to the last, gaps included (0 for fewer than two samples)."""
        return float(self.time_s[-1] - self.time_s[0]) if len(self) > 1 else 0.0

    def tick_period_s(self) -> float:
        """The tick period the samples show (median time per tick), or the protocol's default tick."""
        return tick_period_of(self.tick, self.time_s)

    def telemetry_s(self) -> float:
        """Device time the samples stand for: one tick period per sample (gaps not counted)."""
        return len(self) * self.tick_period_s()

    def segment_starts(self) -> np.ndarray:
        """Index of the first sample of every segment after the first (where a plot breaks its lines)."""
        return np.flatnonzero(np.diff(self.segment) != 0) + 1 if len(self) > 1 else np.zeros(0, np.int64)

    def slice(self, start: int, stop: int | None = None) -> "Recording":
        """Samples start..stop (learner events, logs and marks are kept whole)."""
        return self._select(np.s_[start:stop], list(self.learner_events), list(self.marks))

    def window(self, t0: float, t1: float) -> "Recording":
        """Samples with t0 <= time_s < t1, with the learner events and marks of that span."""
        sel = (self.time_s >= t0) & (self.time_s < t1)
        return self._select(sel, [e for e in self.learner_events if t0 <= e["t_s"] < t1],
                            [m for m in self.marks if t0 <= m[0] < t1])

    def _select(self, s: Any, events: list[dict[str, Any]], marks: list[tuple[float, str, Any]]) -> "Recording":
        return Recording(self.modules, self.time_s[s], self.tick[s], self.table_hash[s], self.state[s],
                         self.angles[s], self.comparators[s], self.flags[s], self.r_left[s], self.psi_left[s],
                         self.r_right[s], self.psi_right[s], self.host_rx_s[s], events,
                         list(self.logs), list(self.gaps), marks, self.segment[s], self.device_tick[s],
                         self.device_time_s[s])

    def mark(self, label: str, payload: Any = None, t_s: float | None = None) -> None:
        """Name an instant (default: the last sample recorded so far)."""
        if t_s is None:
            t_s = float(self.time_s[-1]) if len(self) else 0.0
        self.marks.append((float(t_s), label, payload))

    def extend(self, later: "Recording") -> None:
        """Append a later run of the same collective in place (a trial made of several runs)."""
        joined = Recording.concat([self, later])
        for f in dataclasses.fields(self):
            setattr(self, f.name, getattr(joined, f.name))

    @staticmethod
    def concat(parts: Sequence["Recording"]) -> "Recording":
        """Join recordings of the same collective in order."""
        if not parts:
            raise ValueError("nothing to concatenate")
        first = parts[0]
        for p in parts[1:]:
            if p.modules != first.modules:
                raise ValueError(f"cannot join a {p.modules}-module recording to a {first.modules}-module one")
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts])  # noqa: E731
        gaps, offset, segments, seg0 = [], 0, [], 0
        for p in parts:
            gaps += [dict(gp, after_sample=gp["after_sample"] + offset) for gp in p.gaps]
            offset += len(p)
            # A later part goes on in the segment the one before ended in; its own gaps add segments.
            segments.append(p.segment + seg0)
            seg0 += int(p.segment[-1]) if len(p) else 0
        return Recording(first.modules, cat("time_s"), cat("tick"), cat("table_hash"), cat("state"),
                         cat("angles"), cat("comparators"), cat("flags"), cat("r_left"), cat("psi_left"),
                         cat("r_right"), cat("psi_right"), cat("host_rx_s"),
                         [e for p in parts for e in p.learner_events], [x for p in parts for x in p.logs], gaps,
                         [m for p in parts for m in p.marks], np.concatenate(segments), cat("device_tick"),
                         cat("device_time_s"))

    @staticmethod
    def empty(modules: int) -> "Recording":
        """A recording with no samples."""
        n = 2 * modules
        z = np.zeros(0)
        return Recording(modules, z, z.astype(np.int64), z.astype(np.uint32), z.astype(np.uint8),
                         np.zeros((0, n)), np.zeros((0, n), np.uint16), np.zeros((0, n), np.uint8),
                         z, z, z, z, z)


def message_dict(msg: Any) -> dict[str, Any]:
    """A decoded message as plain JSON-able data (enum values by name)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(msg):
        k, v = f.name, getattr(msg, f.name)
        if hasattr(v, "name") and hasattr(v, "value"):
            v = v.name
        elif isinstance(v, (bytes, bytearray)):
            v = v.hex()
        elif isinstance(v, tuple):
            v = list(v)
        elif isinstance(v, float):
            v = float(v)
        out[k] = v
    return out


def from_telemetry(payloads: Sequence[bytes], rx_s: Sequence[float] | None = None,
                   learner: Sequence[Any] = (), logs: Sequence[Any] = (), modules: int | None = None,
                   gaps: Sequence[dict[str, Any]] = ()) -> Recording:
    """Build a recording from raw telemetry payloads (in arrival order).

    Samples whose node count differs from the last sample's (a new table with
    another module count arrived mid-run) are dropped so arrays stay rectangular;
    ``modules`` forces the count to keep. So are the samples at the start of each
    segment in which no module has been heard yet (every node ``missing``: the
    device's first tick after boot carries angles and comparators of 0, not a
    measurement). ``gaps`` (``after_sample`` counting payloads) are re-indexed to
    the kept samples and given the ticks around them; the time axis is carried
    across them (:func:`continue_time_axis`).
    """
    b = decode_telemetry_batch(list(payloads))
    if modules is None:
        modules = int(b.nodes[-1]) // 2 if len(b) else 0
    n = 2 * modules
    keep = np.flatnonzero(b.nodes == n) if len(b) else np.zeros(0, np.int64)
    rx = np.asarray(rx_s if rx_s is not None else np.zeros(len(b)), dtype=np.float64)
    cuts = [int(gp.get("after_sample", 0)) for gp in gaps]
    if len(keep) and n:
        keep = keep[_heard(b.node_flags[keep, :n], np.searchsorted(keep, cuts))]
    if not len(keep):
        rec = Recording.empty(modules)
    else:
        r_l, psi_l, r_r, psi_r = b.order()
        rec = Recording(
            modules=modules,
            time_s=b.time_s()[keep],
            tick=b.tick[keep].astype(np.int64),
            table_hash=b.table_hash[keep],
            state=b.state[keep],
            angles=b.angle_rad()[keep, :n],
            comparators=b.cmp[keep, :n],
            flags=b.node_flags[keep, :n],
            r_left=np.asarray(r_l, np.float64)[keep], psi_left=np.asarray(psi_l, np.float64)[keep],
            r_right=np.asarray(r_r, np.float64)[keep], psi_right=np.asarray(psi_r, np.float64)[keep],
            host_rx_s=rx[keep],
        )
    rec.gaps = [_place_gap(gp, keep, rec.tick) for gp in gaps]
    continue_time_axis(rec)
    rec.learner_events = [_timed_event(message_dict(m), rec) for m in learner]
    rec.logs = [message_dict(m) for m in logs]
    return rec


def _heard(flags: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Mask of the samples to keep: in each segment (``cuts`` are the first samples after gaps),
    from the first sample in which some node is not ``missing`` on."""
    missing = (flags & int(g.NodeFlag.missing)) != 0
    unheard = missing.all(axis=1)
    keep = np.ones(len(flags), bool)
    bounds = [0] + sorted({int(c) for c in cuts if 0 < c < len(flags)}) + [len(flags)]
    for a, b in zip(bounds, bounds[1:]):
        heard = np.flatnonzero(~unheard[a:b])
        keep[a:a + (int(heard[0]) if len(heard) else b - a)] = False
    return keep


def _place_gap(gap: dict[str, Any], keep: np.ndarray, tick: np.ndarray) -> dict[str, Any]:
    """The gap with after_sample counted in kept samples, and the (device) ticks either side."""
    i = int(np.searchsorted(keep, int(gap.get("after_sample", 0)))) if len(keep) else 0
    last = int(tick[i - 1]) if i > 0 else None
    first = int(tick[i]) if i < len(tick) else None
    return dict(gap, after_sample=i, last_tick=last, first_tick=first,
                device_reset=bool(last is not None and first is not None and first <= last))


def tick_period_of(tick: np.ndarray, time_s: np.ndarray) -> float:
    """Median device time per tick between consecutive samples (the protocol's default tick if none)."""
    if len(tick) > 1:
        dt, dn = np.diff(np.asarray(time_s, float)), np.diff(np.asarray(tick, float))
        ok = (dn > 0) & (dt > 0)
        if ok.any():
            return float(np.median(dt[ok] / dn[ok]))
    return g.TICK_DEFAULT_US / 1e6


def continue_time_axis(rec: Recording) -> None:
    """Number the segments and carry ``time_s`` and ``tick`` across device resets, in place.

    Each gap starts a new segment. A segment whose device time or tick does not go
    on from the samples before it (the device reset and counts from its boot again)
    is moved by one offset for all its samples: it begins where the host saw it
    begin, the outage measured on the host's clock (``host_rx_s``); in lockstep,
    where device time stands still while nobody steps it, it begins after the
    device time the reset device has counted itself. Either way at least one tick
    period after the last sample before the gap. The offsets are stored in each
    gap (``time_offset_s``, ``tick_offset``); ``device_time_s`` and
    ``device_tick`` keep the device's own values.
    """
    t = len(rec)
    rec.device_time_s = np.asarray(rec.time_s, np.float64).copy()
    rec.device_tick = np.asarray(rec.tick, np.int64).copy()
    rec.segment = np.zeros(t, np.int64)
    if not rec.gaps:
        return
    period = tick_period_of(rec.tick, rec.time_s)
    time_s, tick = rec.device_time_s.copy(), rec.device_tick.copy()
    for gp in rec.gaps:
        a = int(gp["after_sample"])
        rec.segment[a:] += 1
        gp["time_offset_s"], gp["tick_offset"] = 0.0, 0
        if a <= 0 or a >= t:
            continue
        if time_s[a] > time_s[a - 1] and tick[a] > tick[a - 1]:
            continue  # the device kept counting through the gap
        if gp.get("lockstep"):
            step = max(period, float(rec.device_time_s[a]))
        else:
            wall = float(rec.host_rx_s[a] - rec.host_rx_s[a - 1])
            step = max(period, wall if math.isfinite(wall) else 0.0)
        dt = float(time_s[a - 1]) + step - float(time_s[a])
        dn = int(tick[a - 1]) + max(1, int(round(step / period))) - int(tick[a])
        time_s[a:] += dt
        tick[a:] += dn
        gp["time_offset_s"], gp["tick_offset"] = dt, dn
    rec.time_s, rec.tick = time_s, tick


def _timed_event(event: dict[str, Any], rec: Recording) -> dict[str, Any]:
    """The event with ``t_s``: its tick read off the telemetry's tick/time line.

    The event carries the device's own tick, which starts again after a device reset: it is
    placed in the last segment whose device ticks reach it (the events come in arrival order,
    so a later one belongs to the later segment when the ticks are ambiguous).
    """
    if len(rec) < 2:
        return dict(event, t_s=math.nan)  # one sample or none: no line to place the tick on
    k = float(event["tick"])
    seg = rec.segment
    chosen = np.ones(len(rec), bool)
    for s in np.unique(seg)[::-1]:
        part = seg == s
        if part.sum() >= 2 and k <= float(rec.device_tick[part].max()) + 1:
            chosen = part
            break
    t = float(np.interp(k, rec.device_tick[chosen].astype(float), rec.time_s[chosen]))
    return dict(event, t_s=t)


def from_angles(time_s: Any, angles: Any, active: Any | None = None,
                learner_events: Sequence[dict[str, Any]] = ()) -> Recording:
    """A recording from angles alone (a model or a test, not a device): ticks count samples,
    comparators are 0, order parameters are those of the active legs of each subgraph."""
    time_s = np.asarray(time_s, dtype=float)
    angles = np.asarray(angles, dtype=float)
    if angles.ndim != 2 or angles.shape[0] != time_s.shape[0] or angles.shape[1] % 2:
        raise ValueError(f"angles must be (samples, 2*modules); got {angles.shape} for {time_s.shape[0]} samples")
    act = np.ones(angles.shape, bool) if active is None else np.asarray(active, dtype=bool)
    if act.shape != angles.shape:
        raise ValueError(f"active flags {act.shape} do not match angles {angles.shape}")
    t = len(time_s)
    flags = np.where(act, int(g.NodeFlag.active), 0).astype(np.uint8)
    r_l, psi_l = phases.order_r_psi(angles[:, 0::2], act[:, 0::2])
    r_r, psi_r = phases.order_r_psi(angles[:, 1::2], act[:, 1::2])
    return Recording(angles.shape[1] // 2, time_s, np.arange(t, dtype=np.int64), np.zeros(t, np.uint32),
                     np.zeros(t, np.uint8), angles, np.zeros(angles.shape, np.uint16), flags,
                     np.asarray(r_l, float), np.asarray(psi_l, float), np.asarray(r_r, float),
                     np.asarray(psi_r, float), np.zeros(t), list(learner_events))
