"""Closed-form airtime of a collective's radio traffic: frames per tick times airtime per frame.

The figures per frame are the schema's ``AIR_*`` constants (the emulator's airtime model reads the
same ones), combined by the IEEE 802.11 rules for DSSS (long preamble) and ERP-OFDM frames:

* on air, an ESP-NOW frame of ``L`` payload bytes carries ``L + 43`` bytes (MAC header 24, ESP-NOW
  vendor framing 15, FCS 4) after the PLCP preamble and header;
* DSSS: ``192 us + ceil(8 * (L + 43) / rate)``; OFDM: ``20 us + 4 us * ceil((22 + 8 * (L + 43)) /
  (4 * rate)) + 6 us``;
* a sender that finds the medium busy waits DIFS (SIFS + 2 slots) and a backoff of 0..CW slots,
  on average CW/2: with it, a frame *occupies* ``airtime + DIFS + CW/2 * slot`` of the channel.

The payload sizes are not typed in: they are the lengths of real sealed frames
(:func:`syncgraph.proto.framing.seal`). Two modes:

* centralized: per tick the coordinator broadcasts ``copies`` copies of ``ceil(2N / 64)`` command
  frames (down) and each module sends ``reports_per_tick`` reports (up);
* distributed: each module broadcasts ``frames_per_module_tick`` phase frames of ``payload_bytes``
  per tick, heard by every module and the gateway (across), and the gateway sends
  ``gateway_frames_per_tick`` frames (down; a heartbeat by default).

Collisions (ESP-NOW broadcast has no ACK and no retry, so a collided frame is lost):

* spread traffic (senders at independent phases): a frame is lost when another starts within a slot
  of it, ``2 * lam * slot``, or when it defers and another deferring frame draws the same backoff,
  ``rho * (1 - exp(-rho / (CW + 1)))`` with ``lam`` the frame rate and ``rho = lam * (airtime +
  DIFS)``;
* a synchronized burst (k frames ready within one airtime, e.g. modules powered on together and
  reporting on the same schedule): every sender draws its backoff once and keeps it, so a frame
  survives when no other drew the same slot, ``(1 - 1/(CW + 1)) ** (k - 1)``.

A mode *sustains* N modules at a tick when the occupancy stays within ``DEFAULT_OCCUPANCY_LIMIT``
and the spread-traffic loss within ``DEFAULT_LOSS_LIMIT``; ``sim_harness/AIRTIME.md`` has the
table and the emulator's measurements beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

from syncgraph.proto import framing
from syncgraph.proto import generated as g

DEFAULT_OCCUPANCY_LIMIT = 0.5
"""Largest fraction of a tick the traffic may occupy (airtime plus mean DIFS and backoff)."""

DEFAULT_LOSS_LIMIT = 0.1
"""Largest fraction of frames the model lets collisions take."""

TICKS_MS: tuple[float, ...] = (75.0, 20.0, 10.0)
"""The tick periods of the capacity table."""

ESPNOW_OVERHEAD_BYTES = g.AIR_MAC_HEADER_BYTES + g.AIR_ESPNOW_VENDOR_BYTES + g.AIR_FCS_BYTES
"""Bytes on air around an ESP-NOW payload."""

_DSSS = frozenset({g.PhyRate.dsss_1m, g.PhyRate.dsss_2m, g.PhyRate.dsss_5m5, g.PhyRate.dsss_11m})
_KEY = bytes(g.KEY_BYTES)


def is_dsss(rate: g.PhyRate) -> bool:
    """True for the DSSS/CCK rates (1, 2, 5.5, 11 Mbit/s)."""
    return rate in _DSSS


def rate_kbps(rate: g.PhyRate) -> int:
    """The PHY rate in kbit/s (the schema's values are 500 kbit/s units)."""
    return int(rate) * 500


def rate_mbps(rate: g.PhyRate) -> float:
    """The PHY rate in Mbit/s."""
    return rate_kbps(rate) / 1000.0


def phy_from_mbps(mbps: float) -> g.PhyRate:
    """The PHY rate of ``mbps``; raises ValueError naming the rates ESP-NOW can use."""
    for rate in g.PhyRate:
        if math.isclose(rate_mbps(rate), float(mbps)):
            return rate
    allowed = ", ".join(f"{rate_mbps(r):g}" for r in all_rates())
    raise ValueError(f"no PHY rate of {mbps:g} Mbit/s: expected one of {allowed}")


def all_rates() -> list[g.PhyRate]:
    """DSSS rates first, then OFDM, each by speed."""
    return sorted(g.PhyRate, key=lambda r: (not is_dsss(r), int(r)))


def frame_airtime_us(rate: g.PhyRate, payload_bytes: int) -> int:
    """Microseconds the channel is busy with one ESP-NOW frame of ``payload_bytes``."""
    if not 0 <= payload_bytes <= g.MAX_RADIO:
        raise ValueError(f"ESP-NOW payload of {payload_bytes} bytes: must be 0..{g.MAX_RADIO}")
    bits = 8 * (payload_bytes + ESPNOW_OVERHEAD_BYTES)
    if is_dsss(rate):
        return g.AIR_DSSS_LONG_PREAMBLE_US + g.AIR_DSSS_LONG_HEADER_US + -(-2 * bits // int(rate))
    symbols = -(-(g.AIR_OFDM_SERVICE_TAIL_BITS + bits) // (2 * int(rate)))
    return g.AIR_OFDM_PREAMBLE_US + g.AIR_OFDM_SIGNAL_US + symbols * g.AIR_OFDM_SYMBOL_US + \
        g.AIR_OFDM_SIGNAL_EXTENSION_US


@dataclass(frozen=True)
class Contention:
    """Carrier-sense timing of one PHY."""

    slot_us: int
    difs_us: int
    cw_min: int

    @property
    def mean_access_us(self) -> float:
        """DIFS plus the mean backoff (CW/2 slots): what a contending frame costs besides its airtime."""
        return self.difs_us + self.cw_min / 2.0 * self.slot_us


def contention(rate: g.PhyRate) -> Contention:
    """Slot, DIFS and minimum contention window of ``rate``'s PHY."""
    slot = g.AIR_DSSS_SLOT_US if is_dsss(rate) else g.AIR_OFDM_SLOT_US
    cw = g.AIR_DSSS_CW_MIN if is_dsss(rate) else g.AIR_OFDM_CW_MIN
    return Contention(slot_us=slot, difs_us=g.AIR_SIFS_US + 2 * slot, cw_min=cw)


# ---------------------------------------------------------------- frame sizes, measured on real frames
def _sealed_len(msg: object) -> int:
    header = g.RadioHeader(version=g.RADIO_VERSION, kind=g.RadioKind.report, network_id=1, sender=0, epoch=1,
                           counter=1)
    return len(framing.seal(header, msg, _KEY))


def command_frame_bytes(nodes: int) -> int:
    """ESP-NOW payload of a command frame carrying ``nodes`` comparators."""
    if not 1 <= nodes <= g.RADIO_CMP_PER_FRAME:
        raise ValueError(f"a command frame carries 1..{g.RADIO_CMP_PER_FRAME} comparators, not {nodes}")
    return _sealed_len(g.RadioCommand(cmp=[0] * nodes))


def report_frame_bytes() -> int:
    """ESP-NOW payload of a module's report."""
    return _sealed_len(g.RadioReport())


def phase_frame_bytes() -> int:
    """ESP-NOW payload of a module's phase report (distributed mode)."""
    return _sealed_len(g.RadioPhase())


def heartbeat_frame_bytes() -> int:
    """ESP-NOW payload of the coordinator's heartbeat."""
    return _sealed_len(g.RadioHeartbeat())


# ---------------------------------------------------------------- per-tick load
@dataclass(frozen=True)
class Flow:
    """Frames of one size sent each tick in one direction."""

    direction: str  # "down" (coordinator/gateway to modules), "up" (modules to coordinator), "across"
    what: str
    frames_per_tick: float
    payload_bytes: int


@dataclass(frozen=True)
class Load:
    """The radio traffic of one tick and what it costs the channel."""

    mode: str
    modules: int
    tick_us: int
    rate: g.PhyRate
    flows: tuple[Flow, ...] = field(default_factory=tuple)

    def frames_per_tick(self, direction: str | None = None) -> float:
        """Frames per tick, of one direction or all."""
        return sum(f.frames_per_tick for f in self.flows if direction in (None, f.direction))

    def airtime_us(self, direction: str | None = None) -> float:
        """Airtime per tick: frames per tick times airtime per frame."""
        return sum(f.frames_per_tick * frame_airtime_us(self.rate, f.payload_bytes)
                   for f in self.flows if direction in (None, f.direction))

    def occupancy_us(self, direction: str | None = None) -> float:
        """Airtime per tick plus each frame's mean DIFS and backoff."""
        access = contention(self.rate).mean_access_us
        return self.airtime_us(direction) + access * self.frames_per_tick(direction)

    @property
    def utilisation(self) -> float:
        """Fraction of the tick the medium carries frames (what the emulator's busy fraction measures)."""
        return self.airtime_us() / self.tick_us

    @property
    def occupancy(self) -> float:
        """Fraction of the tick the traffic occupies, access time included."""
        return self.occupancy_us() / self.tick_us

    @property
    def spread_loss(self) -> float:
        """Fraction of frames lost in collisions when the senders' phases are independent."""
        return spread_loss(self.rate, self.frames_per_tick() / self.tick_us, self.mean_airtime_us)

    @property
    def mean_airtime_us(self) -> float:
        """Airtime of the average frame."""
        frames = self.frames_per_tick()
        return self.airtime_us() / frames if frames else 0.0


def spread_loss(rate: g.PhyRate, frames_per_us: float, airtime_us: float) -> float:
    """Collision loss of frames sent at independent moments, ``frames_per_us`` of them on average."""
    c = contention(rate)
    rho = frames_per_us * (airtime_us + c.difs_us)
    loss = 2.0 * frames_per_us * c.slot_us + rho * (1.0 - math.exp(-rho / (c.cw_min + 1)))
    return min(1.0, loss)


def burst_delivered(rate: g.PhyRate, frames: int) -> float:
    """Fraction of ``frames`` ready together that get through: each keeps the backoff slot it drew."""
    if frames < 1:
        raise ValueError(f"a burst has at least one frame, not {frames}")
    return (1.0 - 1.0 / (contention(rate).cw_min + 1)) ** (frames - 1)


def _check(modules: int, tick_us: int) -> None:
    if modules < 1:
        raise ValueError(f"modules must be at least 1, not {modules}")
    if tick_us <= 0:
        raise ValueError(f"tick must be positive, not {tick_us} us")


def centralized(modules: int, tick_us: int, rate: g.PhyRate, *, reports_per_tick: float = 1.0,
                command_copies: int = 2) -> Load:
    """Coordinator-driven collective: command broadcasts down, one report stream per module up."""
    _check(modules, tick_us)
    if command_copies < 1:
        raise ValueError(f"command_copies must be at least 1, not {command_copies}")
    if reports_per_tick < 0:
        raise ValueError(f"reports_per_tick must not be negative, not {reports_per_tick}")
    nodes = 2 * modules
    full, rest = divmod(nodes, g.RADIO_CMP_PER_FRAME)
    flows = []
    if full:
        flows.append(Flow("down", "command", float(full * command_copies),
                          command_frame_bytes(g.RADIO_CMP_PER_FRAME)))
    if rest:
        flows.append(Flow("down", "command", float(command_copies), command_frame_bytes(rest)))
    flows.append(Flow("up", "report", modules * reports_per_tick, report_frame_bytes()))
    return Load("centralized", modules, tick_us, rate, tuple(flows))


def distributed(modules: int, tick_us: int, rate: g.PhyRate, *, frames_per_module_tick: float = 1.0,
                payload_bytes: int | None = None, gateway_frames_per_tick: float = 1.0,
                gateway_payload_bytes: int | None = None) -> Load:
    """Coordinator-free collective: every module broadcasts its phase each tick; a gateway listens.

    ``payload_bytes`` defaults to the size of a phase report and ``gateway_payload_bytes`` to a
    heartbeat's (the gateway sends heartbeats instead of commands in distributed mode).
    """
    _check(modules, tick_us)
    if frames_per_module_tick < 0 or gateway_frames_per_tick < 0:
        raise ValueError("frames per tick must not be negative")
    phase = phase_frame_bytes() if payload_bytes is None else payload_bytes
    gateway = heartbeat_frame_bytes() if gateway_payload_bytes is None else gateway_payload_bytes
    flows = [Flow("across", "phase", modules * frames_per_module_tick, phase)]
    if gateway_frames_per_tick > 0:
        flows.append(Flow("down", "gateway", gateway_frames_per_tick, gateway))
    return Load("distributed", modules, tick_us, rate, tuple(flows))


MODES: dict[str, Callable[..., Load]] = {"centralized": centralized, "distributed": distributed}


@dataclass(frozen=True)
class Capacity:
    """The largest collective a mode sustains at one tick and PHY rate, and what limits it."""

    mode: str
    rate: g.PhyRate
    tick_us: int
    modules: int          # largest N within MAX_MODULES that the channel sustains (0: none)
    air_modules: int      # the same without the MAX_MODULES cap
    limited_by: str       # "airtime", "contention" (DIFS and backoff outweigh airtime), "collisions" or "MAX_MODULES"
    occupancy: float      # of the `modules` collective
    utilisation: float
    loss: float           # spread-traffic collision loss of the `modules` collective


def largest_sustained(mode: str, tick_us: int, rate: g.PhyRate, *,
                      limit: float = DEFAULT_OCCUPANCY_LIMIT, loss_limit: float = DEFAULT_LOSS_LIMIT,
                      **mode_args: float) -> Capacity:
    """The largest N of ``mode`` within the occupancy and loss limits at ``tick_us`` and ``rate``."""
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}: expected one of {', '.join(MODES)}")
    if not 0 < limit <= 1:
        raise ValueError(f"occupancy limit must be in (0, 1], not {limit}")
    if not 0 < loss_limit <= 1:
        raise ValueError(f"loss limit must be in (0, 1], not {loss_limit}")
    load_of = MODES[mode]

    def fits(load: Load) -> bool:
        return load.occupancy <= limit and load.spread_loss <= loss_limit

    # Occupancy and loss grow with N; search past the cap so the table can say how much room is left.
    n = 0
    hard_stop = 64 * g.MAX_MODULES
    while n < hard_stop and fits(load_of(n + 1, tick_us, rate, **mode_args)):
        n += 1
    capped = min(n, g.MAX_MODULES)
    if n >= g.MAX_MODULES:
        why = "MAX_MODULES"
    else:
        over = load_of(n + 1, tick_us, rate, **mode_args)
        if over.occupancy > limit:
            access = over.occupancy_us() - over.airtime_us()
            why = "contention" if access > over.airtime_us() else "airtime"
        else:
            why = "collisions"
    shown = load_of(max(capped, 1), tick_us, rate, **mode_args)
    return Capacity(mode, rate, tick_us, capped, n, why, shown.occupancy if capped else 0.0,
                    shown.utilisation if capped else 0.0, shown.spread_loss if capped else 0.0)


def capacity_table(rates: Sequence[g.PhyRate] | None = None, ticks_ms: Sequence[float] = TICKS_MS, *,
                   limit: float = DEFAULT_OCCUPANCY_LIMIT, loss_limit: float = DEFAULT_LOSS_LIMIT,
                   modes: Sequence[str] = ("centralized", "distributed"),
                   mode_args: dict[str, dict[str, float]] | None = None) -> list[Capacity]:
    """Largest sustained N for every mode, PHY rate and tick."""
    args = mode_args or {}
    return [largest_sustained(m, int(round(t * 1000)), r, limit=limit, loss_limit=loss_limit, **args.get(m, {}))
            for m in modes for r in (rates or all_rates()) for t in ticks_ms]


def format_table(rows: Sequence[Capacity], ticks_ms: Sequence[float] = TICKS_MS) -> str:
    """A Markdown table: one row per mode and rate, one column per tick (N, or N+ when capped)."""
    head = ("| mode | PHY | module frame airtime | " + " | ".join(f"N at {t:g} ms" for t in ticks_ms)
            + " |")
    lines = [head, "|" + "---|" * (3 + len(ticks_ms))]
    by_key: dict[tuple[str, g.PhyRate], dict[int, Capacity]] = {}
    for c in rows:
        by_key.setdefault((c.mode, c.rate), {})[c.tick_us] = c
    for (mode, rate), cells in by_key.items():
        cols = []
        for t in ticks_ms:
            c = cells[int(round(t * 1000))]
            cols.append(f"{c.modules} (cap; air {c.air_modules})" if c.limited_by == "MAX_MODULES"
                        else f"{c.modules} ({c.limited_by})")
        air = frame_airtime_us(rate, report_frame_bytes() if mode == "centralized" else phase_frame_bytes())
        lines.append(f"| {mode} | {rate_mbps(rate):g} Mbit/s {'DSSS' if is_dsss(rate) else 'OFDM'} | "
                     f"{air} us | " + " | ".join(cols) + " |")
    return "\n".join(lines)
