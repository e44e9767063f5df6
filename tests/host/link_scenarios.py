"""Host link scenarios (link loss, reconnection, slow and lossy links), each returning the figures it measured.

Shared by tests/reliability/test_host_linkloss.py (small sizes, asserting the pass
criteria) and tests/reliability/host_campaign.py (full sizes, printing JSON). Every
scenario runs the real emulator (build/sim_harness/syncgraph-emu) on 127.0.0.1.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from net_rig import Emulator, TcpProxy  # noqa: E402

from syncgraph.proto import generated as g  # noqa: E402
from syncgraph.proto.framing import Frame, FrameDecoder  # noqa: E402
from syncgraph.recording.replay import replay  # noqa: E402
from syncgraph.recording.sglog import read_sglog  # noqa: E402
from syncgraph.session.connection import RX  # noqa: E402
from syncgraph.session.device import Device, connect  # noqa: E402
from syncgraph.topology.build import build_family  # noqa: E402
from syncgraph.topology.model import Topology  # noqa: E402

FAST_TICK_MS = g.TICK_MIN_US / 1000.0
"""The maximum telemetry rate: one frame per tick at the shortest tick."""


def topology(modules: int, tick_ms: float = FAST_TICK_MS) -> Topology:
    return build_family("phase", modules=modules, k=300, g=450, total=min(6, modules), positive=2,
                        tick_ms=tick_ms)


class RawSink:
    """Frame sink that keeps every byte received, in order (to compare with what the proxy delivered)."""

    def __init__(self) -> None:
        self.rx = bytearray()
        self.notes: list[dict[str, Any]] = []

    def frame(self, direction: int, t_ns: int, raw: bytes) -> None:
        if direction == RX:
            self.rx += raw

    def mark(self, t_ns: int, record: dict[str, Any]) -> None:
        self.notes.append(dict(record))


def telemetry_frames(stream: bytes) -> int:
    return sum(1 for f in FrameDecoder().feed(bytes(stream)) if isinstance(f, Frame) and f.msg_id == g.Telemetry.ID)


def received_everything(logged: bytes, delivered: list[bytes], log_starts_late: bool = False) -> tuple[bool, int]:
    """True if the host logged every byte of every connection it lost, and a prefix of the last one.

    The unread tail of the last connection (bytes in flight when the host hung up at the
    end) is returned as the second value; it was never received, so it cannot be lost.
    ``log_starts_late``: the log began after the handshake (``record`` opens RUN.sglog once
    it knows the device), so the first connection is compared from the first logged frame on.
    """
    delivered = list(delivered)
    if log_starts_late and delivered and logged:
        start = len(logged) - len(logged.lstrip(b"\x00"))  # idle delimiters match anywhere: skip them
        first = logged[start:logged.index(0, start) + 1]
        at = delivered[0].find(first) - start
        if at < 0:
            return False, -1
        delivered[0] = delivered[0][at:]
    head = b"".join(delivered[:-1]) if delivered else b""
    last = delivered[-1] if delivered else b""
    ok = logged[:len(head)] == head and last[:len(logged) - len(head)] == logged[len(head):]
    return ok and len(logged) >= len(head), len(head) + len(last) - len(logged)


def _segments_contiguous(ticks: np.ndarray, gaps: list[dict[str, Any]]) -> bool:
    """Within each stretch between gaps, every tick follows the previous one (nothing dropped)."""
    cuts = [0] + [gp["after_sample"] for gp in gaps] + [len(ticks)]
    return all(bool(np.all(np.diff(ticks[a:b]) == 1)) for a, b in zip(cuts, cuts[1:]))


def _later(delay_s: float, fn: Any, out: dict[str, float], key: str) -> threading.Thread:
    def run() -> None:
        time.sleep(delay_s)
        out[key + "_called"] = time.time()
        fn()
        out[key] = time.time()

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def _reconnect_latency(rec: Any, back_unix_s: float) -> float | None:
    """Seconds from the device being reachable again to the first telemetry sample after the gap."""
    if not rec.gaps or rec.gaps[0]["after_sample"] >= len(rec):
        return None
    return float(rec.host_rx_s[rec.gaps[0]["after_sample"]] - back_unix_s)


# ---------------------------------------------------------------- link cut and restored (API, realtime)
def proxy_cut(seconds: float = 3.0, cut_at_s: float = 0.8, outage_s: float = 1.0, modules: int = 9) -> dict:
    """Device.run_for on a realtime emulator behind a TCP proxy that is cut and restored."""
    times: dict[str, float] = {}
    with Emulator("--modules", str(modules), "--clock", "realtime", "--radio", "ideal") as emu, \
            TcpProxy(emu.port) as px:
        sink = RawSink()
        dev = connect(px.url, sink=sink, reconnect_s=10.0)
        try:
            dev.push(topology(modules))
            dev.start()
            dev.conn.take_events()
            _later(cut_at_s, px.cut, times, "cut")
            _later(cut_at_s + outage_s, px.restore, times, "back")
            rec = dev.run_for(seconds, keep_earlier=True)
            host_telemetry = dev.conn.telemetry_rx
        finally:
            dev.close()
        per_conn = [bytes(d) for d in px.delivered]
        delivered = b"".join(per_conn)
    ok, unread = received_everything(bytes(sink.rx), per_conn)
    return {
        "scenario": "proxy_cut", "seconds": seconds, "outage_s": outage_s, "modules": modules,
        "gaps": len(rec.gaps), "samples": len(rec),
        "reconnect_latency_s": _reconnect_latency(rec, times.get("back", float("nan"))),
        "detect_latency_s": (rec.gaps[0]["lost_unix_s"] - times["cut_called"]) if rec.gaps else None,
        "bytes_delivered": len(delivered), "bytes_logged": len(sink.rx), "received_everything": ok,
        "unread_tail_bytes": unread, "connections": len(per_conn),
        "telemetry_delivered_and_read": telemetry_frames(delivered[:len(sink.rx)]) if ok else None,
        "telemetry_received": host_telemetry,
        "segments_contiguous": _segments_contiguous(rec.tick, rec.gaps),
        "device_reset": bool(rec.gaps and rec.gaps[0]["device_reset"]),
        "gap_notes": [n["type"] for n in sink.notes],
    }


# ---------------------------------------------------------------- device reset during `syncgraph record` (CLI)
def cli_record_reset(tmp: Path, seconds: float = 4.0, kill_after_s: float = 1.0, down_s: float = 0.7,
                     modules: int = 3) -> dict:
    """`syncgraph record` through a proxy while the emulator behind it is killed and restarted on its port."""
    topo_file = tmp / "topo.toml"
    topo = topology(modules)
    topo_file.write_text(topo.to_toml())
    run = tmp / "reset_run"
    times: dict[str, float] = {}
    with Emulator("--modules", str(modules), "--clock", "realtime", "--radio", "ideal") as emu, \
            TcpProxy(emu.port) as px:
        env = dict(os.environ, COLUMNS="400")
        proc = subprocess.Popen([sys.executable, "-m", "syncgraph", "record", "--port", px.url, "--topology",
                                 str(topo_file), "--seconds", str(seconds), "--out", str(run), "--json"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        deadline = time.monotonic() + 20
        while telemetry_frames(b"".join(bytes(d) for d in px.delivered)) < 20 and time.monotonic() < deadline:
            time.sleep(0.02)  # recording is under way
        time.sleep(kill_after_s)
        emu.kill()
        times["killed"] = time.time()
        time.sleep(down_s)
        emu.start()
        times["back"] = time.time()
        out, err = proc.communicate(timeout=seconds + 30)
        per_conn = [bytes(d) for d in px.delivered]
        delivered = b"".join(per_conn)
    meta = json.loads((tmp / "reset_run.json").read_text()) if (tmp / "reset_run.json").exists() else {}
    _, frames = read_sglog(tmp / "reset_run.sglog")
    logged = b"".join(f.raw for f in frames if f.direction == RX)
    _, rec, counts = replay(tmp / "reset_run.sglog")
    gaps = meta.get("gaps", [])
    after = gaps[0]["after_sample"] if gaps else len(rec)
    ok, unread = received_everything(logged, per_conn, log_starts_late=True)
    return {
        "scenario": "cli_record_reset", "seconds": seconds, "down_s": down_s, "exit_code": proc.returncode,
        "stderr": err.strip()[-400:], "gaps_in_json": len(gaps), "gaps_in_sglog": counts.get("gaps", 0),
        "device_reset": bool(gaps and gaps[0]["device_reset"]), "restore": gaps[0]["restore"] if gaps else None,
        "reconnect_s": (gaps[0]["resumed_unix_s"] - times["back"]) if gaps and gaps[0]["resumed_unix_s"] else None,
        "reconnect_latency_s": _reconnect_latency(rec, times["back"]),
        "samples": len(rec), "samples_after_gap": len(rec) - after,
        "new_table_after_gap": bool(len(rec) > after and np.all(rec.table_hash[after:] == topo.table_hash())),
        "bytes_delivered": len(delivered), "bytes_logged": len(logged), "received_everything": ok,
        "unread_tail_bytes": unread, "connections": len(per_conn),
        "segments_contiguous": _segments_contiguous(rec.tick, gaps),
        "status": meta.get("status"),
    }


# ---------------------------------------------------------------- re-appearing pty (API)
def pty_reappear(tmp: Path, seconds: float = 2.5, kill_at_s: float = 0.7, down_s: float = 0.5,
                 modules: int = 2) -> dict:
    """A pty device behind a stable symlink (as /dev/serial/by-id) vanishes and comes back as a new pty."""
    link = tmp / "ttySG0"
    times: dict[str, float] = {}
    topo = topology(modules)
    with Emulator("--modules", str(modules), "--clock", "realtime", "--radio", "ideal", mode="pty") as emu:
        os.symlink(emu.endpoint, link)
        first_pty = emu.endpoint
        dev = connect(str(link), reconnect_s=10.0)

        def restore(d: Device) -> str:
            if d.active_table_hash() != topo.table_hash():
                d.push(topo)
            d.start()
            return "restored"

        def reset() -> None:
            emu.kill()
            times["killed"] = time.time()
            link.unlink()
            time.sleep(down_s)
            emu.start()
            tmp_link = tmp / "ttySG0.new"
            os.symlink(emu.endpoint, tmp_link)
            os.replace(tmp_link, link)  # atomic, as udev does

        try:
            dev.restore = restore
            dev.push(topo)
            dev.start()
            _later(kill_at_s, reset, times, "back")
            rec = dev.run_for(seconds)
        finally:
            dev.close()
        second_pty = emu.endpoint
    return {
        "scenario": "pty_reappear", "seconds": seconds, "down_s": down_s, "first_pty": first_pty,
        "second_pty": second_pty, "gaps": len(rec.gaps), "samples": len(rec),
        "device_reset": bool(rec.gaps and rec.gaps[0]["device_reset"]),
        "reconnect_s": (rec.gaps[0]["resumed_unix_s"] - times["back"]) if rec.gaps and "back" in times else None,
        "reconnect_latency_s": _reconnect_latency(rec, times.get("back", float("nan"))),
        "segments_contiguous": _segments_contiguous(rec.tick, rec.gaps),
    }


# ---------------------------------------------------------------- good frames == frames sent, at the maximum rate
def count_lockstep(device_s: float = 30.0, modules: int = 9) -> dict:
    """Lockstep emulator (stdio), tick 5 ms: host good telemetry frames vs the device's telemetry_tx."""
    t0 = time.monotonic()
    with connect(f"emu://?modules={modules}&seed=3") as dev:
        dev.push(topology(modules))
        dev.start()
        c0 = dev.link_counters()
        rec = dev.run_for(device_s, step_s=5.0)
        c1 = dev.link_counters()
    return _count_figures("count_lockstep", device_s, c0, c1, len(rec), time.monotonic() - t0)


