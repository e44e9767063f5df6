"""Commands that talk to a device: info, push, record, start/stop/estop/arm, deactivate, calibrate, flash."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Any, Callable

import click

from syncgraph import flash as fl
from syncgraph.calibrate import calibrate as run_cal
from syncgraph.calibrate import save_calibration
from syncgraph.calibrate import store_curves
from syncgraph.cli.common import emit_json, err, json_option, out, port_option, progress_bar
from syncgraph.errors import DeviceError, DeviceLost, Interrupted, SyncgraphError
from syncgraph.link.endpoints import require_local
from syncgraph.live.feed import latest_order
from syncgraph.live.recording_view import RecordingView
from syncgraph.proto import generated as g
from syncgraph.recording.files import refuse_existing_run, run_metadata, run_paths, run_summary, save_run
from syncgraph.recording.sglog import SglogWriter
from syncgraph.session.device import connect
from syncgraph.topology.loader import load_topology


def _connect(port: str | None, **kw):  # noqa: ANN202

    return connect(port, **kw)


@click.command()
@port_option
@click.option("--stats", "stats_only", is_flag=True,
              help="show only the device's counters, one per line (serial, radio, the radio driver's own "
                   "drops and failed sends, ticks, tables)")
@json_option
def info(port: str | None, stats_only: bool, as_json: bool) -> None:
    """Handshake with the device and show what it is, its capacities and counters."""
    with _connect(port) as dev:
        d = dev.describe()
        d["stats"] = dev.stats()
    if as_json:
        emit_json({"stats": d["stats"]} if stats_only else d)
        return
    if stats_only:
        for k, v in d["stats"].items():
            out.print(f"{k:24} {v}")
        return
    for k, v in d.items():
        if k != "stats":
            out.print(f"{k:16} {v}")
    out.print("stats            " + ", ".join(f"{k}={v}" for k, v in d["stats"].items()))


@click.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@port_option
@click.option("--mode", type=click.Choice(["centralized", "distributed"]), default=None,
              help="also choose the mode: distributed lets every module compute its own legs, the "
                   "coordinator only bridges (default: keep the device's mode)")
@json_option
def push(file: Path, port: str | None, mode: str | None, as_json: bool) -> None:
    """Validate topology FILE, then send it, commit it and verify the read-back."""
    topo = load_topology(file)  # before the port is opened: a bad file never reaches a device
    with _connect(port) as dev, progress_bar("pushing", 1) as bar:
        h = dev.push(topo, progress=bar)
        if mode is not None:
            dev.set_mode(mode)
    res = {"file": str(file), "modules": topo.modules, "edges": len(topo.edges), "table_hash": f"0x{h:08X}"}
    if mode is not None:
        res["mode"] = mode
    emit_json(res) if as_json else out.print(
        f"pushed {file}: {topo.modules} modules, {len(topo.edges)} edges, table hash 0x{h:08X}")


@click.command()
@port_option
@click.option("--topology", "topo_file", type=click.Path(dir_okay=False, path_type=Path),
              help="topology to push before recording (default: keep the device's table)")
@click.option("--seconds", type=click.FloatRange(min=0, min_open=True), required=True, help="device seconds")
@click.option("--out", "run", type=click.Path(path_type=Path), required=True,
              help="run name: writes RUN.sglog, RUN.csv, RUN.json")
@click.option("--force", is_flag=True, help="replace the files of an earlier run named RUN")
@click.option("--no-start", is_flag=True, help="do not send start (record a device already running)")
@click.option("--reconnect-s", type=click.FloatRange(min=0), default=30.0, show_default=True,
              help="how long to wait for a lost device to come back (0: stop at the first loss)")
@click.option("--live", is_flag=True, help="show the live dashboard (r, phases, module states, link) while recording")
@json_option
def record(port: str | None, topo_file: Path | None, seconds: float, run: Path, force: bool, no_start: bool,
           reconnect_s: float, live: bool, as_json: bool) -> None:
    """Record SECONDS of device time to RUN.sglog / RUN.csv / RUN.json.

    If the link is lost (device reset, USB re-enumeration), the device is reconnected,
    its table pushed again if it lost it, and started again; the gap is listed in RUN.json
    and noted in RUN.sglog. If it does not come back within --reconnect-s, or on Ctrl-C,
    everything received so far is saved and the command fails.

    An earlier run named RUN is never overwritten unless --force is given. A device with no
    table is refused: give --topology FILE or run `syncgraph push FILE` first.
    """

    topo = load_topology(topo_file) if topo_file else None
    paths = run_paths(run)
    refuse_existing_run(paths, force)
    paths["sglog"].parent.mkdir(parents=True, exist_ok=True)
    started = time.time()
    params = {"seconds": seconds, "topology_file": str(topo_file) if topo_file else None, "port": port,
              "reconnect_s": reconnect_s}
    # The table is checked between connecting and creating RUN.sglog, so a refused run writes no file.
    with _connect(port, reconnect_s=reconnect_s) as dev, _table_required(dev, topo), \
            SglogWriter(paths["sglog"], {"url": dev.url, "started": started,
                                         "modules": (topo.modules if topo else dev.modules),
                                         "fingerprint": dev.describe()["fingerprint"]}) as log:
        view = RecordingView(err, source=dev.url) if live else None  # stderr, like the progress bar
        dev.set_sink(view.sink(log) if view else log)
        if topo is not None:
            dev.push(topo)
        if not no_start:
            dev.start()
        dev.restore = _restorer(topo, start=not no_start)
        failed: str | None = None
        with view.progress("recording") if view else progress_bar("recording", seconds,
                                                                    r_of=lambda: latest_order(dev)) as bar:
            try:
                rec = dev.run_for(seconds, progress=bar, keep_earlier=True)
            except DeviceLost as e:
                failed, rec = str(e), e.recording  # type: ignore[attr-defined]
            except KeyboardInterrupt:
                failed, rec = "interrupted", dev.collected()
        # Where the recording ends in the frame log: the stop's reply and the ticks before it come later,
        # and a replay of the log must give the recording that was saved, not those too.
        dev.conn.mark({"type": "recording_end"})
        if failed is None and not no_start:
            dev.stop()
        status = "complete" if failed is None else ("interrupted" if failed == "interrupted" else "device lost")
        meta = run_metadata(topology=topo, parameters=params, device=dev.describe(), started=started,
                            recording=rec, status=status)
        save_run(rec, run, meta)
    summary = run_summary(rec)
    if failed is not None:
        error = Interrupted if failed == "interrupted" else SyncgraphError  # Ctrl-C exits 130, a loss 1
        raise error(f"{failed}; saved {summary} to {paths['csv'].parent / paths['csv'].stem}.*")
    res = {"samples": len(rec), "device_seconds": rec.telemetry_s(), "span_seconds": rec.duration_s(),
           "tick_period_s": rec.tick_period_s(), "gaps": rec.gaps, "files": {k: str(v) for k, v in paths.items()}}
    emit_json(res) if as_json else out.print(
        f"recorded {summary} to {paths['sglog']}, {paths['csv'].name}, {paths['json'].name}")
    for gp in rec.gaps if not as_json else []:
        err.print(f"link gap: lost {gp['outage_s']:.2f} s ({gp['reason']}); device ticks {gp['last_tick']} -> "
                  f"{gp['first_tick']}{' (device reset)' if gp['device_reset'] else ''}"
                  f"{'; ' + gp['restore'] if gp['restore'] else ''}")


def _table_required(dev: Any, topo: Any) -> contextlib.nullcontext:
    """Refuse a device with no table when no --topology is given (an empty context otherwise)."""
    if topo is None and dev.active_table_hash() is None:
        # A run without a table records ticks and no legs: it looks like a recording but holds nothing.
        raise SyncgraphError(f"the device at {dev.url} has no table, so there is nothing to record; push one "
                             "first with `syncgraph push FILE`, or give `--topology FILE`")
    return contextlib.nullcontext()


def _restorer(topo: Any, start: bool) -> Callable[[Any], str]:
    """After a reconnect: push the table again if the device lost it, and start again."""

    def restore(dev: Any) -> str:
        did = []
        if topo is not None and dev.active_table_hash() != topo.table_hash():
            dev.push(topo)
            did.append("table pushed again")
        if start:
            dev.start()
            did.append("started")
        return ", ".join(did)

    return restore


def _simple(name: str, method: str, doc: str) -> click.Command:
    @port_option
    @json_option
    def cmd(port: str | None, as_json: bool) -> None:
        with _connect(port) as dev:
            getattr(dev, method)()
        emit_json({"ok": True, "command": name}) if as_json else out.print(f"{name}: ok")

    cmd.__doc__ = doc
    return click.command(name)(cmd)


def _module_cmd(name: str, doc: str) -> click.Command:
    @click.argument("module", type=click.IntRange(0, 255))
    @port_option
    @json_option
    def cmd(module: int, port: str | None, as_json: bool) -> None:
        with _connect(port) as dev:
            getattr(dev, name)(module)
        emit_json({"ok": True, "command": name, "module": module}) if as_json else out.print(
            f"module {module}: {name}d")

    cmd.__doc__ = doc
    return click.command(name)(cmd)


@click.command("rearm-policy")
@click.argument("max_failsafe_ms", metavar="MS", type=click.IntRange(0, g.REARM_MAX_FAILSAFE_MS))
@port_option
@json_option
def rearm_policy(max_failsafe_ms: int, port: str | None, as_json: bool) -> None:
    """Let the running coordinator re-arm a module whose fail-safe lasted at most MS milliseconds.

    By default (MS = 0, also after every coordinator reboot) a module that went into its
    fail-safe -- it stopped hearing the coordinator, e.g. under a radio jammer -- keeps its
    legs at 0 until `syncgraph arm`. With MS > 0 a fail-safe at most that long is followed
    by an automatic arm once the module is heard again; a longer one still waits for
    `syncgraph arm`. An emergency stop is never cleared automatically.
    """
    with _connect(port) as dev:
        dev.set_rearm_policy(max_failsafe_ms / 1000)
    if as_json:
        emit_json({"ok": True, "command": "rearm-policy", "max_failsafe_ms": max_failsafe_ms})
    elif max_failsafe_ms == 0:
        out.print("rearm-policy: modules move again only after `syncgraph arm`")
    else:
        out.print(f"rearm-policy: a fail-safe of at most {max_failsafe_ms} ms is re-armed automatically; "
                  "longer ones and every estop wait for `syncgraph arm`")


@click.command()
@port_option
@click.option("--modules", type=click.IntRange(1, g.MAX_MODULES), help="modules to calibrate (default: the active table's)")
@click.option("--steps", type=click.IntRange(3, 200), default=14, show_default=True, help="comparator steps")
@click.option("--cmp-min", type=click.IntRange(0, g.TOP), default=300, show_default=True,
              help="lowest comparator of the sweep")
@click.option("--cmp-max", type=click.IntRange(0, g.TOP), default=g.TOP, show_default=True,
              help="highest comparator of the sweep")
@click.option("--settle", type=float, default=2.0, show_default=True, help="device seconds before measuring")
@click.option("--measure", type=float, default=4.0, show_default=True, help="device seconds measured per step")
@click.option("--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), default=Path("calibration.json"),
              show_default=True, help="host calibration file")
@json_option
def calibrate(port: str | None, modules: int | None, steps: int, cmp_min: int, cmp_max: int, settle: float,
              measure: float,
              out_file: Path, as_json: bool) -> None:
    """Measure each leg's comparator -> frequency curve; store it on the device and in --out."""

    with _connect(port) as dev:
        n = modules or dev.modules
        if not n:
            raise SyncgraphError("the device has no table, so the module count is unknown; pass --modules N")
        with progress_bar("calibrating", steps) as bar:
            result = run_cal(dev, n, steps=steps, cmp_min=cmp_min, cmp_max=cmp_max, settle_s=settle,
                             measure_s=measure, progress=bar, store=False)
        save_calibration(result, out_file)  # first, so a refusing device does not cost the measurement
        try:
            store_curves(dev, result)
        except DeviceError as e:
            raise SyncgraphError(f"curves saved to {out_file}, but the device did not store them: {e}") from None
    if as_json:
        emit_json(result.to_json() | {"file": str(out_file)})
        return
    for name, c in result.curves.items():
        out.print(f"{name:4} f = {c.c0:+.4f} {c.c1:+.6f}*c {c.c2:+.3e}*c^2  (c {c.cmp_min}..{c.cmp_max}, "
                  f"{c.freq_hz(c.cmp_min):.2f}..{c.freq_hz(c.cmp_max):.2f} Hz)")
    for name, why in result.failed.items():
        err.print(f"{name}: not calibrated: {why}")
    out.print(f"stored {len(result.curves)} curves on the device and in {out_file}")
    if result.failed:
        raise SyncgraphError(f"{len(result.failed)} legs could not be calibrated")


