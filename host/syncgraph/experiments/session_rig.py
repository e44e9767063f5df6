"""A :class:`~.rig.Rig` over the host's device session: robots on a serial port, or the emulator.

Everything goes through :func:`syncgraph.connect`; on the lockstep emulator ``run_for`` steps the
simulated clock, on hardware it waits in real time, so procedures are the same on both.
"""

from __future__ import annotations

from typing import Any, Sequence
from urllib.parse import parse_qsl, urlsplit

from syncgraph.errors import DeviceError, SyncgraphError
from syncgraph.proto import generated as g
from syncgraph.recording.model import Recording
from syncgraph.session import connect
from syncgraph.topology.model import Topology
from .rig import Candidate, LearnerSettings


REARM_POLICY_S = 2.0
"""Fail-safes up to this long are re-armed by the coordinator during an experiment.

The experiments run on a lossy radio (the emulator's realistic one, or a real room) where a
module now and then misses four ticks in a row and stops for a moment. Without a policy its legs
would wait at 0 for the host's arm and the trial would measure the missing arm, not the graph.
There is no attacker in an experiment, so short fail-safes are forgiven; a longer one still ends
the trial's movement, and an estop is never cleared.
"""

REARM_POLICY_REASON = ("lossy radio: a fail-safe of a tick or two from lost frames is not what the experiment "
                       "measures; longer ones and every estop still wait for the host")


def plant_of(url: str) -> str:
    """The plant behind a device URL: the emulator's ``plant`` option (realistic by default), or robots."""
    parts = urlsplit(url)
    if parts.scheme != "emu":
        return "robots"
    return dict(parse_qsl(parts.query, keep_blank_values=True)).get("plant", "realistic")


class SessionRig:
    """One connected collective for one trial."""

    def __init__(self, device: Any, modules: int) -> None:
        self.dev = device
        self.modules = modules
        self.is_emulator = bool(device.is_emulator)
        self.device_seconds = 0.0
        self._started = False
        self.choices: dict[str, Any] = {}
        self.plant = "robots"

    @classmethod
    def open(cls, url: str, modules: int) -> "SessionRig":
        """Connect to ``url``; the collective must hold at least ``modules`` modules."""
        dev = connect(url)
        try:
            have = int(dev.info.modules)
            if have and have < modules and not dev.is_emulator:
                raise SyncgraphError(f"{url}: this experiment needs {modules} modules, the coordinator drives {have}")
        except BaseException:
            dev.close()
            raise
        rig = cls(dev, modules)
        rig.plant = plant_of(url)
        return rig

    def push(self, topology: Topology) -> None:
        if not self._started:
            self.dev.set_rearm_policy(REARM_POLICY_S)
            self.choices = {"rearm_policy_max_failsafe_s": REARM_POLICY_S, "rearm_policy_reason": REARM_POLICY_REASON}
            self.dev.start()
            self._started = True
        try:
            self.dev.push(topology)
        except DeviceError as e:
            # The very first table is only pending until the next tick boundary, and a device with
            # no active table answers the session's read-back with not_found. Let one tick pass and
            # verify the read-back ourselves; anything else is a real refusal.
            if not (e.request == "table_read" and e.status == "not_found"):
                raise
            self._one_tick()
            got, _ = self.dev.read_table()
            if got != topology.table_hash():
                raise DeviceError("table_commit", f"active table hash 0x{got:08X} is not the pushed "
                                                  f"0x{topology.table_hash():08X}") from None

    def _one_tick(self) -> None:
        if self.dev.lockstep:
            self.dev.sim_step(1)
        else:
            self.dev.run_for(self.dev.tick_period_us / 1e6)

    def run(self, seconds: float) -> Recording:
        rec = self.dev.run_for(seconds)
        self.device_seconds += seconds
        n = 2 * self.modules
        if rec.angles.shape[1] != n:
            raise SyncgraphError(f"telemetry has {rec.angles.shape[1]} nodes, expected {n}: was the table pushed?")
        return rec

    def deactivate(self, module: int) -> None:
        self.dev.deactivate(module)

    def reactivate(self, module: int) -> None:
        self.dev.reactivate(module)

    def set_floor_contact(self, on: bool) -> None:
        if self.is_emulator:
            self.dev.sim_plant(g.PlantParam.floor_contact, 1.0 if on else 0.0)

    def learner_configure(self, settings: LearnerSettings, candidates: Sequence[Candidate]) -> None:
        self.dev.learner_config(settings.target_rad, settings.weight, settings.period_ms, settings.epsilon_rad,
                                settings.ucb_c, settings.lock_cycles)
        # The wire names nodes: left of module a is 2a, right of module b is 2b + 1.
        self.dev.learner_candidates([(2 * c.left, 2 * c.right + 1, c.sign) for c in candidates], clear=True)

    def learner_start(self) -> None:
        self.dev.learner_control("start")

    def learner_stop(self) -> None:
        self.dev.learner_control("stop")

    def learner_clear(self) -> None:
        self.dev.learner_control("clear_links")

    def device_stats(self) -> dict[str, int]:
        """The device's counters (empty if the link is gone): the experiments read the law comparison here."""
        try:
            return self.dev.stats()
        except (SyncgraphError, OSError):
            return {}

    def close(self) -> None:
        self.dev.close()
