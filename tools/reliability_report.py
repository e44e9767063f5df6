"""Turns the figures the reliability checks measured (JSON lines) into reliability-report.md.

Every number in the report comes from the run: this script only groups, orders
and formats. Each figure names the test that measured it ("test": a doctest
test case of tests/reliability, a step of host_campaign.py, or a tool); CHECKS
below is the one place that files those tests under the report's numbered
checks. The report fails when a figure comes from a test CHECKS does not list,
or when CHECKS and the tests in tests/reliability disagree, so that renaming a
test without updating the table cannot quietly drop its figures or leave a
check unmeasured. Usage (tools/reliability.sh calls it):

    python tools/reliability_report.py FIGURES.jsonl --out reliability-report.md [--timing core=12 ...] [--logs DIR]
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TESTS = REPO / "tests" / "reliability"


@dataclass(frozen=True)
class Check:
    """One numbered check of the report and the tests that measure it."""

    title: str
    test_cases: tuple[str, ...] = ()  # doctest TEST_CASEs in tests/reliability/*.cpp; each writes figures
    steps: tuple[str, ...] = ()  # other figure sources: host_campaign.py steps and tools
    pytest_files: tuple[str, ...] = ()  # tests/reliability/test_host_*.py that test it without writing figures


CHECKS: dict[int, Check] = {
    1: Check("Loss of command (fail-safe)", test_cases=(
        "a module whose commands stop at a random phase holds them <= 3 ticks, is at 0 by 500 ms "
        "and stays at 0 until the host arms",)),
    2: Check("Emergency stop under 30 % loss", test_cases=(
        "an emergency stop under 30 % loss reaches all 9 modules and stays latched through a coordinator "
        "and a module reboot until the host arms",)),
    3: Check("Output limits for any input", test_cases=(
        "no module output leaves 0..TOP for random and malformed authenticated commands",
        "the law never commands outside 0..TOP, and non-finite or oversized weights never reach it")),
    4: Check("Synchronisation under loss", test_cases=(
        "9 modules synchronise under 30 % independent and 20 % bursty loss; a silenced module is flagged "
        "stale while the others stay locked",)),
    5: Check("Duplicates and reordering", test_cases=(
        "with 10 % duplicated and 10 % reordered frames each counter is applied once, never older over newer, "
        "and duplicates are counted",)),
    6: Check("Forgeries", test_cases=(
        "forged frames (flipped bit, wrong key, cut tag) are never accepted and never move the replay window",)),
    7: Check("Replays, epochs, key handling", test_cases=(
        "recordings replayed later, after a coordinator reboot and after a module reboot are all refused",
        "a power cut at every store write never lets an epoch repeat or a recording through",
        "the key goes in over serial only; never on air, never in anything the devices write"),
        steps=("tools/key_scan.py", "tools/reliability.sh: files written outside the build folders")),
    8: Check("Long run across the counter wrap", test_cases=(
        "a long run across the radio counter wrap: no reject storm, no false accept, no heap, no missed tick",)),
    9: Check("Serial decoder under corruption", test_cases=(
        "the serial decoder loses at most one valid frame per corruption event and accepts no frame "
        "from random bytes",), steps=("host_campaign.py: hostile_peers",)),
    10: Check("Fuzzing", steps=("host_campaign.py: loader_fuzz", "host_campaign.py: decoder_fuzz", "tools/fuzz.sh"),
              pytest_files=("test_host_fuzz_framing.py", "test_host_fuzz_topology.py")),
    11: Check("Schema mismatch", test_cases=(
        "a peer with another schema fingerprint gets info, then a distinct error for every request",),
        steps=("host_campaign.py: schema_mismatch",), pytest_files=("test_host_mismatch.py",)),
    12: Check("Malformed topology files", steps=("host_campaign.py: malformed_files", "host_campaign.py: loader_time"),
              pytest_files=("test_host_malformed.py",)),
    13: Check("Atomic table push", test_cases=(
        "a table push cut at every byte leaves exactly the old or the new table; a retry succeeds",)),
    14: Check("Persistent config", test_cases=(
        "a power cut during a config save leaves the old or the new config, or safe defaults with a logged reason",
        "blank or corrupt records boot to safe defaults, motors disabled, reason logged")),
    15: Check("Host link", steps=("host_campaign.py: link_loss",), pytest_files=("test_host_linkloss.py",)),
}


def check_of(test: str) -> int | None:
    """The number of the check that `test` (a figure's source) measures, or None if CHECKS does not list it."""
    for number, c in CHECKS.items():
        if test in c.test_cases or test in c.steps:
            return number
    return None


def table_errors(rows: list[dict], tests_dir: Path = TESTS) -> list[str]:
    """Where CHECKS, the figures and the test sources disagree, one message each."""
    errors = []
    for r in rows:
        if check_of(r.get("test", "")) is None:
            errors.append(f"figure {r.get('what')!r} comes from {r.get('test')!r}, which no check in CHECKS lists")
    cases_in_sources = {m.group(1) for f in sorted(tests_dir.glob("*.cpp"))
                        for m in re.finditer(r'TEST_CASE\("((?:[^"\\]|\\.)*)"', f.read_text())}
    listed_cases = {t for c in CHECKS.values() for t in c.test_cases}
    errors += [f"CHECKS lists the test case {t!r}, which no file in {tests_dir} defines"
               for t in sorted(listed_cases - cases_in_sources)]
    errors += [f"the test case {t!r} in {tests_dir} is in no check of CHECKS"
               for t in sorted(cases_in_sources - listed_cases)]
    files_in_sources = {f.name for f in tests_dir.glob("test_host_*.py")}
    listed_files = {f for c in CHECKS.values() for f in c.pytest_files}
    errors += [f"CHECKS lists {f}, which is not in {tests_dir}" for f in sorted(listed_files - files_in_sources)]
    errors += [f"{f} in {tests_dir} is in no check of CHECKS" for f in sorted(files_in_sources - listed_files)]
    return errors


def fmt(v: float) -> str:
    if isinstance(v, bool):
        return str(v)
    if float(v).is_integer() and abs(v) < 1e15:
        return f"{int(v):,}".replace(",", " ")
    return f"{v:.4g}"


def cell(text: str) -> str:
    """A table cell: a literal | would end the cell."""
    return str(text).replace("|", "\\|")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("figures", type=Path)
    ap.add_argument("--out", type=Path, default=Path("reliability-report.md"))
    ap.add_argument("--timing", nargs="*", default=[])
    ap.add_argument("--logs", type=Path)
    a = ap.parse_args()
    rows = [json.loads(line) for line in a.figures.read_text().splitlines() if line.strip()]
    if not rows:
        print(f"reliability_report: {a.figures} holds no figures (did the checks run?)", file=sys.stderr)
        return 1
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        commit = "?"
    errors = table_errors(rows)
    variants = sorted({r["variant"] for r in rows})
    failed = [r for r in rows if not r["pass"]]
    lines = [
        "# syncgraph reliability report",
        "",
        f"Generated by `tools/reliability.sh` on {dt.datetime.now().isoformat(timespec='seconds')} at commit `{commit}`; "
        f"variant: {', '.join(variants)}. Every value below was measured by that run "
        "(tests/reliability, tests/fuzz); nothing is typed in.",
        "",
        f"**{len(rows) - len(failed)} of {len(rows)} figures meet their criterion.**"
        + (" Failing: " + "; ".join(f"check {check_of(r.get('test', ''))}: {r['what']}" for r in failed)
           if failed else ""),
        "",
    ]
    if errors:
        lines += ["## The table of checks does not match the tests", ""] + [f"- {cell(e)}" for e in errors] + [""]
    if a.timing:
        lines += ["Wall time per stage (s): " + ", ".join(a.timing), ""]
    unmeasured = []
    for number, c in CHECKS.items():
        sources = [t for t in c.test_cases + c.steps if any(r.get("test") == t for r in rows)]
        unmeasured += [(number, t) for t in c.test_cases + c.steps if t not in sources]
        if not sources:
            continue
        lines += [f"## Check {number}: {c.title}", ""]
        if c.pytest_files:
            tested = ", ".join(f"`tests/reliability/{f}`" for f in c.pytest_files)
            lines += [f"Also tested, without figures, by {tested}.", ""]
        for t in sources:
            lines += [f"Measured by *{cell(t)}*:", "",
                      "| measured | value | unit | criterion | pass | trials / samples |", "|---|---|---|---|---|---|"]
            for r in (x for x in rows if x.get("test") == t):
                lines.append(f"| {cell(r['what'])} | {fmt(r['value'])} | {cell(r['unit'])} | {cell(r['criterion'])} | "
                             f"{'yes' if r['pass'] else '**NO**'} | {fmt(r['trials'])} |")
            lines.append("")
    if unmeasured:
        lines += ["## Not measured in this run", ""]
        lines += [f"- check {n} ({CHECKS[n].title}): *{cell(t)}*" for n, t in unmeasured]
        lines += ["", "(See SECURITY.md and the test files.)", ""]
    if a.logs:
        lines += [f"Logs of the run: `{a.logs}`.", ""]
    a.out.write_text("\n".join(lines))
    for e in errors:
        print(f"reliability_report: {e}", file=sys.stderr)
    return 1 if failed or errors else 0


if __name__ == "__main__":
    sys.exit(main())
