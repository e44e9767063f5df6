"""Every command in README.md, run as a newcomer would run it.

Each fenced block names what it needs after its language: ``run`` blocks are run here in
order in one scratch directory (shell blocks with bash -eu, Python blocks with this
interpreter), with this environment's `syncgraph` and `syncgraph-emu` first on PATH, a HOME
and a background-emulator state root of their own; ``long`` blocks (minutes: CI, the
experiments, pip install) and ``hardware`` blocks (robots on a serial port) are shown as
skipped, with why. A block that says neither fails the test, so no command goes unchecked.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from emulator_marks import needs_emulator

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
KINDS = {"run", "long", "hardware"}
SKIP_WHY = {"long": "long: runs for minutes; covered by make test / CI, tests/experiments or `pytest -m slow`",
            "hardware": "hardware: needs robots on a serial port"}
FENCE = re.compile(r"^```(\S*)([^\n]*)\n(.*?)^```\s*$", re.MULTILINE | re.DOTALL)


@dataclass(frozen=True)
class Block:
    line: int
    language: str
    kind: str
    code: str


def readme_blocks(text: str) -> list[Block]:
    """The fenced blocks of ``text`` with their line, language and kind (the first word after the language)."""
    out = []
    for m in FENCE.finditer(text):
        words = m[2].split()
        out.append(Block(text.count("\n", 0, m.start()) + 1, m[1], words[0] if words else "", m[3]))
    return out


BLOCKS = readme_blocks(README.read_text(encoding="utf-8"))


def test_every_block_says_what_it_needs() -> None:
    unmarked = [f"README.md:{b.line} ({b.language or 'no language'})" for b in BLOCKS if b.kind not in KINDS]
    assert unmarked == [], f"mark these blocks run, long or hardware after the language: {unmarked}"
    assert sum(b.kind == "run" for b in BLOCKS) >= 3


def test_the_block_reader_can_fail() -> None:
    blocks = readme_blocks("x\n```sh run\necho hi\n```\n\n```python\nprint(1)\n```\n")
    assert [(b.line, b.language, b.kind, b.code) for b in blocks] == [(2, "sh", "run", "echo hi\n"),
                                                                       (6, "python", "", "print(1)\n")]


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The newcomer's shell: a scratch directory, its own HOME and emulator state, this venv first."""
    d = tmp_path_factory.mktemp("readme")
    (d / "home").mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("SYNCGRAPH_PORT", "COLUMNS")}
    env.update(HOME=str(d / "home"), SYNCGRAPH_EMU_STATE=str(d / "emu-state"), COLUMNS="200",
               PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '/usr/bin:/bin')}", PWD=str(d))
    yield {"cwd": str(d), **env}
    subprocess.run([str(Path(sys.executable).parent / "syncgraph"), "emu", "stop", "--all"], env=env, cwd=d,
                   capture_output=True, timeout=60)


@needs_emulator
@pytest.mark.parametrize("block", BLOCKS, ids=[f"README.md:{b.line}:{b.kind or 'unmarked'}" for b in BLOCKS])
def test_readme_block(block: Block, scratch: dict[str, str]) -> None:
    if block.kind in SKIP_WHY:
        pytest.skip(SKIP_WHY[block.kind])
    if block.kind != "run":
        pytest.fail(f"README.md:{block.line} is not marked run, long or hardware")
    env = dict(scratch)
    cwd = env.pop("cwd")
    if block.language == "python":
        cmd = [sys.executable, "-c", block.code]
    elif block.language in ("sh", "bash", "console"):
        cmd = ["bash", "-euo", "pipefail", "-c", block.code]
    else:
        pytest.fail(f"README.md:{block.line}: a run block in {block.language!r}, which this test cannot run")
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"README.md:{block.line} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