@click.command()
@click.argument("firmware", metavar="ENV")
@click.option("--port", required=True, metavar="PORT", help="serial port of the board")
@click.option("--module-id", type=click.IntRange(0, g.MAX_MODULES - 1), help="module id to provision (module firmware)")
@click.option("--network-file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="network id/key file (default ~/.config/syncgraph/network.json; a new one is written only "
                   "after the device accepted its key)")
@click.option("--project", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="the firmware/ folder of a syncgraph checkout (default: $SYNCGRAPH_FIRMWARE, then this "
                   "checkout's firmware/)")
@click.option("--no-build", is_flag=True, help="skip PlatformIO; only provision and reset the board")
@click.option("--no-reset", is_flag=True, help="do not pulse the board's reset lines (DTR/RTS) after provisioning")
@click.option("--insecure-remote", is_flag=True,
              help="allow provisioning over socket:// to another machine (the key travels unencrypted)")
@json_option
def flash(firmware: str, port: str, module_id: int | None, network_file: Path | None, project: Path | None,
          no_build: bool, no_reset: bool, insecure_remote: bool, as_json: bool) -> None:
    """Build and upload ENV with PlatformIO, provision id and network key, then reset the board.

    ENV is any firmware environment of firmware/platformio.ini: module, coordinator, module-s3,
    coordinator-s3, module-c6, coordinator-c6, or one you added (its name starts with module or
    coordinator). A failed build, upload or provisioning writes no new network file.
    """

    if no_build:
        role = next((r for r in fl.ROLES if firmware == r or firmware.startswith(r + "-")), None)
        if role is None:
            raise click.UsageError(f"ENV {firmware!r} names neither a module nor a coordinator environment")
        proj = None
    else:
        proj = fl.firmware_dir(project)
        envs = fl.environments(proj)
        if firmware not in envs:
            raise click.UsageError(f"unknown ENV {firmware!r}; {proj / 'platformio.ini'} defines "
                                   f"{', '.join(sorted(envs))}")
        role = envs[firmware]
    if role == "module" and module_id is None:
        raise click.UsageError("module firmware needs --module-id K")
    require_local(port, insecure_remote=insecure_remote)  # before building: an upload goes to the same port
    net_path = network_file or fl.DEFAULT_NETWORK_FILE
    fresh = not Path(net_path).exists()
    net = fl.new_network() if fresh else fl.load_network(net_path)
    if proj is not None:
        fl.build_and_upload(firmware, port, proj)
    res = fl.provision(port, module_id or 0, net, insecure_remote=insecure_remote)
    if fresh:
        res["network_file"] = str(fl.save_network(net, net_path))
    # The firmware reads its identity at boot: reset it so the new id and key take effect.
    res["reset"] = False if no_reset else fl.reset_board(port)
    emit_json(res) if as_json else out.print(
        f"{firmware} on {port} provisioned: id {module_id or 0}, network {net.network_id}, "
        f"key fingerprint {net.key_fingerprint()}" + (f" (new network, saved to {net_path})" if fresh else ""))


COMMANDS = [
    info, push, record, calibrate, flash,
    _simple("start", "start", "Start ticking and driving the legs."),
    _simple("stop", "stop", "Stop ticking; legs to comparator 0."),
    _simple("estop", "estop", "Emergency stop: every leg to 0, latched until `syncgraph arm`."),
    _simple("arm", "arm", "Clear a latched emergency stop and re-arm the modules (also after a fail-safe)."),
    rearm_policy,
    _module_cmd("deactivate", "Deactivate MODULE: it neither sends nor receives; its legs run at their bases."),
    _module_cmd("reactivate", "Let MODULE rejoin the graph."),
]
