"""A tiny stand-in collective for testing experiment procedures without the emulator.

It is the paper's law as a discrete map (zero-order hold over a 75 ms tick) with a linear
leg (0 Hz at comparator 500, 2 Hz at 1000, times a seeded per-leg scale with 10 % spread),
unit deactivation with stale angles, an optional stance-arc slow-down, and a small CBE learner
following the paper's rules. It checks procedure logic only; physics claims are tested against
the real emulator.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from syncgraph.experiments.rig import Candidate, LearnerSettings
from syncgraph.recording.model import Recording, from_angles
from syncgraph.topology.model import Topology

TICK_S = 0.075


class FakeRig:
    is_emulator = True

    def __init__(self, url: str, modules: int, seed: int) -> None:
        self.modules = modules
        self.device_seconds = 0.0
        rng = np.random.default_rng(seed)
        n = 2 * modules
        self.scale = rng.normal(1.0, 0.1, n)
        self.theta = rng.uniform(0, 2 * math.pi, n)
        self.seen = self.theta.copy()
        self.active = np.ones(n, dtype=bool)
        self.bases = np.full(n, 1000.0)
        self.w = np.zeros((n, n))  # w[dst, src]
        self.floor = False
        self.t = 0.0
        self.tick = 0
        self.learner: dict | None = None
        self.learned: dict[int, int] = {}

    # ------------------------------------------------------------------ rig API
    def push(self, topology: Topology) -> None:
        assert topology.modules == self.modules
        self.bases = np.asarray(topology.bases, dtype=float)
        self.w = np.zeros_like(self.w)
        for e in topology.edges:
            self.w[e.dst, e.src] = e.weight

    def deactivate(self, module: int) -> None:
        self.active[2 * module: 2 * module + 2] = False

    def reactivate(self, module: int) -> None:
        self.active[2 * module: 2 * module + 2] = True

    def set_floor_contact(self, on: bool) -> None:
        self.floor = on

    def learner_configure(self, settings: LearnerSettings, candidates: Sequence[Candidate]) -> None:
        self.learner = {"s": settings, "c": list(candidates), "running": False}
        self.learner_clear()

    def learner_start(self) -> None:
        assert self.learner is not None
        self.learner.update(running=True, locked=False, t=0, next_tick=self.tick, trying=None, confirm=0)

    def learner_stop(self) -> None:
        if self.learner:
            self.learner["running"] = False

    def learner_clear(self) -> None:
        self.learned = {}
        if self.learner:
            n = len(self.learner["c"])
            self.learner.update(sum=np.zeros(n), cnt=np.zeros(n), t=0, trying=None, confirm=0, locked=False)

    def close(self) -> None:
        pass

    def run(self, seconds: float) -> Recording:
        ticks = int(round(seconds / TICK_S))
        ts, th, ac = [], [], []
        events: list[dict] = []
        for _ in range(ticks):
            self.seen = np.where(self.active, self.theta, self.seen)
            if self.learner and self.learner["running"] and self.tick >= self.learner["next_tick"]:
                ev = self._decide()
                if ev:
                    events.append(ev)
            cmp = self.bases + (self._weights() * np.sin(self.seen[None, :] - self.seen[:, None])).sum(axis=1)
            cmp = np.where(self.active, np.clip(cmp, 0, 2000), self.bases)
            for _ in range(3):
                f = np.maximum(0.0, -2.0 + 0.004 * cmp) * self.scale
                if self.floor:
                    f = f * np.where(np.mod(self.theta, 2 * math.pi) > 1.5 * math.pi, 0.8, 1.0)
                self.theta = np.mod(self.theta + 2 * math.pi * f * TICK_S / 3, 2 * math.pi)
            ts.append(self.t)
            th.append(self.seen.copy())
            ac.append(self.active.copy())
            self.t += TICK_S
            self.tick += 1
        self.device_seconds += ticks * TICK_S
        n = 2 * self.modules
        return from_angles(np.array(ts), np.array(th).reshape(-1, n), np.array(ac).reshape(-1, n), events)

    # ------------------------------------------------------------------ internals
    def _weights(self) -> np.ndarray:
        w = self.w.copy()
        if self.learner:
            s = self.learner["s"]
            for i, on in self.learned.items():
                c = self.learner["c"][i]
                a, b = 2 * c.left, 2 * c.right + 1
                w[a, b] += c.sign * s.weight
                w[b, a] += c.sign * s.weight
        return w

    def _error(self) -> float:
        s = self.learner["s"]
        zl = np.exp(1j * self.seen[0::2]).sum()
        zr = np.exp(1j * self.seen[1::2]).sum()
        d = math.atan2(zl.imag, zl.real) - math.atan2(zr.imag, zr.real) - s.target_rad
        return abs(math.atan2(math.sin(d), math.cos(d)))

    def _decide(self) -> dict | None:
        L = self.learner
        s = L["s"]
        L["next_tick"] = self.tick + int(round(s.period_ms / 1000 / TICK_S))
        err = self._error()
        L["t"] += 1
        action, cand, reward, before = "try_link", 0xFF, 0.0, err
        if L["trying"] is not None:
            i, before = L["trying"]
            reward = before - err
            L["sum"][i] += reward
            L["cnt"][i] += 1
            if reward > 0:
                action = "keep"
            else:
                action = "remove"
                self.learned.pop(i, None)
            cand = i
            L["trying"] = None
            return self._event(L, cand, action, reward, before, err)
        if err < s.epsilon_rad:
            L["confirm"] += 1
            if L["confirm"] >= s.lock_cycles:
                L["locked"], L["running"] = True, False
                return self._event(L, cand, "lock", 0.0, err, err)
            return self._event(L, cand, "confirm", 0.0, err, err)
        L["confirm"] = 0
        free = [i for i in range(len(L["c"])) if i not in self.learned]
        if not free:
            return None
        untried = [i for i in free if L["cnt"][i] == 0]
        if untried:
            i = untried[0]
        else:
            ucb = [L["sum"][j] / L["cnt"][j] + s.ucb_c * math.sqrt(math.log(L["t"]) / L["cnt"][j]) for j in free]
            i = free[int(np.argmax(ucb))]
        self.learned[i] = 1
        L["trying"] = (i, err)
        return self._event(L, i, "try_link", 0.0, err, err)

    def _event(self, L: dict, cand: int, action: str, reward: float, before: float, after: float) -> dict:
        # The fields of a learner_event as a recording holds them, with the device time of the decision.
        pos = sum(1 for i in self.learned if L["c"][i].sign > 0)
        return {"t_s": self.t, "tick": self.tick, "decision": L["t"], "candidate": cand, "action": action,
                "reward": reward, "error_before_rad": before, "error_after_rad": after, "positive": pos,
                "negative": len(self.learned) - pos}


def install() -> None:
    """Make ``fake://`` URLs open a FakeRig."""
    from syncgraph.experiments.common import register_rig_factory

    register_rig_factory("fake", FakeRig)
