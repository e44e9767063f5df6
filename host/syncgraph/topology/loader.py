"""Load topology TOML files: the canonical form plus shorthands that expand into it.

File format (every key optional unless marked)::

    modules = 9                 # required: modules in the collective
    tick_ms = 75                # control tick applied with the table
    base = 1000                 # default base comparator for nodes not in [nodes]

    [nodes]                     # canonical: base comparator per node, L0..R{N-1}
    L0 = 1000

    [frequencies]               # instead of [nodes]: natural frequencies -> bases
    mean_hz = 2.0
    std_hz = 0.2
    seed = 1
    calibration = "calib.json"  # host calibration file (relative to this file);
                                # the default curve of topology.calibration otherwise

    [[edges]]                   # canonical: directed edge, weight * sin(theta_src - theta_dst)
    src = "L1"                  #            is added to dst's comparator
    dst = "L0"
    weight = 16.7

    [[complete]]                # all-to-all subgraph, weight k/N (eq. 2)
    k = 150
    side = "both"               # left | right | both
    members = [0, 1, 2]         # modules taking part (default all)

    [[regular]]                 # random connected d-regular subgraphs, weight k/N
    d = 3
    k = 150
    seed = 1
    side = "both"

    [[inter]]                   # signed undirected links L<a> <-> R<b>, weight sign*g/N (eq. 3)
    g = 60
    links = [["L0", "R0"], ["L4", "R4"]]
    sign = -1                   # or signs = [1, -1]

    [[n_positive]]              # Fig. 2B: `total` links L<m> <-> R<m>, first `positive` positive
    total = 6
    positive = 2
    g = 60
    members = [0, 1, 3, 4, 6, 7]  # default: spread evenly

    [leader_follower]           # the paper's leader-follower structure
    g = 100
    leader = 0
    leader_sign = -1

Every error is a :class:`TopologyError` naming the file, line, TOML path and
the problem. Nothing here talks to a device.
"""

from __future__ import annotations

import math
import re
import stat
from pathlib import Path
from typing import Any, Callable

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, before it joined the standard library
    import tomli as tomllib  # type: ignore[no-redef]

from syncgraph.errors import CalibrationError, TopologyError
from syncgraph.proto.generated import MAX_EDGES, MAX_MODULES
from syncgraph.topology import families
from syncgraph.topology.calibration import Calibration, load_calibration, natural_frequencies
from syncgraph.topology.locate import Locator
from syncgraph.topology.prescan import prescan
from syncgraph.topology.model import Edge, Topology, finite_float, node_index, node_name

MAX_FILE_BYTES = 1 << 20
"""Largest topology file accepted (1 MiB): far above 8192 edges, small enough to refuse junk."""

MAX_FREQ_HZ = 1000.0
"""Largest natural frequency a [frequencies] table may ask for."""

_TOP_KEYS = {"modules", "tick_ms", "base", "nodes", "frequencies", "edges", "complete", "regular",
             "inter", "n_positive", "leader_follower"}


class _Ctx:
    """Carries the file name and locator so every error names file, line and path."""

    def __init__(self, source: str, text: str) -> None:
        self.source = source
        self.loc = Locator(text)

    def error(self, path: str, problem: str) -> TopologyError:
        return TopologyError(problem, source=self.source, path=path, line=self.loc.line(path))


def load_topology(path: str | Path) -> Topology:
    """Read, validate and expand a topology file into its canonical :class:`Topology`.

    Raises:
        TopologyError: the file cannot be read, is not a regular file, is larger
            than :data:`MAX_FILE_BYTES`, or is invalid (file, line, path and field named).
    """
    p = Path(path)
    return loads_topology(read_limited(p, MAX_FILE_BYTES, TopologyError), source=str(p), base_dir=p.parent)


def read_limited(p: Path, limit: int, error: type[Exception]) -> bytes:
    """The bytes of regular file ``p``, refusing files above ``limit`` bytes.

    Never reads more than ``limit + 1`` bytes, so a device node or a file that
    grows while being read (``/dev/zero``) cannot exhaust memory, and never opens
    a FIFO (which would block). ``error`` is raised with a message and, when it
    is a TopologyError, ``source`` set to the file name.
    """
    def fail(problem: str) -> Exception:
        return error(problem, source=str(p)) if error is TopologyError else error(f"{p}: {problem}")

    try:
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):
            raise fail("not a regular file")
        if st.st_size > limit:
            raise fail(f"file is larger than {limit} bytes ({st.st_size}); refusing to read it")
        with open(p, "rb") as f:
            raw = f.read(limit + 1)
    except OSError as e:
        raise fail(f"cannot read file: {e.strerror or e}") from None
    except ValueError as e:  # e.g. an embedded NUL in the name
        raise fail(f"cannot read file: {e}") from None
    if len(raw) > limit:
        raise fail(f"file is larger than {limit} bytes; refusing to read it")
    return raw


