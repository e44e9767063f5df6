"""RUN.sglog / RUN.csv / RUN.json formats, replay round trip and plots."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from emulator_marks import needs_emulator
from syncgraph.plots import plot_run
from syncgraph.recording.files import csv_columns, read_csv, run_metadata, run_paths, save_run
from syncgraph.recording.model import Recording
from syncgraph.recording.replay import replay
from syncgraph.recording.sglog import MAGIC, SglogError, SglogWriter, read_sglog
from syncgraph.topology import build_family
from syncgraph.version import __version__


@pytest.fixture
def recorded(emu_dev, tmp_path: Path):  # noqa: ANN201
    """A 4-module run of 2 s with module 2 deactivated halfway, logged to RUN.sglog."""
    run = tmp_path / "run"
    topo = build_family("phase", modules=4, k=200.0, g=80.0, total=2, positive=0)
    paths = run_paths(run)
    with SglogWriter(paths["sglog"], {"modules": 4}) as log:
        emu_dev.set_sink(log)
        emu_dev.push(topo)
        emu_dev.start()
        a = emu_dev.run_for(1.0, keep_earlier=True)
        emu_dev.deactivate(2)
        b = emu_dev.run_for(1.0, keep_earlier=True)
        emu_dev.set_sink(None)
    rec = Recording.concat([a, b])
    save_run(rec, run, run_metadata(topology=topo, parameters={"seconds": 2.0}, device=emu_dev.describe(),
                                    recording=rec))
    return run, rec, topo


@needs_emulator
def test_csv_has_the_documented_columns_and_values(recorded) -> None:
    run, rec, _ = recorded
    cols = csv_columns(4)
    assert cols[:3] == ["time_s", "tick", "segment"]
    assert cols[3:7] == ["theta_L0", "theta_L1", "theta_L2", "theta_L3"] and cols[7] == "theta_R0"
    assert cols[11] == "cmp_L0" and cols[19] == "active_L0" and cols[-1] == "active_R3" and len(cols) == 3 + 3 * 8
    header = Path(run_paths(run)["csv"]).read_text().splitlines()[0]
    assert header == ",".join(cols)
    data = read_csv(run_paths(run)["csv"])
    assert len(data["tick"]) == len(rec) and not data["segment"].any()  # no gap: one segment
    assert np.allclose(data["theta_R1"], rec.angles[:, 3], atol=1e-6)
    assert np.array_equal(data["cmp_L2"], rec.comparators[:, 4])
    assert all(0 <= data[f"theta_{s}{m}"].min() and data[f"theta_{s}{m}"].max() < 2 * math.pi
               for s in "LR" for m in range(4))
    half = int(np.flatnonzero(rec.time_s >= rec.time_s[0] + 1.0)[0])  # deactivated after 1 s of device time
    assert data["active_L2"][:half - 1].all() and not data["active_L2"][half + 1:].any()
    assert data["active_R1"].all()


@needs_emulator
def test_json_holds_topology_parameters_device_and_host_version(recorded) -> None:
    run, rec, topo = recorded
    meta = json.loads(run_paths(run)["json"].read_text())
    assert meta["topology"] == json.loads(json.dumps(topo.to_dict()))
    assert meta["parameters"] == {"seconds": 2.0}
    assert meta["device"]["role"] == "emulator" and meta["host_version"] == __version__
    assert meta["start_time"] and meta["samples"] == len(rec) and meta["modules"] == 4


@needs_emulator
def test_replay_reproduces_the_live_recording(recorded) -> None:
    run, rec, _ = recorded
    meta, back, counts = replay(run_paths(run)["sglog"])
    assert meta == {"modules": 4}
    assert len(back) == len(rec)
    for name in ("time_s", "tick", "angles", "comparators", "flags", "r_left", "psi_right", "table_hash"):
        assert np.array_equal(getattr(back, name), getattr(rec, name)), name
    # One telemetry frame more than samples: the tick the push waited for, before any module was heard.
    assert counts["telemetry"] == len(rec) + 1 and counts["tx_frames"] > 0 and counts["bad_frames"] == 0
    assert counts["ack"] >= 1


@needs_emulator
def test_sglog_is_lossless_raw_frames(recorded) -> None:
    run, _, _ = recorded
    _, frames = read_sglog(run_paths(run)["sglog"])
    assert all(f.raw.endswith(b"\x00") and b"\x00" not in f.raw[:-1] for f in frames)
    assert all(frames[i].t_ns <= frames[i + 1].t_ns for i in range(len(frames) - 1))
    assert {f.direction for f in frames} == {0, 1}


@needs_emulator
def test_truncated_sglog_keeps_complete_records(recorded, tmp_path: Path) -> None:
    run, rec, _ = recorded
    data = run_paths(run)["sglog"].read_bytes()
    _, frames = read_sglog(run_paths(run)["sglog"])
    tail = 0  # bytes of the records after the last telemetry frame (acks, requests)
    for f in reversed(frames):
        if f.direction == 0 and len(f.raw) > 40:  # telemetry is the only long frame from the device here
            break
        tail += 13 + len(f.raw)
    cut = tmp_path / "cut.sglog"
    cut.write_bytes(data[:len(data) - tail - 5])  # cut inside the last telemetry record
    _, back, _ = replay(cut)
    assert len(back) == len(rec) - 1


def test_not_an_sglog(tmp_path: Path) -> None:
    p = tmp_path / "x.sglog"
    p.write_bytes(b"hello world, not a log")
    with pytest.raises(SglogError, match="bad magic"):
        read_sglog(p)
    assert MAGIC.startswith(b"SGLOG")


@needs_emulator
def test_plot_writes_a_png(recorded, tmp_path: Path) -> None:
    _, rec, _ = recorded
    out = plot_run(rec, tmp_path / "p.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_phase_difference_is_wrapped() -> None:
    r = Recording.empty(1)
    r.psi_left = np.array([0.1, 6.2])
    r.psi_right = np.array([6.2, 0.1])
    d = r.phase_difference()
    assert np.all(np.abs(d) < 0.3)
