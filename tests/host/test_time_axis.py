"""One time axis per recording: monotonic time and ticks across link gaps and device resets,
no placeholder first row, gaps drawn as breaks, summary counts that agree, Ctrl-C that leaves
a readable partial run.

The unit tests build telemetry by hand (the fields a device reset changes); the end-to-end
tests kill and restart the emulator behind ``socket://`` in the middle of ``syncgraph record``.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from net_rig import Emulator, emulator_built
from syncgraph import plots
from syncgraph.proto import generated as g
from syncgraph.recording.files import read_csv
from syncgraph.recording.model import Recording, from_telemetry
from syncgraph.recording.replay import replay
from syncgraph.session.device import Device, connect
from syncgraph.topology.build import build_family

NODES = 4
HEARD, UNHEARD = int(g.NodeFlag.active), int(g.NodeFlag.active | g.NodeFlag.stale | g.NodeFlag.missing)
needs_emu = pytest.mark.skipif(not emulator_built(), reason="emulator not built (run `make build`)")


def _tel(tick: int, time_us: int, flags: int = HEARD, angle: int = 1000) -> bytes:
    return g.Telemetry(tick=tick, time_us=time_us, table_hash=7, state=int(g.StateFlag.running),
                       angle=(angle,) * NODES, cmp=(900,) * NODES, node_flags=(flags,) * NODES, r_left=100,
                       psi_left=0, r_right=100, psi_right=0).encode()


def _run(ticks: range, t0_us: int = 0, period_us: int = 75_000) -> list[bytes]:
    return [_tel(k, t0_us + (k - ticks.start) * period_us) for k in ticks]


def test_a_device_reset_keeps_time_and_ticks_increasing_on_the_host_clock() -> None:
    # 20 ticks, the link lost, the device back after a reset: ticks from 0, time from its boot.
    before, after = _run(range(100, 120), t0_us=7_500_000), _run(range(0, 10), t0_us=5_000)
    rx = [1000.0 + 0.075 * i for i in range(20)] + [1000.0 + 0.075 * 19 + 3.0 + 0.075 * i for i in range(10)]
    gap = {"type": "gap", "after_sample": 20, "lockstep": False}
    rec = from_telemetry(before + after, rx, modules=NODES // 2, gaps=[gap])
    assert len(rec) == 30 and np.all(np.diff(rec.time_s) > 0) and np.all(np.diff(rec.tick) > 0)
    assert list(rec.segment) == [0] * 20 + [1] * 10
    # The outage is the 3 s the host saw between the two samples, and ticks agree with the time.
    assert rec.time_s[20] - rec.time_s[19] == pytest.approx(3.0, abs=1e-6)
    assert rec.tick[20] - rec.tick[19] == round(3.0 / 0.075)
    assert list(rec.device_tick[20:23]) == [0, 1, 2] and rec.device_time_s[20] == pytest.approx(0.005)
    assert rec.gaps[0]["device_reset"] and rec.gaps[0]["first_tick"] == 0 and rec.gaps[0]["last_tick"] == 119
    assert rec.tick_period_s() == pytest.approx(0.075) and rec.telemetry_s() == pytest.approx(30 * 0.075)
    assert list(rec.segment_starts()) == [20]


def test_in_lockstep_a_reset_device_goes_on_after_the_device_time_it_counted() -> None:
    before, after = _run(range(0, 10)), _run(range(0, 5), t0_us=150_000)  # back at 0.15 s of its own time
    rx = [float(i) for i in range(15)]  # host seconds mean nothing for a lockstep device
    rec = from_telemetry(before + after, rx, modules=NODES // 2, gaps=[{"after_sample": 10, "lockstep": True}])
    assert rec.time_s[10] - rec.time_s[9] == pytest.approx(0.15)
    assert np.all(np.diff(rec.tick) > 0) and rec.tick[10] - rec.tick[9] == 2


def test_a_gap_without_a_reset_moves_nothing() -> None:
    payloads = _run(range(0, 10)) + _run(range(30, 40), t0_us=30 * 75_000)
    rec = from_telemetry(payloads, [0.0] * 20, modules=NODES // 2, gaps=[{"after_sample": 10, "lockstep": False}])
    assert np.array_equal(rec.tick, rec.device_tick) and np.array_equal(rec.time_s, rec.device_time_s)
    assert list(rec.segment) == [0] * 10 + [1] * 10 and rec.gaps[0]["time_offset_s"] == 0.0


def test_ticks_before_any_module_was_heard_are_not_samples() -> None:
    # The device's first tick after boot, at the start and again after a reset, carries zeros.
    first = [_tel(0, 8_000, UNHEARD, angle=0)] + _run(range(1, 6), t0_us=83_000)
    again = [_tel(0, 8_000, UNHEARD, angle=0), _tel(1, 83_000, UNHEARD, angle=0)] + _run(range(2, 6), t0_us=158_000)
    middle = [_tel(6, 458_000, UNHEARD, angle=1000)]  # everyone silent mid-run: a real observation, kept
    rec = from_telemetry(first + middle + again, [0.1 * i for i in range(14)], modules=NODES // 2,
                         gaps=[{"after_sample": 7, "lockstep": False}])
    assert list(rec.device_tick) == [1, 2, 3, 4, 5, 6, 2, 3, 4, 5]
    assert rec.gaps[0]["after_sample"] == 6 and rec.gaps[0]["first_tick"] == 2
    assert (rec.angles[[0, 6]] > 0).all()


def test_joined_runs_go_on_in_the_segment_they_ended_in() -> None:
    a = from_telemetry(_run(range(0, 10)) + _run(range(0, 5), t0_us=5_000), [float(i) for i in range(15)],
                       modules=NODES // 2, gaps=[{"after_sample": 10, "lockstep": True}])
    b = from_telemetry(_run(range(5, 10), t0_us=380_000), modules=NODES // 2)
    both = Recording.concat([a, b])
    assert list(both.segment) == [0] * 10 + [1] * 10 and list(both.segment_starts()) == [10]
    assert np.array_equal(both.device_tick, np.concatenate([a.device_tick, b.device_tick]))


def test_the_plot_breaks_its_lines_at_a_gap(monkeypatch, tmp_path: Path) -> None:
    before, after = _run(range(100, 120), t0_us=7_500_000), _run(range(0, 10), t0_us=5_000)
    rx = [0.075 * i for i in range(20)] + [10.0 + 0.075 * i for i in range(10)]
    rec = from_telemetry(before + after, rx, modules=NODES // 2, gaps=[{"after_sample": 20, "lockstep": False}])
    figures = []
    monkeypatch.setattr(plots.plt, "close", figures.append)
    plots.plot_run(rec, tmp_path / "p.png")
    lines = [ln for ax in figures[0].axes for ln in ax.lines]
    assert len(lines) == 2 * rec.modules + 3
    for ln in lines:
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        assert len(x) == len(rec) + 1 and math.isnan(y[20])  # one break, where the gap is
        assert np.all(np.diff(x[~np.isnan(x)]) > 0) and x[0] == 0.0  # no time runs backwards
    shaded = [p for ax in figures[0].axes for p in ax.patches]
    assert len(shaded) == 3  # the gap greyed in each panel


def _wait_for(path: Path, limit_s: float = 30.0) -> None:
    """Until ``record`` has connected and begun its frame log (the CLI's start-up varies with the load)."""
    deadline = time.monotonic() + limit_s
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.05)