def loads_topology(data: bytes | str, source: str = "<topology>", base_dir: Path | None = None) -> Topology:
    """Validate and expand topology TOML given as bytes or text."""
    if isinstance(data, bytes):
        if len(data) > MAX_FILE_BYTES:
            raise TopologyError(f"file is larger than {MAX_FILE_BYTES} bytes; refusing to read it", source=source)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            line = data[: e.start].count(b"\n") + 1
            raise TopologyError(f"not UTF-8 text (byte {e.start})", source=source, line=line) from None
    else:
        text = data
    # A UTF-8 byte order mark is not TOML but editors on some systems write one: accepted, not counted.
    text = text.removeprefix("\ufeff")
    prescan(text, source)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise TopologyError(f"not valid TOML: {e}", source=source, line=_toml_line(str(e))) from None
    except RecursionError:
        raise TopologyError("not valid TOML: arrays or tables nested too deeply", source=source) from None
    except ValueError as e:  # tomllib lets int() refuse integers of thousands of digits
        why = ("an integer literal of more than 4300 digits" if "integer string conversion" in str(e)
               else _clip(str(e), 120))
        raise TopologyError(f"not valid TOML: {why}", source=source) from None
    return from_dict(doc, source=source, text=text, base_dir=base_dir)


def _toml_line(msg: str) -> int | None:
    """The line tomllib names in its message ("... (at line 3, column 7)")."""
    m = re.search(r"at line (\d+)", msg)
    return int(m.group(1)) if m else None


def from_dict(doc: dict[str, Any], source: str = "<topology>", text: str = "",
              base_dir: Path | None = None) -> Topology:
    """Validate and expand an already parsed topology document."""
    ctx = _Ctx(source, text)
    if not isinstance(doc, dict):
        raise ctx.error("", f"a topology must be a table, got {_tname(doc)}")
    for key in doc:
        if key not in _TOP_KEYS:
            raise ctx.error(_clip(key, 40), f"unknown field (known: {', '.join(sorted(_TOP_KEYS))})")
    if "modules" not in doc:
        raise ctx.error("modules", "missing field 'modules'")
    modules = _int(ctx, doc, "modules", "modules")
    # Checked before anything is sized by it: `modules = 1e18` must not allocate.
    if not 1 <= modules <= MAX_MODULES:
        raise ctx.error("modules", f"capacity exceeded: {_short(modules)} modules, the device holds 1..{MAX_MODULES}")
    tick_ms = None
    if "tick_ms" in doc:
        tick_ms = _number(ctx, doc["tick_ms"], "tick_ms")
    bases = _bases(ctx, doc, modules, base_dir)
    edges = _edges(ctx, doc, modules)
    try:
        return Topology(modules, tuple(bases), tuple(edges), tick_ms, source)
    except TopologyError as e:
        # Capacity, tick range or comparator range: re-raise with the line when we can find it.
        raise TopologyError(e.problem, source=source, path=e.path, line=ctx.loc.line(e.path)) from None


# ------------------------------------------------------------------ scalars
def _clip(text: str, limit: int) -> str:
    """``text`` cut to ``limit`` characters, so a hostile value cannot flood a one-line message."""
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _short(v: Any, limit: int = 60) -> str:
    """``repr(v)``, clipped (see :func:`_clip`)."""
    try:
        r = repr(v)
    except ValueError:  # an int too large for repr (over 4300 digits)
        r = f"<integer of about {v.bit_length() * 0.30103:.0f} digits>"
    return _clip(r, limit)


_INT_LIMIT = 10**19
"""Integers this large or larger are refused at once: no field needs one, and every later
message (capacities, ranges, family parameters) can then print the value in full."""


