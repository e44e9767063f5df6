"""Commands that need no device: ports, replay (plot, which needs matplotlib, is in plot_cmds)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from syncgraph.cli.common import emit_json, json_option, out
from syncgraph.errors import SyncgraphError
from syncgraph.link.ports import list_serial_ports
from syncgraph.recording.files import run_metadata, run_paths, run_summary, save_run
from syncgraph.recording.replay import replay as replay_log


@click.command()
@json_option
def ports(as_json: bool) -> None:
    """List serial ports; candidates are known ESP32 USB bridges (CP210x, CH340/CH9102/CH343, Espressif, FTDI)."""

    found = list_serial_ports()
    if as_json:
        emit_json([p.to_json() for p in found])
        return
    cands = [p for p in found if p.candidate]
    for p in found:
        mark = "*" if p.candidate else " "
        out.print(f"{mark} {p.device:20} {p.vid_pid or '-':10} {p.chip or '':26} {p.description}")
    if not cands:
        out.print("no ESP32 serial device found; use --port emu://?modules=9 for the emulator")
    elif len(cands) == 1:
        out.print(f"without --port, device commands use {cands[0].device}")
    else:
        out.print(f"{len(cands)} candidates: pass --port to choose")


def load_run(run: Path):  # noqa: ANN202
    """Recording of RUN (its .sglog) and its metadata (.json when present)."""


    paths = run_paths(run)
    if not paths["sglog"].exists():
        raise SyncgraphError(f"{paths['sglog']} not found (give the run name used with `record --out`)")
    meta_log, rec, counts = replay_log(paths["sglog"])
    meta = json.loads(paths["json"].read_text()) if paths["json"].exists() else {}
    return paths, meta_log, meta, rec, counts


@click.command()
@click.argument("run", type=click.Path(path_type=Path))
@click.option("--out", "out_run", type=click.Path(path_type=Path), help="write the decoded run to OUT.csv/OUT.json")
@json_option
def replay(run: Path, out_run: Path | None, as_json: bool) -> None:
    """Decode RUN.sglog (the raw frame log) and summarise it; optionally rewrite CSV/JSON from it."""

    paths, meta_log, meta, rec, counts = load_run(run)
    if out_run:
        m = run_metadata(topology=meta.get("topology"), parameters={"replayed_from": str(paths["sglog"])},
                         device=meta.get("device"), recording=rec)
        save_run(rec, out_run, m)
    res = {"file": str(paths["sglog"]), "log": meta_log, "frames": counts, "samples": len(rec),
           "modules": rec.modules, "device_seconds": rec.telemetry_s(), "span_seconds": rec.duration_s(),
           "tick_period_s": rec.tick_period_s(), "gaps": len(rec.gaps),
           "first_tick": int(rec.tick[0]) if len(rec) else None, "last_tick": int(rec.tick[-1]) if len(rec) else None,
           "learner_events": len(rec.learner_events), "logs": len(rec.logs)}
    if as_json:
        emit_json(res)
        return
    out.print(f"{paths['sglog']}: {counts['rx_frames']} frames from the device, {counts['tx_frames']} to it, "
              f"{counts['bad_frames']} undecodable")
    out.print(f"{run_summary(rec)}, {rec.modules} modules, {len(rec.learner_events)} learner events, "
              f"{len(rec.logs)} log lines")


COMMANDS = [ports, replay]