def _first_line(text: str, pattern: str) -> re.Match[str]:
    m = re.search(pattern, " ".join(text.split()))  # the console wraps long lines
    assert m, text
    return m


@needs_emu
def test_record_across_a_killed_and_restarted_emulator_keeps_one_time_axis(tmp_path: Path) -> None:
    """The reproduction: record over socket://, kill the emulator mid-run, start it again."""
    topo_file = tmp_path / "t.toml"
    topo_file.write_text(build_family("complete", modules=3, k=150.0).to_toml())
    run = tmp_path / "run"
    with Emulator("--modules", "3", "--clock", "realtime", "--radio", "ideal") as emu:
        proc = subprocess.Popen([sys.executable, "-m", "syncgraph", "record", "--port", emu.url, "--topology",
                                 str(topo_file), "--seconds", "3", "--out", str(run)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_for(run.with_suffix(".sglog"))
        time.sleep(0.8)  # well into the run
        emu.kill()
        time.sleep(0.6)
        emu.start()
        out, err = proc.communicate(timeout=40)
    assert proc.returncode == 0, err
    meta = json.loads(run.with_suffix(".json").read_text())
    assert meta["status"] == "complete" and len(meta["gaps"]) == 1 and meta["gaps"][0]["device_reset"]
    csv = read_csv(run.with_suffix(".csv"))
    assert np.all(np.diff(csv["time_s"]) > 0) and np.all(np.diff(csv["tick"]) > 0)
    assert set(csv["segment"]) == {0.0, 1.0}
    assert csv["active_L0"][0] == 1 and csv["theta_L0"][0] != 0.0  # the first row is a measurement
    # The summary: N ticks, N tick periods of device time, the span with its gap.
    m = _first_line(out, r"recorded (\d+) ticks \(([\d.]+) s device time, ([\d.]+) ms a tick\) over ([\d.]+) s "
                         r"with 1 link gap \(([\d.]+) s without telemetry\)")
    n, t_s, period_ms, span_s, lost_s = int(m[1]), float(m[2]), float(m[3]), float(m[4]), float(m[5])
    assert n == len(csv["tick"]) == meta["samples"] and period_ms == pytest.approx(75, abs=0.01)
    assert t_s == pytest.approx(n * period_ms / 1000, abs=0.01)
    assert span_s == pytest.approx(csv["time_s"][-1] - csv["time_s"][0], abs=0.01)
    assert lost_s >= 0.5  # at least the time the emulator was down
    _, back, counts = replay(run.with_suffix(".sglog"))  # the log gives the same recording, to its end note
    assert len(back) == n and np.allclose(back.time_s, csv["time_s"], atol=1e-6)
    assert np.array_equal(back.tick, csv["tick"]) and np.array_equal(back.segment, csv["segment"])
    assert counts["telemetry"] > n  # the ticks sent while `record` stopped the device are counted, not kept


@needs_emu
def test_ctrl_c_exits_130_and_leaves_a_complete_readable_partial_run(tmp_path: Path) -> None:
    topo_file = tmp_path / "t.toml"
    topo_file.write_text(build_family("complete", modules=3, k=150.0).to_toml())
    run = tmp_path / "cut"
    with Emulator("--modules", "3", "--clock", "realtime", "--radio", "ideal") as emu:
        proc = subprocess.Popen([sys.executable, "-m", "syncgraph", "record", "--port", emu.url, "--topology",
                                 str(topo_file), "--seconds", "30", "--out", str(run), "--json"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_for(run.with_suffix(".sglog"))
        time.sleep(1.0)
        os.kill(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err
    doc = json.loads(out)
    assert doc["kind"] == "Interrupted" and "saved" in doc["error"]
    meta = json.loads(run.with_suffix(".json").read_text())
    csv = read_csv(run.with_suffix(".csv"))
    assert meta["status"] == "interrupted" and meta["samples"] == len(csv["tick"]) > 5
    assert not list(tmp_path.glob("*.part"))
    _, back, _ = replay(run.with_suffix(".sglog"))
    assert len(back) == len(csv["tick"]) and np.allclose(back.time_s, csv["time_s"], atol=1e-6)


@needs_emu
def test_a_lockstep_emulator_reset_mid_run_carries_its_own_device_time() -> None:
    """The lockstep case, through the API: the emulator behind socket:// is killed and started again
    between two batches of sim_step; the reset device's time follows the samples before it."""
    topo = build_family("complete", modules=3, k=150.0)
    with Emulator("--modules", "3", "--radio", "ideal") as emu:
        dev = connect(emu.url, reconnect_s=10.0)
        killed: list[float] = []

        def restore(d: Device) -> str:
            d.push(topo)
            d.start()
            return "pushed, started"

        def progress(done: float, total: float) -> None:
            if done >= 3.0 and not killed:  # a device reset between two batches
                emu.kill()
                emu.start()
                killed.append(done)

        try:
            dev.restore = restore
            dev.push(topo)
            dev.start()
            rec = dev.run_for(6.0, progress=progress)
        finally:
            dev.close()
    assert killed and len(rec.gaps) == 1
    gap = rec.gaps[0]
    a = gap["after_sample"]
    assert gap["lockstep"] and gap["device_reset"] and rec.device_tick[a] < rec.device_tick[a - 1]
    assert np.all(np.diff(rec.time_s) > 0) and np.all(np.diff(rec.tick) > 0)
    # In lockstep the reset device's own count since its boot is the time that passed.
    assert rec.time_s[a] - rec.time_s[a - 1] == pytest.approx(max(0.075, rec.device_time_s[a]), abs=1e-9)
    assert rec.tick[a] - rec.tick[a - 1] == max(1, round((rec.time_s[a] - rec.time_s[a - 1]) / 0.075))