def count_realtime(seconds: float = 3.0, modules: int = 9) -> dict:
    """Realtime emulator on TCP, tick 5 ms: host good telemetry frames vs the device's telemetry_tx."""
    t0 = time.monotonic()
    with Emulator("--modules", str(modules), "--clock", "realtime", "--seed", "4") as emu:
        dev = connect(emu.url, reconnect_s=0)
        try:
            dev.push(topology(modules))
            dev.start()
            c0 = dev.link_counters()
            rec = dev.run_for(seconds)
            c1 = dev.link_counters()
        finally:
            dev.close()
    return _count_figures("count_realtime", seconds, c0, c1, len(rec), time.monotonic() - t0)


def _count_figures(name: str, seconds: float, c0: dict, c1: dict, samples: int, wall_s: float) -> dict:
    d = {k: c1[k] - c0[k] for k in c1 if isinstance(c1[k], int) and k in c0}
    return {"scenario": name, "device_or_wall_s": seconds, "tick_ms": FAST_TICK_MS, "wall_s": wall_s,
            "host_good_telemetry": d["host_telemetry_rx"], "device_telemetry_tx": d["device_telemetry_tx"],
            "host_frame_errors": d["host_frame_errors"], "device_serial_errors": d.get("device_serial_errors"),
            "recording_samples": samples, "device_ticks": d.get("device_ticks"),
            "device_tick_overruns": d.get("device_tick_overruns")}
