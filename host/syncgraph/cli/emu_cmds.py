"""``syncgraph emu start|list|stop``: emulators that run in the background and keep their state."""

from __future__ import annotations

import time

import click

from syncgraph.cli.common import emit_json, err, json_option, out
from syncgraph.link import emu_server


@click.group()
def emu() -> None:
    """Background emulators: start one, reach it as --port emu://NAME from any command, stop it.

    \b
    A one-shot 'emu://?modules=9' emulator starts and ends with each command: right for a
    single `record --topology FILE`, an experiment, a test. A background emulator keeps its
    table, run state and counters between commands, like a real coordinator: right for
    `push`, then `start`, then `record`, `info`, `estop`, `calibrate`, one command at a time.
    """


def _describe(s: emu_server.EmuState) -> dict:
    return {"name": s.name, "url": f"emu://{s.name}", "pid": s.pid, "port": s.port, "socket": s.url,
            "modules": s.modules, "options": s.options, "started_unix_s": s.started_unix_s,
            "startup_s": s.startup_s}


@emu.command("start", context_settings={"ignore_unknown_options": True})
@click.option("--name", default=emu_server.DEFAULT_NAME, show_default=True,
              help="name to reach it by: --port emu://NAME")
@json_option
@click.argument("options", nargs=-1, type=click.UNPROCESSED, metavar="[EMULATOR OPTIONS]...")
def start(name: str, as_json: bool, options: tuple[str, ...]) -> None:
    """Start an emulator in the background, serving 127.0.0.1 only.

    EMULATOR OPTIONS are syncgraph-emu's own (`syncgraph-emu --help`), e.g. --modules 9 --seed 1
    --plant ideal --clock realtime; the transport (TCP on a free loopback port) is chosen here.
    A name already in use by a running emulator is refused; a stale one (its process gone) is
    replaced.
    """
    try:
        state, cleaned = emu_server.start(name, list(options))
    except emu_server.EmulatorOptionsError as e:
        raise click.UsageError(str(e)) from None
    if as_json:
        emit_json(_describe(state) | {"replaced_stale": cleaned})
        return
    if cleaned:
        err.print(f"emulator {name!r}: an earlier entry whose process was gone was removed")
    out.print(f"emulator {name!r} running: {state.modules} modules, pid {state.pid}, {state.url} "
              f"(started in {state.startup_s * 1000:.0f} ms); use --port emu://{name}, stop it with "
              f"`syncgraph emu stop {name}`")


@emu.command("list")
@json_option
def list_(as_json: bool) -> None:
    """List the running background emulators (entries whose process is gone are removed)."""
    running, stale = emu_server.list_emulators()
    if as_json:
        emit_json({"emulators": [_describe(s) for s in running], "stale_removed": stale})
        return
    for name in stale:
        err.print(f"emulator {name!r}: its process was gone; stale entry removed")
    if not running:
        out.print("no background emulators (start one with `syncgraph emu start --modules 9`)")
        return
    out.print(f"{'NAME':12} {'URL':20} {'PID':>7} {'PORT':>6} {'MODULES':>7} {'UP':>8}  OPTIONS")
    for s in running:
        up = time.time() - s.started_unix_s
        out.print(f"{s.name:12} {'emu://' + s.name:20} {s.pid:>7} {s.port:>6} {s.modules:>7} {up:>7.0f}s  "
                  f"{' '.join(s.options)}")


@emu.command("stop")
@click.argument("name", required=False)
@click.option("--all", "all_", is_flag=True, help="stop every background emulator")
@json_option
def stop(name: str | None, all_: bool, as_json: bool) -> None:
    """Stop background emulator NAME (or --all) and remove its state."""
    if bool(name) == all_:
        raise click.UsageError("give either NAME or --all")
    if all_:
        running, _ = emu_server.list_emulators()
        names = [s.name for s in running]
    else:
        names = [str(name)]
    stopped, gone = [], []
    for n in names:
        (stopped if emu_server.stop(n) is not None else gone).append(n)
    if as_json:
        emit_json({"stopped": stopped, "already_gone": gone})
        return
    for n in stopped:
        out.print(f"emulator {n!r} stopped")
    for n in gone:
        out.print(f"emulator {n!r} was no longer running; stale entry removed")
    if all_ and not names:
        out.print("no background emulators were running")


COMMANDS = [emu]
