"""The rv32 tick benchmark builds against the current core and measures real ticks.

tick_program.cpp checks its own set-up (table running, every module armed and
tracked, module 0 driving the comparators it was sent) and exits non-zero
otherwise; these tests make sure it still builds and passes those checks,
that its counts repeat exactly, and that the benchmark prints the agreed shape.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench" / "rv32"))

import bench_rv32  # noqa: E402
import rv32_count  # noqa: E402


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("rv32")


@pytest.fixture(scope="module")
def built(build_dir: Path) -> tuple[Path, Path]:
    # Laid out as bench_rv32 lays out its build directory, so that the last
    # test reuses these objects.
    rv32_count.require_tools()
    plugin = rv32_count.build_plugin(build_dir)
    elf = rv32_count.build_program(build_dir / "float", "tick_program", [ROOT / "bench" / "rv32" / "tick_program.cpp"])
    return elf, plugin


def run(built: tuple[Path, Path], size: str) -> rv32_count.Counted:
    elf, plugin = built
    return rv32_count.count(elf, [size], bench_rv32.MARKS, plugin, exclude=bench_rv32.FAKE_HARDWARE)


def test_paper_ticks_are_counted_and_repeat_exactly(built: tuple[Path, Path]) -> None:
    first, second = run(built, "paper"), run(built, "paper")
    assert first.segments == second.segments
    coordinator, module = first.of(0), first.of(1)
    assert len(coordinator) == len(module) == 8
    assert all(s.instructions > 0 for s in coordinator + module)
    functions = {bench_rv32.short_name(name) for name, _ in first.profile[0]}
    assert {"sg::compute_law", "sg::compute_order", "sg::cobs_encode"} <= functions
    assert "sg::radio_open" in {bench_rv32.short_name(name) for name, _ in first.profile[1]}
    # The fake hardware is left out entirely.
    assert not any("Bench" in name for rows in first.profile.values() for name, _ in rows)


def test_the_largest_table_costs_more_per_tick(built: tuple[Path, Path]) -> None:
    paper = run(built, "paper").of(0)
    largest = run(built, "max").of(0)
    assert min(s.instructions for s in largest) > 10 * max(s.instructions for s in paper)


def test_an_unknown_size_is_refused(built: tuple[Path, Path]) -> None:
    with pytest.raises(rv32_count.CountError, match="status 2"):
        run(built, "huge")


def test_the_benchmark_prints_the_agreed_shape(build_dir: Path, built: tuple[Path, Path],
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert bench_rv32.main(["--sizes", "paper", "--build-dir", str(build_dir)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["bench"] == "rv32_instructions" and out["clock_mhz"] == 160
    assert {(e["path"], e["size"], e["arith"]) for e in out["entries"]} == {
        (path, "paper", arith) for path in ("coordinator_tick", "module_tick") for arith in ("float", "fixed")}
    by = {(e["path"], e["arith"]): e for e in out["entries"]}
    # The C6 profile's integer law: the per-edge work leaves the soft-float routines.
    assert by[("coordinator_tick", "fixed")]["instructions"] < by[("coordinator_tick", "float")]["instructions"] / 2
    assert by[("coordinator_tick", "fixed")]["soft_float_instructions"] < \
        by[("coordinator_tick", "float")]["soft_float_instructions"] / 5
    for e in out["entries"]:
        assert e["instructions_min"] <= e["instructions"] <= e["instructions_max"]
        assert 0 <= e["soft_float_instructions"] <= e["instructions"]
        assert e["us_at_cpi1"] == pytest.approx(e["instructions"] / 160, abs=0.05)
