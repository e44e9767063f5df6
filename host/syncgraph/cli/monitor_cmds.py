"""``syncgraph monitor``: watch a collective live, in the terminal and/or the browser, or replay a run."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Callable

import click
import numpy as np

from syncgraph.cli.common import emit_json, err, json_option, out, port_option
from syncgraph.errors import SyncgraphError
from syncgraph.live.dashboard import Dashboard, render
from syncgraph.live.feed import replay, watch
from syncgraph.live.state import LiveState
from syncgraph.live.web import WebView
from syncgraph.recording.files import run_paths
from syncgraph.recording.model import Recording
from syncgraph.recording.replay import replay as decode_log
from syncgraph.session.device import connect
from syncgraph.topology.loader import load_topology

DEFAULT_WEB_PORT = 8640


@click.command()
@port_option
@click.option("--replay", "replay_run", metavar="RUN", type=click.Path(path_type=Path),
              help="play recording RUN (RUN.sglog) through the views instead of watching a device")
@click.option("--web", is_flag=True, help="serve the live page on http://127.0.0.1:WEB_PORT/ as well")
@click.option("--web-port", type=click.IntRange(0, 65535), default=DEFAULT_WEB_PORT, show_default=True,
              help="loopback port of the page (0: any free port)")
@click.option("--seconds", type=click.FloatRange(min=0, min_open=True), default=None,
              help="device seconds to watch  [default: until Ctrl-C; a replay: to its end]")
@click.option("--speed", type=click.FloatRange(min=0), default=1.0, show_default=True,
              help="pace of a replay or a lockstep emulator, in device seconds per second (0: as fast as it goes)")
@click.option("--topology", "topo_file", type=click.Path(dir_okay=False, path_type=Path),
              help="push this topology before watching")
@click.option("--start", "start_first", is_flag=True, help="send start before watching")
@click.option("--max-fps", type=click.FloatRange(min=0, min_open=True), default=30.0, show_default=True,
              help="most redraws (and page events) per second")
@click.option("--linger", type=click.FloatRange(min=0), default=None,
              help="with --web, seconds to keep serving after the end  [default: until Ctrl-C]")
@json_option
def monitor(port: str | None, replay_run: Path | None, web: bool, web_port: int, seconds: float | None,
            speed: float, topo_file: Path | None, start_first: bool, max_fps: float, linger: float | None,
            as_json: bool) -> None:
    """Show the collective live: r_L, r_R, |ψL − ψR|, a phase circle, each module's state,
    the radio loss and the link counters, updated every tick.

    \b
    syncgraph monitor --port URL                 the terminal dashboard
    syncgraph monitor --port URL --web           and the page on http://127.0.0.1:8640/
    syncgraph monitor --replay RUN [--web]       a recording, through the same views

    A lockstep emulator (the default of emu://) is stepped by the monitor, one tick at a
    time at --speed. Without a terminal the dashboard is printed once, at the end; --json
    prints the last state and the measured update rates instead.
    """
    if replay_run is not None and (topo_file is not None or start_first):
        raise click.UsageError("--topology and --start act on a device; --replay plays a file")
    state = LiveState(source=f"replay {replay_run}" if replay_run is not None else "")
    started = time.monotonic()
    dash_console = out if (out.is_terminal and not as_json) else None
    with contextlib.ExitStack() as stack:
        views: list[Callable[[LiveState], None]] = []
        dash = web_view = None
        if dash_console is not None:
            dash = stack.enter_context(Dashboard(dash_console, max_fps=max_fps))
            views.append(dash.update)
        if web:
            web_view = stack.enter_context(WebView(web_port, max_rate_hz=max_fps))
            views.append(web_view.update)
            err.print(f"live view at {web_view.url}")
        update = _fan_out(views)
        if replay_run is not None:
            rec = _load_replay(replay_run)
            if seconds is not None:  # the samples before the first one `seconds` after the start
                later = np.flatnonzero(rec.time_s >= rec.time_s[0] + seconds)
                rec = rec.slice(0, int(later[0]) if len(later) else None)
            replay(rec, state, update, speed=speed)
        else:
            _watch_device(port, state, update, seconds, speed, topo_file, start_first)
            state.finished = True
            update(state)
        watched_s = time.monotonic() - started
        if web_view is not None and linger != 0:
            _linger(linger)
    rates = {"wall_s": watched_s, "ticks": state.updates,
             "terminal_draws_per_s": dash.rate_hz if dash else None,
             "web_events_per_s": web_view.rate_hz if web_view else None}
    snap = state.snapshot()
    if as_json:
        snap.pop("history")
        emit_json({**snap, "rates": rates})
    elif dash_console is None:
        out.print(render(snap))


def _fan_out(views: list[Callable[[LiveState], None]]) -> Callable[[LiveState], None]:
    def update(state: LiveState) -> None:
        for v in views:
            v(state)
    return update


def _load_replay(run: Path) -> Recording:
    path = run_paths(run)["sglog"]
    if not path.exists():
        raise SyncgraphError(f"no recording {path} (give RUN as written by `syncgraph record --out RUN`)")
    _, rec, _ = decode_log(path)
    if not len(rec):
        raise SyncgraphError(f"{path} holds no telemetry, so there is nothing to replay")
    return rec


def _watch_device(port: str | None, state: LiveState, update: Callable[[LiveState], None], seconds: float | None,
                  speed: float, topo_file: Path | None, start_first: bool) -> None:
    topo = load_topology(topo_file) if topo_file else None  # before the port opens: a bad file reaches no device
    with connect(port) as dev:
        state.source = dev.url
        if topo is not None:
            dev.push(topo)
        if start_first:
            dev.start()
        watch(dev, state, update, seconds=seconds, speed=speed)


def _linger(seconds: float | None) -> None:
    """Keep the page served after the end (None: until Ctrl-C, which then ends the command normally)."""
    if seconds is None:
        err.print("the page stays up; Ctrl-C to stop")
    try:
        time.sleep(seconds) if seconds is not None else _forever()
    except KeyboardInterrupt:
        pass


def _forever() -> None:
    while True:
        time.sleep(3600)


COMMANDS = [monitor]
