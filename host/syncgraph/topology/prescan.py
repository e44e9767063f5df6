"""Limits checked on a topology file's text before the TOML parser sees it.

The standard ``tomllib`` takes time quadratic in the number of parts of a dotted
key (``a.a.a...``): 40 KB of one key costs it tens of seconds, far inside the
1 MiB size limit. Every other shape we tried costs it time linear in the number
of keys, array elements and table headers. So one linear pass over the text
bounds both: dotted keys may have at most :data:`MAX_KEY_PARTS` parts, and the
file may hold at most :data:`MAX_ITEMS` keys, separators and brackets together.
With both, any file within the size limit is parsed (or refused) in about a
second or less; a real topology file stays far below either limit.

The pass tells strings and comments from the rest as TOML does, so a dot or an
``=`` inside a string or comment counts for nothing.
"""

from __future__ import annotations

import re

from syncgraph.errors import TopologyError

MAX_KEY_PARTS = 8
"""Most parts of one dotted key or table name; topology files use at most two (``[[edges]]``, ``a.b``)."""

MAX_ITEMS = 1 << 16
"""Most ``=``, ``,``, ``[`` and ``{`` outside strings and comments. A canonical table at the
device's 8192-edge capacity needs about 41 000 (a ``[[edges]]`` header and three keys per edge),
an inline array of edge tables about 50 000."""

# One token: a string of each of the four kinds (possibly unterminated: tomllib will say so),
# a comment, or a run of anything else. The alternatives never overlap, so matching is linear.
_TOKEN = re.compile(r'''
    (?P<text>
        """(?:[^"\\]|\\.|"(?!""))*(?:"""|\Z)
      | \'\'\'(?:[^']|'(?!''))*(?:\'\'\'|\Z)
      | "(?:[^"\\\n]|\\[^\n])*(?:"|(?=\n)|\Z)
      | '[^'\n]*(?:'|(?=\n)|\Z)
      | \#[^\n]*
    )
  | (?P<code>[^"'\#]+)
''', re.VERBOSE | re.DOTALL)

_BREAK = re.compile(r"[=,\[\]{}\n]")
"""Characters that end a key: after one of them, dots start counting from zero."""

_ITEM = re.compile(r"[=,\[{]")


def prescan(text: str, source: str = "<topology>") -> None:
    """Refuse ``text`` if a dotted key has too many parts or the file has too many items.

    Raises:
        TopologyError: naming the file, the line and the limit.
    """
    items = 0
    dots = 0  # dots since the last key-ending character: a quoted key part does not reset them
    for m in _TOKEN.finditer(text):
        code = m.group("code")
        if code is None:
            continue
        items += len(_ITEM.findall(code))
        if items > MAX_ITEMS:
            raise _too_many(text, source, m.start() + _nth_item_offset(code, items - MAX_ITEMS))
        parts = _BREAK.split(code)
        for k, part in enumerate(parts):
            dots = (dots if k == 0 else 0) + part.count(".")
            if dots >= MAX_KEY_PARTS:
                at = m.start() + sum(len(p) + 1 for p in parts[:k])
                raise TopologyError(f"a dotted key with more than {MAX_KEY_PARTS} parts; topology keys have "
                                    "at most 2 (a longer one is refused before parsing: the TOML parser "
                                    "is slow on them)", source=source, line=_line(text, at))


def _too_many(text: str, source: str, at: int) -> TopologyError:
    return TopologyError(f"more than {MAX_ITEMS} keys, array elements and table headers; a topology at the "
                         f"device's capacity needs about 41000", source=source, line=_line(text, at))


def _nth_item_offset(code: str, over: int) -> int:
    """Offset in ``code`` of its item that went over the limit (``over`` = how many items past it)."""
    found = [m.start() for m in _ITEM.finditer(code)]
    return found[len(found) - over] if 0 < over <= len(found) else 0


def _line(text: str, offset: int) -> int:
    return text.count("\n", 0, offset) + 1
