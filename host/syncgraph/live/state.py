"""The state a live view shows: the latest tick, order parameters, module states, counters.

One :class:`LiveState` is fed recordings (a device session's ticks as they arrive, or
a recording replayed) and answers :meth:`LiveState.snapshot`, plain JSON-able data that
the terminal dashboard and the web page both draw, so the two views cannot disagree.

Everything shown is read off the telemetry the device sent: r and psi are the
coordinator's own order parameters, module states come from the node and run-state
flags, and the radio loss is the share of module reports the coordinator did not get
fresh in the last ticks (a stale flag). Device counters (serial and radio errors) are
added by whoever can ask the device for them (:meth:`LiveState.set_device_counters`).
"""

from __future__ import annotations

import math
from collections import deque
from enum import Enum
from typing import Any

import numpy as np

from syncgraph import phases
from syncgraph.proto import generated as g
from syncgraph.recording.model import Recording


class ModuleState(Enum):
    """What a module is doing at one tick, as its telemetry flags say (worst first)."""

    DEACTIVATED = "deactivated"  # neither sends nor receives; its legs run at their bases
    ESTOP = "estop"  # the coordinator's emergency stop is latched: every leg at 0
    FAILSAFE = "failsafe"  # the module stopped itself: commands stopped arriving
    MISSING = "missing"  # silent for longer than the coordinator's missing limit
    STALE = "stale"  # no fresh report this tick: the law used its last angles
    STOPPED = "stopped"  # the coordinator is not ticking
    ARMED = "armed"  # heard this tick and driven by the law


_FAILSAFE, _MISSING, _STALE, _ACTIVE = (int(g.NodeFlag.failsafe), int(g.NodeFlag.missing),
                                        int(g.NodeFlag.stale), int(g.NodeFlag.active))


def module_state(run_state: int, flags_left: int, flags_right: int) -> ModuleState:
    """The state of a module from the run-state flags and its two legs' node flags.

    The legs of one module share one radio report, so one bad leg makes the module bad;
    the first matching state in :class:`ModuleState`'s order wins.
    """
    both, either = flags_left & flags_right, flags_left | flags_right
    if not both & _ACTIVE:
        return ModuleState.DEACTIVATED
    if run_state & int(g.StateFlag.estop):
        return ModuleState.ESTOP
    if either & _FAILSAFE:
        return ModuleState.FAILSAFE
    if either & _MISSING:
        return ModuleState.MISSING
    if either & _STALE:
        return ModuleState.STALE
    if not run_state & int(g.StateFlag.running):
        return ModuleState.STOPPED
    return ModuleState.ARMED


RUN_STATE_NAMES = ("running", "estop", "learner", "table_pending", "locked")
"""The run-state flags a view names, in schema order."""

DEVICE_COUNTERS = ("serial_errors", "radio_bad_tag", "radio_replayed", "radio_malformed", "radio_rx_overflow",
                   "radio_tx_dropped", "radio_tx_failed", "tick_overruns")
"""Device counters a view shows when it can read them: every way a frame can be lost or refused."""


