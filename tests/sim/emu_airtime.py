"""The emulator's airtime model measured over a window of ticks, next to the closed-form model.

One run: an N-module collective at one tick and PHY rate, either centralized (a table pushed and
started, every module reporting once per tick) or distributed (the synthetic phase traffic of
``--synthetic-phase``, reports slowed to one a second and counted in the model). The medium's busy
fraction comes from the coordinator's stats reply, read after a warm-up and again after the
window: busy_ppm is a fraction since power-on, so the window's busy time is the difference of
fraction times elapsed time (elapsed time is ticks times the tick period; the unknown power-on
offset of the first tick multiplies the change of the fraction over the window and drops out to
well under a thousandth).
"""
from __future__ import annotations

from dataclasses import dataclass

from emu_client import EmuClient, complete_subgraph_edges
from syncgraph import airtime
from syncgraph.proto import generated as g

SLOW_REPORT_US = 1_000_000
"""Report period of the distributed runs: the modules' own reports, kept out of the way."""


@dataclass(frozen=True)
class Measured:
    mode: str
    modules: int
    tick_ms: float
    mbps: float
    seed: int
    model_utilisation: float     # closed form: frames per tick x airtime / tick
    model_occupancy: float
    utilisation: float           # the emulator's busy fraction over the window
    coordinator_frames_per_tick: float
    model_coordinator_frames_per_tick: float
    coordinator_collided: float  # fraction of the coordinator's frames lost in overlaps
    coordinator_airtime_per_frame_us: float
    uplink_delivered: float      # reports (centralized) or phase frames (distributed) heard / sent
    model_spread_delivered: float  # 1 - the model's collision loss for spread traffic
    model_burst_delivered: float   # the model's delivered fraction for a synchronized burst of N


def _stats(c: EmuClient) -> dict[str, int]:
    counters = c.request(g.GetStats()).counters
    return {g.Stat(i).name: v for i, v in enumerate(counters)}


def _module_frames_heard(args: list[str], modules: int, seed: int, warm_ticks: int, ticks: int) -> int:
    """Frames from modules the coordinator heard over the window, with no table (all foreign to it)."""
    with EmuClient(*args, modules=modules, seed=seed) as c:
        c.hello()
        c.step(warm_ticks)
        a = _stats(c)
        c.step(ticks)
        b = _stats(c)
    return b["radio_malformed"] - a["radio_malformed"]


def measure(mode: str, modules: int, tick_ms: float, mbps: float, *, seed: int = 1, warm_ticks: int = 20,
            ticks: int = 100, phase_bytes: int | None = None) -> Measured:
    """Runs the emulator and the model for one configuration (lockstep; well under a second each)."""
    rate = airtime.phy_from_mbps(mbps)
    tick_us = int(round(tick_ms * 1000))
    payload = airtime.report_frame_bytes() if phase_bytes is None else phase_bytes
    args = ["--phy-mbps", f"{mbps:g}", "--tick-ms", f"{tick_ms:g}", "--loss", "0"]
    if mode == "centralized":
        args += ["--report-us", str(tick_us)]
        load = airtime.centralized(modules, tick_us, rate, reports_per_tick=1.0)
    elif mode == "distributed":
        args += ["--report-us", str(SLOW_REPORT_US), "--synthetic-phase", f"1:{payload}"]
        base = airtime.distributed(modules, tick_us, rate, frames_per_module_tick=1.0, payload_bytes=payload)
        reports = airtime.Flow("up", "report", modules * tick_us / SLOW_REPORT_US, airtime.report_frame_bytes())
        load = airtime.Load(base.mode, modules, tick_us, rate, base.flows + (reports,))
    else:
        raise ValueError(f"unknown mode {mode!r}")
    with EmuClient(*args, modules=modules, seed=seed) as c:
        c.hello()
        if mode == "centralized":
            c.push_table([1000] * (2 * modules), complete_subgraph_edges(modules, 200), tick_period_us=tick_us)
            c.start()
        c.step(warm_ticks)
        a = _stats(c)
        c.step(ticks)
        b = _stats(c)
    t_a, t_b = warm_ticks * tick_us, (warm_ticks + ticks) * tick_us
    busy = (b["radio_air_busy_ppm"] * t_b - a["radio_air_busy_ppm"] * t_a) / 1e6
    sent = b["radio_tx"] - a["radio_tx"]
    collided = b["radio_air_collisions"] - a["radio_air_collisions"]
    if mode == "centralized":
        received = b["radio_rx"] - a["radio_rx"]
    else:
        # With no table every module frame is foreign to the coordinator; the reports alone are
        # counted in a run without the phase traffic and taken off.
        plain = [x for x in args if x not in ("--synthetic-phase", f"1:{payload}")]
        received = b["radio_malformed"] - a["radio_malformed"] - _module_frames_heard(
            plain, modules, seed, warm_ticks, ticks)
    due = modules * ticks
    return Measured(
        mode=mode, modules=modules, tick_ms=tick_ms, mbps=mbps, seed=seed,
        model_utilisation=load.utilisation, model_occupancy=load.occupancy,
        utilisation=busy / (t_b - t_a),
        coordinator_frames_per_tick=sent / ticks,
        model_coordinator_frames_per_tick=load.frames_per_tick("down"),
        coordinator_collided=collided / sent if sent else 0.0,
        coordinator_airtime_per_frame_us=(b["radio_air_tx_us"] - a["radio_air_tx_us"]) / sent if sent else 0.0,
        uplink_delivered=received / due,
        model_spread_delivered=1.0 - load.spread_loss,
        model_burst_delivered=airtime.burst_delivered(rate, modules),
    )
