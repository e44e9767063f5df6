#!/usr/bin/env python3
"""Regenerate everything that derives from protocol/schema.toml.

    .venv/bin/python protocol/gen/generate.py            # write outputs
    .venv/bin/python protocol/gen/generate.py --check    # exit 1 naming stale outputs

Outputs: the C++ codec (firmware/core/include/sg/proto, firmware/core/src/proto),
the Python codec (host/syncgraph/proto/generated.py and status.py), the message tables in
protocol/SPEC.md and the test vectors in protocol/vectors/. Vectors are made
by the *Python* codec on disk, after it has been (re)written, so a C++ test
that reads them compares the two codecs.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import emit_cpp  # noqa: E402
import emit_cpp_tests  # noqa: E402
import emit_py  # noqa: E402
import emit_spec  # noqa: E402
from schema_model import SchemaError, load  # noqa: E402

ROOT = HERE.parent.parent


def codec_outputs(schema, root: Path) -> dict[str, str]:
    out: dict[str, str] = {}
    out.update(emit_cpp.emit(schema))
    out.update(emit_py.emit(schema))
    out.update(emit_cpp_tests.emit(schema))
    spec_path = root / "protocol" / "SPEC.md"
    if spec_path.exists():
        out["protocol/SPEC.md"] = emit_spec.splice(spec_path.read_text(encoding="utf-8"), schema)
    return out


def vector_outputs(root: Path) -> dict[str, str]:
    import write_vectors

    return write_vectors.emit(root)


def _stale(root: Path, outputs: dict[str, str]) -> list[str]:
    stale = []
    for rel, text in outputs.items():
        p = root / rel
        if not p.exists() or p.read_text(encoding="utf-8") != text:
            stale.append(rel)
    return stale


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 if any output is stale")
    ap.add_argument("--schema", type=Path, default=ROOT / "protocol" / "schema.toml")
    ap.add_argument("--root", type=Path, default=ROOT, help="repository whose outputs are written or checked")
    ap.add_argument("--no-vectors", action="store_true", help="skip the test vectors")
    args = ap.parse_args(argv)
    root = args.root.resolve()
    try:
        schema = load(args.schema)
    except SchemaError as exc:
        print(f"schema error: {exc}", file=sys.stderr)
        return 2

    outputs = codec_outputs(schema, root)
    if args.check:
        stale = _stale(root, outputs)
        if not stale and not args.no_vectors:
            stale += _stale(root, vector_outputs(root))
        if stale:
            print("stale generated files (run `make generate`):", file=sys.stderr)
            for rel in stale:
                print(f"  {rel}", file=sys.stderr)
            return 1
        print(f"generated files up to date (fingerprint 0x{schema.fingerprint:08X})")
        return 0

    for rel, text in outputs.items():
        _write(root / rel, text)
    if not args.no_vectors:
        for rel, text in vector_outputs(root).items():
            _write(root / rel, text)
    print(f"generated {len(outputs)} codec files (fingerprint 0x{schema.fingerprint:08X})")
    return 0


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    sys.exit(main())
