"""The experiments' one door to a collective: what every procedure may ask of a device.

Procedures never touch transports or messages. They get a :class:`Rig` (a device session on
a real coordinator or on the emulator, see :mod:`.session_rig`) and use only what the paper's
protocols need: push a topology, run for some device time and get the telemetry back,
deactivate and reactivate modules, switch the emulator's floor contact, and drive the onboard
edge learner. Keeping this surface small is what lets the same procedure run on robots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

from syncgraph.recording.model import Recording
from syncgraph.topology.model import Topology


@dataclass(frozen=True)
class LearnerSettings:
    """The CBE learner's parameters (paper, Materials and Methods)."""

    target_rad: float
    weight: float
    period_ms: int = 1350
    epsilon_rad: float = 0.5
    ucb_c: float = 0.5
    lock_cycles: int = 2


@dataclass(frozen=True)
class Candidate:
    """A candidate inter link between left node of module ``left`` and right node of ``right``."""

    left: int
    right: int
    sign: int


class Rig(Protocol):
    """A connected collective (robots or emulator)."""

    modules: int
    is_emulator: bool
    device_seconds: float
    """Device time advanced by ``run`` since the rig was opened."""

    def push(self, topology: Topology) -> None:
        """Replace the graph table (takes effect at the next tick boundary)."""

    def run(self, seconds: float) -> Recording:
        """Advance ``seconds`` of device time and return the telemetry received."""

    def deactivate(self, module: int) -> None:
        """Unit loss: the module neither sends nor receives; its legs run at base comparators."""

    def reactivate(self, module: int) -> None:
        """The module rejoins the graph."""

    def set_floor_contact(self, on: bool) -> None:
        """Emulator: switch the stance-arc floor load on or off (robots: legs are where they are)."""

    def learner_configure(self, settings: LearnerSettings, candidates: Sequence[Candidate]) -> None:
        """Configure the onboard learner and replace its candidate set."""

    def learner_start(self) -> None: ...

    def learner_stop(self) -> None: ...

    def learner_clear(self) -> None:
        """Remove every learned link and reset the bandit statistics."""

    def close(self) -> None: ...
