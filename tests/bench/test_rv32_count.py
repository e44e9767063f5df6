"""The rv32 instruction counter behind bench/rv32 counts exactly what it should.

Each program here is built like the benchmark programs (start.S, rt.cpp, the
cross flags) and run under qemu-riscv32; the expected counts are worked out
by hand from the instructions written below.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench" / "rv32"))

import rv32_count  # noqa: E402

MARK0 = [("sg_mark_begin_0", "sg_mark_end_0")]

# main: call the begin marker, run a 3-instruction loop `iterations` times,
# call the end marker, return 0. Counted (see start.S): the `li` that loads
# the loop count, 3 per iteration, and the `jal` into the end marker.
LOOP_MAIN = """
  .text
  .globl main
main:
  addi sp, sp, -16
  sw ra, 12(sp)
  jal ra, sg_mark_begin_0
  li t0, {iterations}
1:
  addi t0, t0, -1
  nop
  bnez t0, 1b
  jal ra, sg_mark_end_0
  lw ra, 12(sp)
  addi sp, sp, 16
  li a0, 0
  ret
"""

FLOAT_MAIN = """
extern "C" void sg_mark_begin_0();
extern "C" void sg_mark_end_0();
volatile float g_a = 1.5f;
volatile float g_b = 3.25f;
volatile float g_out = 0.0f;
volatile int g_iout = 0;
int main(int, char**) {
  sg_mark_begin_0();
  for (int i = 0; i < 10; ++i) g_out = g_a * g_b;
  sg_mark_end_0();
  sg_mark_begin_0();
  for (int i = 0; i < 10; ++i) g_iout = g_iout * 3 + i;
  sg_mark_end_0();
  return 0;
}
"""


@pytest.fixture(scope="module")
def plugin(tmp_path_factory: pytest.TempPathFactory) -> Path:
    rv32_count.require_tools()
    return rv32_count.build_plugin(tmp_path_factory.mktemp("plugin"))


def loop_program(tmp: Path, iterations: int) -> Path:
    src = tmp / f"loop_{iterations}.S"
    src.write_text(LOOP_MAIN.format(iterations=iterations))
    return rv32_count.build_program(tmp, f"loop_{iterations}", [src], with_core=False)


@pytest.mark.parametrize("iterations", [1, 1000, 4321])
def test_a_known_loop_is_counted_exactly(tmp_path: Path, plugin: Path, iterations: int) -> None:
    elf = loop_program(tmp_path, iterations)
    segs = rv32_count.count(elf, [], MARK0, plugin).segments
    # `li` is one addi for a 12-bit signed immediate, lui + addi above 2047.
    li = 1 if iterations < 2048 else 2
    assert [(s.instructions, s.soft_float_instructions) for s in segs] == [(3 * iterations + li + 1, 0)]


def test_the_exec_trace_agrees_on_the_loop(tmp_path: Path) -> None:
    # An independent counter (qemu's one-instruction-per-block exec log): two
    # programs that differ only in the loop count differ by 3 per iteration.
    rv32_count.require_tools()
    short = rv32_count.trace_count(loop_program(tmp_path, 250), [])
    long = rv32_count.trace_count(loop_program(tmp_path, 1000), [])
    assert long - short == 3 * 750
    assert short > 3 * 250 + 2


def test_soft_float_instructions_are_attributed(tmp_path: Path, plugin: Path) -> None:
    src = tmp_path / "float_main.cpp"
    src.write_text(FLOAT_MAIN)
    elf = rv32_count.build_program(tmp_path, "float_main", [src], with_core=False)
    names = [name for name, _, _ in rv32_count.soft_float_ranges(elf)]
    assert "__mulsf3" in names
    counted = rv32_count.count(elf, [], MARK0, plugin)
    floats, ints = counted.segments
    # Ten multiplies through libgcc's __mulsf3 (well over 20 instructions each)
    # plus the loop and the volatile loads and stores around them.
    assert floats.soft_float_instructions >= 10 * 20
    assert floats.instructions > floats.soft_float_instructions
    assert ints.soft_float_instructions == 0
    assert 0 < ints.instructions < floats.soft_float_instructions
    # The flat profile of both segments adds up, and puts the soft-float
    # instructions in the soft-float routines.
    rows = dict(counted.profile[0])
    assert sum(rows.values()) == floats.instructions + ints.instructions
    soft = sum(n for name, n in rows.items() if rv32_count.SOFT_FLOAT_SYMBOL.match(name))
    assert soft == floats.soft_float_instructions
    assert rows["main"] == floats.instructions + ints.instructions - soft


def test_excluded_functions_are_not_counted(tmp_path: Path, plugin: Path) -> None:
    src = tmp_path / "float_main.cpp"
    src.write_text(FLOAT_MAIN)
    elf = rv32_count.build_program(tmp_path, "float_main", [src], with_core=False)
    full = rv32_count.count(elf, [], MARK0, plugin)
    cut = rv32_count.count(elf, [], MARK0, plugin, exclude=r"^__mulsf3$")
    mulsf3 = dict(full.profile[0])["__mulsf3"]
    assert mulsf3 > 0
    assert cut.segments[0].instructions == full.segments[0].instructions - mulsf3
    assert cut.segments[0].soft_float_instructions == full.segments[0].soft_float_instructions - mulsf3
    assert "__mulsf3" not in dict(cut.profile[0])


def test_a_failing_program_is_reported(tmp_path: Path, plugin: Path) -> None:
    src = tmp_path / "exit3.S"
    src.write_text("  .text\n  .globl main\nmain:\n  li a0, 3\n  ret\n")
    elf = rv32_count.build_program(tmp_path, "exit3", [src], with_core=False)
    with pytest.raises(rv32_count.CountError, match="status 3"):
        rv32_count.count(elf, [], MARK0, plugin)
