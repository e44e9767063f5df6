"""Compare two `make bench` outputs figure by figure.

    make bench > before.json      # in a checkout of the old build
    make bench > after.json       # in the new one
    python3 bench/compare.py before.json after.json [--only rv32_instructions] [--all]

Each file holds the JSON objects the benchmarks printed, one after another.
Every number in them is named by where it sits (the benchmark, then for
lists of entries the fields that tell entries apart: path, size, name, ...),
and the two files are matched by those names. Prints one line per figure
that changed: before, after, after/before. Instruction counts are exact, so
any change there is the code's; wall times and rates move with the machine's
load, so compare them only between runs made back to back.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Iterator

# Fields that name an entry of a list rather than measure it.
LABELS = ("bench", "benchmark", "path", "size", "arith", "name", "function", "modules", "edges", "mode")


def objects(text: str) -> Iterator[dict[str, Any]]:
    """Every top-level JSON object in text, skipping the lines around them
    (`make bench` also prints what make and the build print)."""
    dec = json.JSONDecoder()
    pos = 0
    while pos < len(text):
        if text[pos] == "{":
            try:
                obj, end = dec.raw_decode(text, pos)
            except json.JSONDecodeError:
                pass
            else:
                if isinstance(obj, dict):
                    yield obj
                pos = end
                continue
        nl = text.find("\n", pos)
        pos = len(text) if nl < 0 else nl + 1


def label(d: dict[str, Any]) -> str:
    return ",".join(f"{k}={d[k]}" for k in LABELS if k in d and not isinstance(d[k], (dict, list)))


def figures(node: Any, prefix: str, out: dict[str, float]) -> None:
    """Flatten numbers into out, keyed by their labelled path."""
    if isinstance(node, bool):
        return
    if isinstance(node, (int, float)):
        out[prefix] = float(node)
    elif isinstance(node, dict):
        for k, v in node.items():
            if k not in LABELS:
                figures(v, f"{prefix}.{k}" if prefix else k, out)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            tag = label(v) if isinstance(v, dict) else ""
            figures(v, f"{prefix}[{tag or i}]", out)


def number(v: float) -> str:
    return str(int(v)) if v.is_integer() and abs(v) < 1e15 else f"{v:.6g}"


def load(path: Path) -> dict[str, float]:
    out: dict[str, float] = {}
    for obj in objects(path.read_text()):
        figures(obj, label(obj) or "?", out)
    if not out:
        raise SystemExit(f"compare: {path}: no benchmark JSON in it")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--only", help="keep figures whose name contains this text")
    ap.add_argument("--all", action="store_true", help="list unchanged figures too")
    args = ap.parse_args(argv)
    before, after = load(args.before), load(args.after)
    names = [k for k in before if k in after and (args.only is None or args.only in k)]
    rows = []
    for k in names:
        b, a = before[k], after[k]
        if a == b and not args.all:
            continue
        ratio = f"{a / b:8.3f}" if b != 0 else "       -"
        rows.append(f"{number(b):>14} {number(a):>14} {ratio}  {k}")
    print(f"{'before':>14} {'after':>14} {'ratio':>8}  figure")
    print("\n".join(rows) if rows else "(no figure changed)")
    missing = [k for k in before if k not in after and (args.only is None or args.only in k)]
    if missing:
        print(f"{len(missing)} figure(s) only in {args.before}, e.g. {missing[0]}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