class LiveState:
    """The latest tick of a collective and a short history of its order parameters.

    Args:
        source: what is watched (a URL, or ``replay RUN``), shown in the views.
        history_s: device seconds of r(t) kept for the plot.
        loss_window_ticks: ticks over which the radio loss is counted.
    """

    def __init__(self, source: str = "", history_s: float = 30.0, loss_window_ticks: int = 40) -> None:
        if history_s <= 0 or loss_window_ticks < 1:
            raise ValueError(f"history_s must be > 0 and loss_window_ticks >= 1, got {history_s}, "
                             f"{loss_window_ticks}")
        self.source = source
        self.history_s = history_s
        self.loss_window_ticks = loss_window_ticks
        self.modules = 0
        self.updates = 0
        """Ticks fed so far (every tick is one update of the views' model)."""
        self.ticks_missed = 0
        """Ticks the device ran whose telemetry never arrived (tick numbers skipped)."""
        self.device_resets = 0
        self.link_gaps = 0
        self.device_counters: dict[str, int] = {}
        self.host_counters: dict[str, int] = {}
        self.finished = False
        self._reset_row_state()
        self._time_offset_s = 0.0
        self._history: deque[tuple[float, float, float]] = deque()
        self._loss: deque[tuple[int, int]] = deque()
        self._loss_stale = 0
        self._loss_heard = 0

    def _reset_row_state(self) -> None:
        self.tick: int | None = None
        self.time_s = math.nan
        self.run_state = 0
        self.r_left = self.r_right = math.nan
        self.psi_left = self.psi_right = math.nan
        self.angles = np.zeros(0)
        self.comparators = np.zeros(0, np.uint16)
        self.states: list[ModuleState] = []

    # ------------------------------------------------------------------ feeding
    def feed(self, rec: Recording, start: int = 0, stop: int | None = None) -> int:
        """Take samples ``start..stop`` of ``rec`` (default all) in order; returns how many were taken."""
        if rec.modules != self.modules:
            self._new_table(rec.modules)
        rows = range(len(rec))[start:stop]
        for i in rows:
            self._row(rec, i)
        return len(rows)

    def _new_table(self, modules: int) -> None:
        # Another module count: the per-module views start over (the counters go on).
        self.modules = modules
        self._loss.clear()
        self._loss_stale = self._loss_heard = 0

    def _row(self, rec: Recording, i: int) -> None:
        tick, t_s = int(rec.tick[i]), float(rec.time_s[i])
        if self.tick is not None:
            if tick <= self.tick:  # the device started again from tick 0: keep the plot's time going forward
                self.device_resets += 1
                self._time_offset_s = self._plot_time(self.time_s) - t_s
            else:
                self.ticks_missed += tick - self.tick - 1
        self.tick, self.time_s = tick, t_s
        self.run_state = int(rec.state[i])
        self.r_left, self.psi_left = float(rec.r_left[i]), float(rec.psi_left[i])
        self.r_right, self.psi_right = float(rec.r_right[i]), float(rec.psi_right[i])
        self.angles = rec.angles[i]
        self.comparators = rec.comparators[i]
        flags = rec.flags[i]
        self.states = [module_state(self.run_state, int(flags[2 * m]), int(flags[2 * m + 1]))
                       for m in range(rec.modules)]
        self._count_loss(flags)
        self._history.append((self._plot_time(t_s), self.r_left, self.r_right))
        while self._history and self._history[-1][0] - self._history[0][0] > self.history_s:
            self._history.popleft()
        self.updates += 1

    def _plot_time(self, t_s: float) -> float:
        return t_s + self._time_offset_s

    def _count_loss(self, flags: np.ndarray) -> None:
        """Radio loss: of the active modules' reports due this tick, those that did not arrive fresh."""
        active = (flags[0::2] & flags[1::2] & _ACTIVE) != 0
        stale = ((flags[0::2] | flags[1::2]) & _STALE) != 0
        due, late = int(active.sum()), int((active & stale).sum())
        self._loss.append((late, due))
        self._loss_stale += late
        self._loss_heard += due
        while len(self._loss) > self.loss_window_ticks:
            old_late, old_due = self._loss.popleft()
            self._loss_stale -= old_late
            self._loss_heard -= old_due

    def note_gap(self) -> None:
        """The link to the device was lost and came back (or a recording says it was)."""
        self.link_gaps += 1

    def set_device_counters(self, counters: dict[str, int]) -> None:
        """The device's own counters (``Device.link_counters()``): device_* and host_* entries."""
        self.device_counters = {k[len("device_"):]: int(v) for k, v in counters.items()
                                if k.startswith("device_") and k[len("device_"):] in DEVICE_COUNTERS}
        self.host_counters = {k[len("host_"):]: int(v) for k, v in counters.items() if k.startswith("host_")}

    # ------------------------------------------------------------------ reading
    @property
    def psi_diff_rad(self) -> float:
        """|psi_L - psi_R| wrapped to [0, pi] (NaN before the first tick)."""
        if math.isnan(self.psi_left):
            return math.nan
        return float(phases.phase_difference(self.psi_left, self.psi_right))

    @property
    def radio_loss(self) -> float | None:
        """Share of due module reports that were stale over the last ticks (None: none were due)."""
        return self._loss_stale / self._loss_heard if self._loss_heard else None

    def run_flags(self) -> list[str]:
        """Names of the run-state flags set at the latest tick."""
        return [n for n in RUN_STATE_NAMES if self.run_state & int(g.StateFlag[n])]

    def state_counts(self) -> dict[str, int]:
        """How many modules are in each state (states with none left out)."""
        counts: dict[str, int] = {}
        for s in self.states:
            counts[s.value] = counts.get(s.value, 0) + 1
        return counts

    def history(self) -> tuple[list[float], list[float], list[float]]:
        """(t_s, r_left, r_right) of the kept history, oldest first."""
        if not self._history:
            return [], [], []
        t, rl, rr = zip(*self._history)
        return list(t), list(rl), list(rr)

    def snapshot(self) -> dict[str, Any]:
        """Everything the views show, as JSON-able data (NaN as None)."""
        n = self.modules
        ang = self.angles if len(self.angles) == 2 * n else np.full(2 * n, math.nan)
        cmp_ = self.comparators if len(self.comparators) == 2 * n else np.zeros(2 * n, np.uint16)
        t, rl, rr = self.history()
        return _clean({
            "source": self.source, "modules": n, "tick": self.tick, "time_s": self.time_s,
            "run": self.run_flags(), "r_left": self.r_left, "r_right": self.r_right,
            "psi_left": self.psi_left, "psi_right": self.psi_right, "psi_diff": self.psi_diff_rad,
            "module_table": [{"module": m, "state": self.states[m].value if m < len(self.states) else None,
                              "theta_L": float(ang[2 * m]), "theta_R": float(ang[2 * m + 1]),
                              "cmp_L": int(cmp_[2 * m]), "cmp_R": int(cmp_[2 * m + 1])} for m in range(n)],
            "states": self.state_counts(), "radio_loss": self.radio_loss,
            "counters": {"ticks": self.updates, "ticks_missed": self.ticks_missed,
                         "device_resets": self.device_resets, "link_gaps": self.link_gaps,
                         **{f"host_{k}": v for k, v in self.host_counters.items() if k == "frame_errors"},
                         **self.device_counters},
            "history": {"t_s": t, "r_left": rl, "r_right": rr},
            "updates": self.updates, "finished": self.finished,
        })


def _clean(o: Any) -> Any:
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_clean(v) for v in o]
    return o
