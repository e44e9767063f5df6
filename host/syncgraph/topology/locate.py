"""Find the line of a TOML path in the source text, for error messages.

tomllib gives no positions, so this scans the text for table headers and keys.
It understands the shapes topology files use (``[table]``, ``[[array]]`` and
``key = value`` lines) and returns None for anything else (inline tables).
"""

from __future__ import annotations

import re

_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-\"]+)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^\s*\"?([A-Za-z0-9_\-]+)\"?\s*=")
_PATH = re.compile(r"^([A-Za-z0-9_\-]+)(?:\[(\d+)\])?(?:\.([A-Za-z0-9_\-]+))?")


class Locator:
    """Maps TOML paths such as ``edges[3].weight`` or ``nodes.L2`` to 1-based lines."""

    def __init__(self, text: str) -> None:
        # (table name, index within an array of tables or -1, first line, key -> line)
        self._tables: list[tuple[str, int, int, dict[str, int]]] = [("", -1, 0, {})]
        counts: dict[str, int] = {}
        for no, line in enumerate(text.splitlines(), start=1):
            h = _HEADER.match(line)
            if h:
                name = h.group(2).strip('"')
                if h.group(1) == "[[":
                    idx = counts.get(name, 0)
                    counts[name] = idx + 1
                else:
                    idx = -1
                self._tables.append((name, idx, no, {}))
                continue
            k = _KEY.match(line)
            if k:
                self._tables[-1][3].setdefault(k.group(1), no)

    def line(self, path: str | None) -> int | None:
        """Line of ``path``, or of its table when the key is not written out, else None."""
        if not path:
            return None
        m = _PATH.match(path)
        if m is None:
            return None
        head, idx, key = m.group(1), m.group(2), m.group(3)
        # Top-level key?
        if idx is None and key is None:
            top = self._tables[0][3]
            if head in top:
                return top[head]
            for name, _, no, _ in self._tables:
                if name == head:
                    return no
            return None
        want = -1 if idx is None else int(idx)
        for name, i, no, keys in self._tables:
            if name == head and i == want:
                return keys.get(key, no) if key else no
        return None