def _digits(v: int) -> str:
    """How a huge integer is named in a message: by its size, not its 300 digits."""
    try:
        return f"an integer of {len(str(abs(v)))} digits"
    except ValueError:  # beyond Python's 4300-digit conversion limit (tomllib refuses those anyway)
        return f"an integer of about {round(v.bit_length() * 0.30103)} digits"


def _int(ctx: _Ctx, table: dict, key: str, path: str) -> int:
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int):
        raise ctx.error(path, f"must be an integer, got {_tname(v)} {_short(v)}")
    if abs(v) >= _INT_LIMIT:
        raise ctx.error(path, f"out of range: {_digits(v)}")
    return v


def _number(ctx: _Ctx, v: Any, path: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ctx.error(path, f"must be a number, got {_tname(v)} {_short(v)}")
    f = finite_float(v)
    if f is None:
        raise ctx.error(path, f"non-finite number {_short(v)}")
    return f


def _tname(v: Any) -> str:
    return {str: "string", bool: "boolean", int: "integer", float: "float", list: "array",
            dict: "table"}.get(type(v), type(v).__name__)


def _table(ctx: _Ctx, v: Any, path: str) -> dict:
    if not isinstance(v, dict):
        raise ctx.error(path, f"must be a table, got {_tname(v)}")
    return v


def _tables(ctx: _Ctx, doc: dict, key: str) -> list[dict]:
    v = doc.get(key, [])
    if isinstance(v, dict):
        v = [v]
    if not isinstance(v, list):
        raise ctx.error(key, f"must be an array of tables ([[{key}]]), got {_tname(v)}")
    return [_table(ctx, t, f"{key}[{i}]") for i, t in enumerate(v)]


def _fields(ctx: _Ctx, t: dict, path: str, required: set[str], optional: set[str]) -> None:
    for k in t:
        if k not in required | optional:
            raise ctx.error(f"{path}.{k}", f"unknown field (known: {', '.join(sorted(required | optional))})")
    for k in sorted(required):
        if k not in t:
            raise ctx.error(path, f"missing field '{k}'")


def _node(ctx: _Ctx, v: Any, modules: int, path: str) -> int:
    if not isinstance(v, str):
        raise ctx.error(path, f"node must be a string such as \"L0\", got {_tname(v)} {_short(v)}")
    try:
        return node_index(v, modules)
    except ValueError as e:
        raise ctx.error(path, str(e)) from None


# ------------------------------------------------------------------ bases
def _bases(ctx: _Ctx, doc: dict, modules: int, base_dir: Path | None) -> list[int]:
    nodes = 2 * modules
    has_nodes, has_freq = "nodes" in doc, "frequencies" in doc
    if has_nodes and has_freq:
        raise ctx.error("frequencies", "give either [nodes] or [frequencies], not both")
    bases: list[int | None] = [None] * nodes
    if "base" in doc:
        b = _int(ctx, doc, "base", "base")
        bases = [b] * nodes
    if has_freq:
        bases = _from_frequencies(ctx, _table(ctx, doc["frequencies"], "frequencies"), nodes, base_dir)
    if has_nodes:
        table = _table(ctx, doc["nodes"], "nodes")
        for name, v in table.items():
            path = f"nodes.{_clip(name, 40)}"
            i = _node(ctx, name, modules, path)
            if isinstance(v, bool) or not isinstance(v, int):
                raise ctx.error(path, f"comparator must be an integer, got {_tname(v)} {_short(v)}")
            if abs(v) >= _INT_LIMIT:
                raise ctx.error(path, f"comparator out of range: {_digits(v)}")
            bases[i] = v
    missing = [node_name(i) for i, b in enumerate(bases) if b is None]
    if missing:
        if not has_nodes:
            raise ctx.error("nodes", "missing field 'nodes' (or [frequencies], or a default 'base')")
        raise ctx.error("nodes", f"missing base comparator for {', '.join(missing[:8])}"
                                 f"{' ...' if len(missing) > 8 else ''} (or give a default 'base')")
    return [int(b) for b in bases]  # type: ignore[arg-type]


def _from_frequencies(ctx: _Ctx, t: dict, nodes: int, base_dir: Path | None) -> list[int | None]:
    _fields(ctx, t, "frequencies", {"mean_hz", "std_hz", "seed"}, {"calibration"})
    mean = _number(ctx, t["mean_hz"], "frequencies.mean_hz")
    std = _number(ctx, t["std_hz"], "frequencies.std_hz")
    # Legs turn a few times a second; the bound keeps 1e308 Hz out of the calibration's messages.
    if not 0 < mean <= MAX_FREQ_HZ:
        raise ctx.error("frequencies.mean_hz", f"must be in (0, {MAX_FREQ_HZ:g}] Hz, got {mean!r}")
    if not 0 <= std <= MAX_FREQ_HZ:
        raise ctx.error("frequencies.std_hz", f"must be in [0, {MAX_FREQ_HZ:g}] Hz, got {std!r}")
    seed = _int(ctx, t, "seed", "frequencies.seed")
    if seed < 0:
        raise ctx.error("frequencies.seed", f"must be >= 0, got {_short(seed)}")
    calib = Calibration({})
    if "calibration" in t:
        c = t["calibration"]
        if not isinstance(c, str):
            raise ctx.error("frequencies.calibration", f"must be a file name, got {_tname(c)}")
        cp = Path(c) if base_dir is None or Path(c).is_absolute() else base_dir / c
        try:
            calib = load_calibration(cp)
        except CalibrationError as e:
            raise ctx.error("frequencies.calibration", str(e)) from None
    out: list[int | None] = []
    for i, f in enumerate(natural_frequencies(nodes, mean, std, seed)):
        try:
            out.append(calib.curve(node_name(i)).comparator_for(float(f)))
        except CalibrationError as e:
            raise ctx.error("frequencies", f"node {node_name(i)}: {e}") from None
    return out


# ------------------------------------------------------------------ edges
def _edges(ctx: _Ctx, doc: dict, modules: int) -> list[Edge]:
    """Explicit edges then every shorthand, each edge tagged with where it came from."""
    tagged: list[tuple[Edge, str]] = []
    for i, t in enumerate(_tables(ctx, doc, "edges")):
        path = f"edges[{i}]"
        _fields(ctx, t, path, {"src", "dst", "weight"}, set())
        src = _node(ctx, t["src"], modules, f"{path}.src")
        dst = _node(ctx, t["dst"], modules, f"{path}.dst")
        w = t["weight"]
        if isinstance(w, bool) or not isinstance(w, (int, float)):
            raise ctx.error(f"{path}.weight", f"must be a number, got {_tname(w)} {_short(w)}")
        wf = finite_float(w)
        if wf is None:
            raise ctx.error(f"{path}.weight", f"non-finite weight {_short(w)}")
        if src == dst:
            raise ctx.error(path, f"self-loop {t['src']} -> {t['dst']}")
        tagged.append((Edge(src, dst, wf), path))
    _capacity(ctx, len(tagged), "edges")
    for key, expand in _SHORTHANDS.items():
        for i, t in enumerate(_tables(ctx, doc, key)):
            path = key if isinstance(doc.get(key), dict) else f"{key}[{i}]"
            try:
                tagged += [(e, path) for e in expand(ctx, t, path, modules)]
            except TopologyError as e:
                if e.source != "<topology>":
                    raise
                raise ctx.error(path, e.problem) from None
            # Checked after every shorthand: thousands of [[complete]] entries must fail fast, not fill memory.
            _capacity(ctx, len(tagged), path)
    if len(tagged) > MAX_EDGES:
        raise ctx.error("edges", f"capacity exceeded: {len(tagged)} edges after expansion, "
                                 f"the device holds {MAX_EDGES}")
    seen: dict[tuple[int, int], str] = {}
    for e, path in tagged:
        key2 = (e.src, e.dst)
        if key2 in seen:
            raise ctx.error(path, f"duplicate edge {node_name(e.src)} -> {node_name(e.dst)} "
                                  f"(first from {seen[key2]})")
        seen[key2] = path
    return [e for e, _ in tagged]


def _capacity(ctx: _Ctx, count: int, path: str) -> None:
    if count > MAX_EDGES:
        raise ctx.error(path, f"capacity exceeded: {count} edges after expansion, the device holds {MAX_EDGES}")


def _side(ctx: _Ctx, t: dict, path: str) -> str:
    s = t.get("side", "both")
    if not isinstance(s, str) or s not in ("left", "right", "both"):
        raise ctx.error(f"{path}.side", f"must be \"left\", \"right\" or \"both\", got {_short(s)}")
    return s


def _members(ctx: _Ctx, t: dict, path: str, modules: int) -> list[int] | None:
    if "members" not in t:
        return None
    v = t["members"]
    if not isinstance(v, list) or not all(isinstance(m, int) and not isinstance(m, bool) for m in v):
        raise ctx.error(f"{path}.members", "must be an array of module indices")
    for m in v:
        if not 0 <= m < modules:
            shown = m if abs(m) < _INT_LIMIT else f"({_digits(m)})"
            raise ctx.error(f"{path}.members", f"unknown module {shown} (modules are 0..{modules - 1})")
    if len(set(v)) != len(v):
        raise ctx.error(f"{path}.members", "a module is listed twice")
    return list(v)


def _x_complete(ctx: _Ctx, t: dict, path: str, modules: int) -> list[Edge]:
    _fields(ctx, t, path, {"k"}, {"side", "members"})
    return families.complete(modules, _number(ctx, t["k"], f"{path}.k"), _side(ctx, t, path),  # type: ignore[arg-type]
                             _members(ctx, t, path, modules))


def _x_regular(ctx: _Ctx, t: dict, path: str, modules: int) -> list[Edge]:
    _fields(ctx, t, path, {"d", "k", "seed"}, {"side"})
    return families.regular(modules, _int(ctx, t, "d", f"{path}.d"), _number(ctx, t["k"], f"{path}.k"),
                            _int(ctx, t, "seed", f"{path}.seed"), _side(ctx, t, path))  # type: ignore[arg-type]


def _x_inter(ctx: _Ctx, t: dict, path: str, modules: int) -> list[Edge]:
    _fields(ctx, t, path, {"g", "links"}, {"sign", "signs"})
    links = t["links"]
    if not isinstance(links, list):
        raise ctx.error(f"{path}.links", "must be an array of [\"L<a>\", \"R<b>\"] pairs")
    pairs = []
    for i, pair in enumerate(links):
        lp = f"{path}.links[{i}]"
        if not isinstance(pair, list) or len(pair) != 2:
            raise ctx.error(lp, "must be a pair [\"L<a>\", \"R<b>\"]")
        a, b = _node(ctx, pair[0], modules, lp), _node(ctx, pair[1], modules, lp)
        if a % 2 == b % 2:
            raise ctx.error(lp, f"inter link {pair[0]} - {pair[1]} must join a left and a right node")
        if a % 2:
            a, b = b, a
        pairs.append((a // 2, b // 2))
    if "sign" in t and "signs" in t:
        raise ctx.error(path, "give 'sign' or 'signs', not both")
    key = "signs" if "signs" in t else "sign"
    signs: Any = t.get(key, 1)
    if not (_is_sign(signs) or (key == "signs" and isinstance(signs, list) and all(map(_is_sign, signs)))):
        want = "an array of 1 and -1" if key == "signs" else "1 or -1"
        raise ctx.error(f"{path}.{key}", f"must be {want}, got {_tname(signs)} {_short(signs)}")
    return families.inter_links(modules, pairs, _number(ctx, t["g"], f"{path}.g"), signs)


def _is_sign(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, int) and v in (1, -1)


def _x_n_positive(ctx: _Ctx, t: dict, path: str, modules: int) -> list[Edge]:
    _fields(ctx, t, path, {"total", "positive", "g"}, {"members"})
    return families.n_positive(modules, _int(ctx, t, "total", f"{path}.total"),
                               _int(ctx, t, "positive", f"{path}.positive"),
                               _number(ctx, t["g"], f"{path}.g"), _members(ctx, t, path, modules))


def _x_leader_follower(ctx: _Ctx, t: dict, path: str, modules: int) -> list[Edge]:
    _fields(ctx, t, path, {"g"}, {"leader", "leader_sign"})
    leader = _int(ctx, t, "leader", f"{path}.leader") if "leader" in t else 0
    sign = _int(ctx, t, "leader_sign", f"{path}.leader_sign") if "leader_sign" in t else -1
    if sign not in (1, -1):
        raise ctx.error(f"{path}.leader_sign", f"must be 1 or -1, got {sign}")
    return families.leader_follower(modules, _number(ctx, t["g"], f"{path}.g"), leader, sign)


_SHORTHANDS: dict[str, Callable[[_Ctx, dict, str, int], list[Edge]]] = {
    "complete": _x_complete,
    "regular": _x_regular,
    "inter": _x_inter,
    "n_positive": _x_n_positive,
    "leader_follower": _x_leader_follower,
}
