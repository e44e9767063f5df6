"""Calibration on the emulator's ideal plant (leg speed 4 * cmp / TOP rev/s), whose curve is known in closed form."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from emulator_marks import emulator_url, needs_emulator
from syncgraph.calibrate import calibrate, leg_frequencies, save_calibration
from syncgraph.cli.app import cli
from syncgraph.errors import CalibrationError
from syncgraph.proto import generated as g
from syncgraph.topology import build_family, load_topology
from syncgraph.topology.calibration import fit_curve


IDEAL_HZ = 4.0  # the emulator's ideal leg: rev/s at cmp = TOP


@needs_emulator
def test_sweep_fits_the_plant_curve_and_stores_it(emulator, tmp_path: Path) -> None:
    dev = emulator(2)
    before = build_family("complete", modules=2, k=30.0)
    dev.push(before)
    res = calibrate(dev, 2, steps=5, cmp_min=400, cmp_max=1600, settle_s=0.5, measure_s=2.0)
    slope = IDEAL_HZ / g.TOP
    for i, name in enumerate(("L0", "R0", "L1", "R1")):
        c = res.curves[name]
        for cmp_ in (400, 1000, 1600):
            assert c.freq_hz(cmp_) == pytest.approx(slope * cmp_, abs=0.02)
        stored = dev.calib_get(i)
        assert stored is not None and (stored.cmp_min, stored.cmp_max) == (400, 1600)
    assert not res.failed
    assert dev.read_table()[0] == before.table_hash()  # the previous table is back
    path = save_calibration(res, tmp_path / "cal.json")
    data = json.loads(path.read_text())
    assert set(data["legs"]) == {"L0", "R0", "L1", "R1"} and data["points"]["comparators"][0] == 400
    # A topology can now ask for frequencies through this file.
    (tmp_path / "t.toml").write_text('modules = 2\n[frequencies]\nmean_hz = 1.5\nstd_hz = 0.0\nseed = 1\n'
                                     'calibration = "cal.json"\n')
    t = load_topology(tmp_path / "t.toml")
    assert all(abs(b * slope - 1.5) < 0.01 for b in t.bases)


def test_leg_that_never_turns_cannot_be_fitted() -> None:
    with pytest.raises(CalibrationError, match="turned at only 1 of 4"):
        fit_curve(np.array([0, 500, 1000, 1500]), np.array([0.0, 0.0, 0.0, 2.0]))


@needs_emulator
def test_frequency_from_unwrapped_angles(emulator) -> None:
    dev = emulator(1)
    dev.push(build_family("complete", modules=1, k=0.0, base=1000))
    dev.start()
    f = leg_frequencies(dev.run_for(3.0))
    assert np.allclose(f, IDEAL_HZ * 1000 / g.TOP, atol=0.01)


@needs_emulator
def test_cli_calibrate(tmp_path: Path) -> None:
    r = CliRunner().invoke(cli, ["calibrate", "--port", emulator_url(1), "--modules", "1", "--steps", "4", "--cmp-max", "1800", "--settle",
                                 "0.3", "--measure", "1", "--out", str(tmp_path / "c.json"), "--json"])
    assert r.exit_code == 0, r.output
    assert set(json.loads(r.output)["legs"]) == {"L0", "R0"} and (tmp_path / "c.json").is_file()
