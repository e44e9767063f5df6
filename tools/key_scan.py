"""Looks for network keys in every file a test run wrote; prints one JSON line and exits 1 on a hit.

    key_scan.py ROOT... [--keys-from DIR...] [--figures FIGURES.jsonl] [--variant small|full]

The keys looked for are every key the tests use, gathered rather than listed by
hand so a new test key is not forgotten: 16-byte keys written in the test
sources (``bytes(range(A, A + 16))``, a C++ loop ``key[i] = ... (A + i)``, a
32-hex-digit string next to the word key), the keys of the protocol vectors, and
the key of every network file (JSON with a ``network_id`` and a 32-hex-digit
``key``) found under the roots; the network files themselves, where the key
belongs, are not searched. Each file is searched as bytes (the raw key or
either 8-byte half: an sglog or a core dump) and as text (either half in hex of
any case, with or without separators, ``\\x`` or ``0x`` prefixes, or as Python
prints bytes; the whole key as a decimal byte list, unless its bytes count up
by one as a list of indices would; the key in base64 at each of the three
alignments).
"""

from __future__ import annotations

import argparse
import base64
import json
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
KEY_BYTES = 16
_HEX32 = re.compile(r"(?<![0-9A-Fa-f])[0-9A-Fa-f]{32}(?![0-9A-Fa-f])")
_PY_RANGE = re.compile(r"bytes\(range\((0x[0-9A-Fa-f]+|\d+),\s*(0x[0-9A-Fa-f]+|\d+)\)\)")
_CPP_LOOP = re.compile(r"key\s*\[\s*i\s*\]\s*=\s*(?:static_cast<\s*u?int8_t\s*>)?\(?\s*(?:(0x[0-9A-Fa-f]+|\d+)\s*\+\s*)?i\b")
_MAX_FILE = 256 << 20


def keys_in_sources(paths: list[Path]) -> set[bytes]:
    """16-byte keys written literally in test sources and vector files."""
    keys: set[bytes] = set()
    for p in paths:
        try:
            text = p.read_text(errors="replace")
        except OSError:
            continue
        for a, b in _PY_RANGE.findall(text):
            lo, hi = int(a, 0), int(b, 0)
            if hi - lo == KEY_BYTES and 0 <= lo and hi <= 256:
                keys.add(bytes(range(lo, hi)))
        for a in _CPP_LOOP.findall(text):
            lo = int(a, 0) if a else 0
            if lo + KEY_BYTES <= 256:
                keys.add(bytes(range(lo, lo + KEY_BYTES)))
        for m in _HEX32.finditer(text):
            if "key" in text[max(0, m.start() - 40):m.start()].lower():
                keys.add(bytes.fromhex(m.group(0)))
    return keys


def network_file_key(f: Path) -> bytes | None:
    """The key of ``f`` if it is shaped like a network file (JSON with a network id and a 32-hex-digit key)."""
    try:
        if f.suffix != ".json" or f.stat().st_size > 1 << 16:
            return None
        d = json.loads(f.read_text())
    except (OSError, ValueError):
        return None
    k = d.get("key") if isinstance(d, dict) and "network_id" in d else None
    return bytes.fromhex(k) if isinstance(k, str) and _HEX32.fullmatch(k) else None


def keys_in_network_files(roots: list[Path]) -> set[bytes]:
    """The key of every network file under ``roots``."""
    return {k for f in _files(roots) if (k := network_file_key(f)) is not None}


def patterns(key: bytes) -> tuple[list[bytes], list[re.Pattern[str]]]:
    """Raw byte strings and text patterns that would betray ``key``."""
    raw = [key, key[:8], key[8:]]
    text: list[re.Pattern[str]] = []
    sep = r"[\s:,\-]*(?:\\x|0x)?"
    for half in (key[:8], key[8:]):
        h = half.hex()
        text.append(re.compile(r"(?:\\x|0x)?" + sep.join(re.escape(h[i:i + 2]) for i in range(0, 16, 2)), re.I))
        text.append(re.compile(re.escape(repr(half)[2:-1])))  # a printed Python bytes object
    if any(b - a != 1 for a, b in zip(key, key[1:])):  # 0, 1, 2, ... 15 is just as likely a list of indices
        text.append(re.compile(r",\s*".join(str(b) for b in key)))
    for pad in range(3):  # base64 inside longer data: the stable middle at each alignment
        enc = base64.b64encode(bytes(pad) + key).decode()
        middle = enc[4 if pad else 0:-4]
        text.append(re.compile(re.escape(middle)))
    return raw, text


def _files(roots: list[Path]):  # noqa: ANN202  (a generator of files)
    for r in roots:
        if r.is_file():
            yield r
        elif r.is_dir():
            yield from (f for f in sorted(r.rglob("*")) if f.is_file() and not f.is_symlink())


def scan(roots: list[Path], keys: set[bytes]) -> dict:
    """Every hit of every key in every file under ``roots`` except network files (the key's home)."""
    compiled = [patterns(k) for k in sorted(keys)]
    hits: list[dict] = []
    files = scanned = skipped = 0
    for f in _files(roots):
        if network_file_key(f) is not None:
            skipped += 1
            continue
        try:
            data = f.read_bytes()[:_MAX_FILE]
        except OSError:
            continue
        files += 1
        scanned += len(data)
        text = data.decode("latin-1")
        for i, (raw, pats) in enumerate(compiled):
            n = sum(data.count(r) for r in raw) + sum(len(p.findall(text)) for p in pats)
            if n:
                hits.append({"file": str(f), "key": i, "matches": n})
    return {"keys": len(compiled), "files": files, "network_files_skipped": skipped, "bytes": scanned, "hits": hits,
            "matches": sum(h["matches"] for h in hits)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("roots", nargs="+", type=Path, help="files and folders the run wrote")
    ap.add_argument("--keys-from", nargs="*", type=Path, default=[],
                    help="more folders whose network files' keys are looked for (not searched themselves)")
    ap.add_argument("--figures", type=Path, help="append the figure line here")
    ap.add_argument("--variant", default="small")
    a = ap.parse_args(argv)
    sources = [p for d in ("tests", "protocol/vectors") for p in (REPO / d).rglob("*")
               if p.suffix in (".py", ".cpp", ".hpp", ".json") and p.is_file()]
    keys = keys_in_sources(sources) | keys_in_network_files(a.roots + a.keys_from)
    r = scan(a.roots, keys)
    print(json.dumps({k: v for k, v in r.items() if k != "hits"} | {"hits": r["hits"][:20]}))
    if a.figures:
        with open(a.figures, "a") as out:
            out.write(json.dumps({"test": "tools/key_scan.py",
                                  "what": f"key bytes of {r['keys']} test keys (raw, hex, byte list, "
                                          f"base64) in the {r['files']} files the run wrote "
                                          f"({r['network_files_skipped']} network files, the key's home, not searched)",
                                  "value": r["matches"], "unit": "matches", "criterion": "0",
                                  "pass": r["matches"] == 0, "trials": r["bytes"], "variant": a.variant}) + "\n")
    return 1 if r["matches"] else 0


if __name__ == "__main__":
    sys.exit(main())
