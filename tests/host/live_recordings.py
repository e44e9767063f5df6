"""Recordings with known contents for the live-view tests: telemetry frames built with the
generated codec, so every flag, angle and order parameter of every tick is chosen here."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from syncgraph.proto import generated as g
from syncgraph.proto.framing import encode_frame
from syncgraph.recording.sglog import FROM_DEVICE, SglogWriter

A, S, M, F = int(g.NodeFlag.active), int(g.NodeFlag.stale), int(g.NodeFlag.missing), int(g.NodeFlag.failsafe)
RUNNING = int(g.StateFlag.running)

FINAL_STATES = ["armed", "stale", "deactivated", "missing", "failsafe"]
"""What each module of :func:`known_run` is doing at its last tick."""

_FINAL_FLAGS = [A, A | S, 0, A | S | M, A | F]


@dataclass(frozen=True)
class KnownTick:
    tick: int
    time_us: int
    state: int
    angle: tuple[int, ...]
    cmp: tuple[int, ...]
    node_flags: tuple[int, ...]
    r_left: int
    psi_left: int
    r_right: int
    psi_right: int

    def message(self) -> g.Telemetry:
        return g.Telemetry(tick=self.tick, time_us=self.time_us, table_hash=0x1234ABCD, state=self.state,
                           angle=self.angle, cmp=self.cmp, node_flags=self.node_flags, r_left=self.r_left,
                           psi_left=self.psi_left, r_right=self.r_right, psi_right=self.psi_right)


def known_ticks(modules: int = 5, ticks: int = 40, tick_us: int = 75_000, skip: tuple[int, ...] = ()) -> list[KnownTick]:
    """``ticks`` ticks of ``modules`` modules whose r grows linearly; every module is armed
    except at the last tick, where module m is in FINAL_STATES[m % 5]. Tick numbers in ``skip``
    are left out (telemetry the host never got)."""
    out = []
    for i in range(ticks):
        if i in skip:
            continue
        last = i == ticks - 1
        flags = []
        for m in range(modules):
            f = _FINAL_FLAGS[m % 5] if last else A
            flags += [f, f]
        angle = tuple((1000 * i + 7919 * n) % g.ANGLE_COUNTS for n in range(2 * modules))
        out.append(KnownTick(
            tick=i, time_us=i * tick_us, state=RUNNING, angle=angle,
            cmp=tuple(900 + 10 * n + i for n in range(2 * modules)), node_flags=tuple(flags),
            r_left=min(g.R_COUNTS, 1000 * (i + 1)), psi_left=(500 * i) % g.ANGLE_COUNTS,
            r_right=min(g.R_COUNTS, 1500 * (i + 1)), psi_right=(500 * i + 20000) % g.ANGLE_COUNTS))
    return out


def frames(ticks: list[KnownTick]) -> list[bytes]:
    return [encode_frame(t.message(), 0) for t in ticks]


def write_known_run(run: Path, modules: int = 5, ticks: int = 40) -> list[KnownTick]:
    """RUN.sglog holding :func:`known_ticks`; returns the ticks written."""
    ts = known_ticks(modules, ticks)
    with SglogWriter(run.with_name(run.name + ".sglog"), {"modules": modules}) as log:
        for i, raw in enumerate(frames(ts)):
            log.frame(FROM_DEVICE, 1_700_000_000_000_000_000 + i * 75_000_000, raw)
    return ts


def r(raw: int) -> float:
    return raw / g.R_COUNTS


def rad(raw: int) -> float:
    return raw * 2 * math.pi / g.ANGLE_COUNTS
