#!/usr/bin/env python3
"""The firmware core as the real ESP-IDF builds it: for every source under
firmware/core/src (any depth), find the command ESP-IDF generated for it in
each image's compile_commands.json, check that the command keeps the core's
floating-point promise (no a*b+c contraction, no fast-math), and compile it.

Used by tools/idf_check.sh on a kept work directory of the ESP-IDF check:

    idf_core_check.py WORK_DIR IMAGE [IMAGE ...]

WORK_DIR holds firmware/ (the copy that was configured) and build-IMAGE/.
Prints one line per source ("ok" or "FAIL" with the reason), then
"CORE <compiled ok> <flags ok> <total>". Exit status 0 only if every source
is registered, keeps the flags and compiles.
"""
from __future__ import annotations

import concurrent.futures
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

# Flags that would let the compiler change the rounding of the law's float
# arithmetic (fast-math implies contraction and reassociation).
FORBIDDEN = ("-ffast-math", "-Ofast", "-funsafe-math-optimizations", "-fassociative-math")


def float_flag_problem(args: list[str]) -> str | None:
    """Why this compile command breaks the host/chip bit-identical promise, or None."""
    contract = None
    for a in args:
        if a.startswith("-ffp-contract="):
            contract = a.split("=", 1)[1]
    if contract != "off":
        return f"-ffp-contract is {contract or 'not set (GCC default: fast in GNU mode)'}, must be off"
    bad = [a for a in args if a in FORBIDDEN]
    if bad:
        return "forbidden float flag " + " ".join(bad)
    return None


def load_entries(work: Path, images: list[str]) -> dict[str, list[tuple[str, dict]]]:
    """Relative core source path -> [(image, compile_commands entry)]."""
    core_src = (work / "firmware" / "core" / "src").resolve()
    found: dict[str, list[tuple[str, dict]]] = {}
    for image in images:
        db = work / f"build-{image}" / "compile_commands.json"
        if not db.exists():
            continue
        for e in json.loads(db.read_text()):
            f = Path(e["file"]).resolve()
            if core_src in f.parents:
                found.setdefault(str(f.relative_to(core_src)), []).append((image, e))
    return found


def compile_one(entry: dict, obj: Path) -> tuple[bool, str]:
    cmd = re.sub(r" -o \S+", " -o " + shlex.quote(str(obj)), entry["command"])
    cmd = re.sub(r" -M[DT]( \S+)?| -MF \S+| -MMD", "", cmd).replace("-fdiagnostics-color=always", "")
    r = subprocess.run(cmd, shell=True, cwd=entry["directory"], capture_output=True, text=True)
    return r.returncode == 0, (r.stdout + r.stderr).strip()


def main() -> int:
    if len(sys.argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    work = Path(sys.argv[1])
    images = sys.argv[2:]
    core_src = work / "firmware" / "core" / "src"
    expected = sorted(str(p.relative_to(core_src)) for p in core_src.rglob("*")
                      if p.suffix in (".cpp", ".cc", ".c"))
    entries = load_entries(work, images)
    objdir = work / "core-objs"
    objdir.mkdir(exist_ok=True)

    def check(rel: str) -> tuple[str, bool, bool, str]:
        hits = entries.get(rel)
        if not hits:
            return rel, False, False, "no ESP-IDF compile command (the sg_core component does not register it)"
        problems = [f"[{image} image] {p}" for image, e in hits
                    if (p := float_flag_problem(shlex.split(e["command"])))]
        image, e = hits[0]
        compiled, out = compile_one(e, objdir / (rel.replace("/", "__") + ".o"))
        head = "; ".join(problems) if problems else f"[{image} image]"
        return rel, compiled, not problems, head + ("" if compiled else "\n" + out)

    compiled = flags_ok = 0
    jobs = int(os.environ.get("SG_JOBS", "2"))
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        for rel, good, flags, msg in pool.map(check, expected):
            compiled += good
            flags_ok += flags
            head, _, rest = msg.partition("\n")
            print(f"{'ok  ' if good and flags else 'FAIL'} firmware/core/src/{rel}  {head}")
            if rest:
                print("\n".join("     " + line for line in rest.splitlines()[:200]))
    print(f"CORE {compiled} {flags_ok} {len(expected)}")
    return 0 if expected and compiled == flags_ok == len(expected) else 1


if __name__ == "__main__":
    sys.exit(main())
