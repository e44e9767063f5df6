"""End to end against syncgraph-emu: push, record, replay, plot, calibrate, deactivate, estop.

Skipped (with the reason) only when the emulator binary has not been built.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from emulator_marks import needs_emulator
from syncgraph.cli.app import cli
from syncgraph.errors import DeviceError, TopologyError
from syncgraph.proto import generated as g
from syncgraph.session.device import connect
from syncgraph.topology import build_family

pytestmark = needs_emulator

URL = "emu://?modules=4&seed=3"


def test_push_is_active_and_reported_in_telemetry() -> None:
    t = build_family("phase", modules=4, k=200.0, g=100.0, total=2, positive=1, tick_ms=50)
    with connect(URL) as dev:
        assert dev.is_emulator and dev.lockstep
        h = dev.push(t)
        dev.start()
        rec = dev.run_for(2.0)
        got_hash, blob = dev.read_table()
    assert h == got_hash == t.table_hash() and blob == t.to_blob()
    assert np.all(rec.table_hash == h)
    assert len(rec) == pytest.approx(2.0 / 0.05, abs=1)
    assert np.allclose(np.diff(rec.time_s), 0.05)


def test_invalid_topology_never_reaches_the_emulator(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('modules = 4\nbase = 1000\n[[edges]]\nsrc = "L0"\ndst = "L0"\nweight = 1\n')
    with connect(URL) as dev:
        before = dev.stats()["serial_frames_rx"]
        with pytest.raises(TopologyError, match="self-loop"):
            dev.push(bad)
        after = dev.stats()["serial_frames_rx"]
    assert after - before == 1  # only the get_stats request itself


def test_record_replay_plot_through_the_cli(tmp_path: Path) -> None:
    topo = tmp_path / "t.toml"
    r = CliRunner().invoke(cli, ["topology", "complete", "--modules", "4", "--k", "200", "-o", str(topo)])
    assert r.exit_code == 0
    run = tmp_path / "run"
    r = CliRunner().invoke(cli, ["record", "--port", URL, "--topology", str(topo), "--seconds", "5", "--out",
                                 str(run), "--json"])
    assert r.exit_code == 0, r.output
    res = json.loads(r.output)
    csv_rows = (tmp_path / "run.csv").read_text().splitlines()
    assert len(csv_rows) == res["samples"] + 1 and csv_rows[0].startswith("time_s,tick,segment,theta_L0,theta_L1")
    meta = json.loads((tmp_path / "run.json").read_text())
    assert meta["device"]["role"] == "emulator" and meta["topology"]["modules"] == 4
    rp = CliRunner().invoke(cli, ["replay", str(run), "--json"])
    assert rp.exit_code == 0 and json.loads(rp.output)["samples"] == res["samples"]
    assert json.loads(rp.output)["frames"]["bad_frames"] == 0
    pl = CliRunner().invoke(cli, ["plot", str(run)])
    assert pl.exit_code == 0 and (tmp_path / "run.png").stat().st_size > 10_000


def test_deactivated_module_keeps_turning_and_is_flagged() -> None:
    with connect(URL) as dev:
        dev.push(build_family("complete", modules=4, k=200.0))
        dev.start()
        dev.run_for(2.0)
        dev.deactivate(2)
        dev.run_for(0.5)
        rec = dev.run_for(3.0)
        dev.reactivate(2)
        dev.run_for(1.0)
        back = dev.run_for(1.0)
    assert not rec.active[:, 4:6].any() and rec.active[:, [0, 1, 2, 3, 6, 7]].all()
    assert back.active.all()
    # The coordinator keeps using the silent module's last reported angles; the others keep turning.
    assert np.ptp(rec.angles[:, 4:6], axis=0).max() == 0
    assert (rec.flags[:, 4:6] & int(g.NodeFlag.stale)).all()
    from syncgraph.calibrate import leg_frequencies

    f = leg_frequencies(rec)
    assert np.all(f[[0, 1, 2, 3, 6, 7]] > 0.3) and np.isnan(f[4:6]).all()
    assert np.ptp(back.angles[:, 4:6], axis=0).min() > 0  # reactivated: fresh angles again


def test_estop_zeroes_outputs_and_latches_until_arm() -> None:
    with connect(URL) as dev:
        dev.push(build_family("complete", modules=4, k=100.0))
        dev.start()
        dev.run_for(1.0)
        dev.estop()
        rec = dev.run_for(1.0)
        with pytest.raises(DeviceError) as ei:
            dev.start()
        assert ei.value.status == "estop_latched"
        dev.arm()
        dev.start()
        after = dev.run_for(2.0)
    assert (rec.state[-1] & int(g.StateFlag.estop)) and np.all(rec.comparators[-5:] == 0)
    assert not (after.state[-1] & int(g.StateFlag.estop)) and after.comparators[-1].max() > 0


def test_after_a_cut_link_a_module_moves_again_only_by_the_hosts_arm_or_its_policy() -> None:
    fs = int(g.NodeFlag.failsafe)

    def cut_for(dev, seconds: float) -> np.ndarray:  # noqa: ANN001
        dev.sim_fault("cut_link", 1)
        dev.run_for(seconds)
        dev.sim_fault("restore_link", 1)
        return dev.run_for(2.0).flags[-5:, 2:4]  # module 1's legs, well after the link came back

    with connect("emu://?modules=2&seed=4") as dev:
        dev.push(build_family("complete", modules=2, k=50.0))
        dev.start()
        dev.run_for(1.0)
        assert (cut_for(dev, 1.0) & fs).all()  # the default: it waits at 0 for the host
        dev.arm()
        assert not (dev.run_for(1.0).flags[-5:, 2:4] & fs).any()
        dev.set_rearm_policy(1.5)
        assert not (cut_for(dev, 0.8) & fs).any()  # shorter than the policy: resumed by itself
        assert (cut_for(dev, 3.0) & fs).all()  # longer: waits again
        with pytest.raises(ValueError, match="above the device's limit"):
            dev.set_rearm_policy(g.REARM_MAX_FAILSAFE_MS / 1000 + 1)
        with pytest.raises(ValueError, match=">= 0"):
            dev.set_rearm_policy(-1)


def test_calibrate_stores_rising_curves(tmp_path: Path) -> None:
    from syncgraph.calibrate import calibrate, save_calibration

    with connect("emu://?modules=2&seed=5") as dev:
        res = calibrate(dev, 2, steps=5, cmp_min=700, cmp_max=1900, settle_s=1.5, measure_s=3.0)
        stored = [dev.calib_get(i) for i in range(4)]
    assert not res.failed
    for i, name in enumerate(("L0", "R0", "L1", "R1")):
        c = res.curves[name]
        f = [c.freq_hz(x) for x in (c.cmp_min, (c.cmp_min + c.cmp_max) / 2, c.cmp_max)]
        assert f[0] < f[1] < f[2] and f[0] > 0
        s = stored[i]
        assert s is not None and (s.cmp_min, s.cmp_max) == (c.cmp_min, c.cmp_max)
        assert s.c1 == pytest.approx(c.c1, rel=1e-5)
    save_calibration(res, tmp_path / "cal.json")
    assert json.loads((tmp_path / "cal.json").read_text())["legs"].keys() == {"L0", "R0", "L1", "R1"}


def test_demo_writes_everything_and_programs_the_phase(tmp_path: Path) -> None:
    r = CliRunner().invoke(cli, ["demo", "--out", str(tmp_path / "demo"), "--json"])
    assert r.exit_code == 0, r.output
    res = json.loads(r.output)
    for k in ("sglog", "csv", "json", "png"):
        assert Path(res["files"][k]).is_file()
    s = res["summary"]
    assert s["negative"]["phase_diff_rad"] > s["positive"]["phase_diff_rad"] + 1.0


def test_learner_events_are_recorded() -> None:
    with connect("emu://?modules=5&seed=2") as dev:
        dev.push(build_family("complete", modules=5, k=200.0))
        dev.start()
        dev.learner_config(target_rad=float(np.pi), weight=60.0)
        dev.learner_candidates([(2 * m, 2 * m + 1, s) for m in range(5) for s in (1, -1)])
        dev.learner_control("start")
        rec = dev.run_for(10.0)
        st = dev.learner_status()
    assert st.running == 1 and st.candidates == 10
    assert len(rec.learner_events) == st.decisions > 0
    assert rec.learner_events[0]["action"] in {a.name for a in g.LearnerAction}
    assert (rec.state & int(g.StateFlag.learner)).all()


def test_realtime_clock_waits_on_the_wall_clock() -> None:
    import time

    with connect("emu://?modules=2&seed=1&clock=realtime") as dev:
        assert not dev.lockstep
        dev.push(build_family("complete", modules=2, k=100.0))
        dev.start()
        t0 = time.monotonic()
        rec = dev.run_for(1.0)
        wall = time.monotonic() - t0
    assert wall >= 1.0 and len(rec) >= 1.0 / 0.075 - 2
