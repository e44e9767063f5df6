"""``syncgraph airtime``: the closed-form radio capacity table (offline)."""

from __future__ import annotations

import dataclasses

import click

from syncgraph import airtime
from syncgraph.cli.common import emit_json, json_option


def _rates(mbps: tuple[float, ...]) -> list:
    try:
        return [airtime.phy_from_mbps(r) for r in mbps] if mbps else airtime.all_rates()
    except ValueError as e:
        raise click.BadParameter(str(e), param_hint="--phy-mbps") from None


@click.command("airtime")
@click.option("--phy-mbps", "mbps", type=float, multiple=True,
              help="PHY rate in Mbit/s (repeatable; default every rate ESP-NOW can use)")
@click.option("--tick-ms", "ticks_ms", type=click.FloatRange(min=0, min_open=True), multiple=True,
              help="control tick in ms (repeatable; default 75, 20 and 10)")
@click.option("--occupancy-limit", type=click.FloatRange(0, 1, min_open=True),
              default=airtime.DEFAULT_OCCUPANCY_LIMIT, show_default=True,
              help="largest fraction of a tick the traffic may occupy (airtime + DIFS + mean backoff)")
@click.option("--loss-limit", type=click.FloatRange(0, 1, min_open=True), default=airtime.DEFAULT_LOSS_LIMIT,
              show_default=True, help="largest collision loss of spread traffic")
@click.option("--reports-per-tick", type=click.FloatRange(min=0), default=1.0, show_default=True,
              help="centralized: reports each module sends per tick")
@click.option("--command-copies", type=click.IntRange(min=1), default=2, show_default=True,
              help="centralized: copies of each command frame")
@click.option("--phase-frames", type=click.FloatRange(min=0), default=1.0, show_default=True,
              help="distributed: phase frames each module broadcasts per tick")
@click.option("--phase-bytes", type=click.IntRange(1, 250), default=None,
              help="distributed: ESP-NOW payload of a phase frame (default: a report frame's size)")
@json_option
def airtime_cmd(mbps: tuple[float, ...], ticks_ms: tuple[float, ...], occupancy_limit: float, loss_limit: float,
                reports_per_tick: float, command_copies: int, phase_frames: float, phase_bytes: int | None,
                as_json: bool) -> None:
    """Largest collective each mode sustains per PHY rate and tick, and what limits it.

    Frames per tick times airtime per frame, from the schema's 802.11 and ESP-NOW figures and the
    sizes of real sealed frames; see sim_harness/AIRTIME.md for the model and its check against
    the emulator.
    """
    rates = _rates(mbps)
    ticks = ticks_ms or airtime.TICKS_MS
    mode_args = {
        "centralized": {"reports_per_tick": reports_per_tick, "command_copies": command_copies},
        "distributed": {"frames_per_module_tick": phase_frames,
                        **({"payload_bytes": phase_bytes} if phase_bytes is not None else {})},
    }
    rows = airtime.capacity_table(rates, ticks, limit=occupancy_limit, loss_limit=loss_limit, mode_args=mode_args)
    if as_json:
        emit_json([{**dataclasses.asdict(r), "rate": r.rate.name, "rate_mbps": airtime.rate_mbps(r.rate)}
                   for r in rows])
        return
    # Plain echo: a Markdown table must not be wrapped to the terminal's width.
    click.echo(f"occupancy limit {occupancy_limit:g}, spread-traffic loss limit {loss_limit:g}")
    click.echo(airtime.format_table(rows, ticks))


airtime_cmd.name = "airtime"
COMMANDS = [airtime_cmd]
