"""Fuzzing the host side: the topology loader under random and mutated input.

Properties, for any bytes or any TOML document:
* loading either returns a valid Topology or raises TopologyError, never anything else;
* the error's message is one non-empty line that starts with the file name;
* nothing is sent anywhere: opening a serial port or a socket during loading fails the test.
"""

from __future__ import annotations

import math
import socket

import pytest
import serial
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from syncgraph.errors import TopologyError
from syncgraph.topology.build import build_family
from syncgraph.topology.loader import loads_topology
from syncgraph.topology.model import Topology

SOURCE = "fuzz.toml"
SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(autouse=True)
def no_io(monkeypatch):  # noqa: ANN201
    """Any attempt to open a port or a socket while loading is recorded and refused."""
    attempts: list[str] = []

    def refuse(*a, **k):  # noqa: ANN002, ANN003, ANN202
        attempts.append(repr(a)[:80])
        raise AssertionError("the topology loader tried to open a link")

    monkeypatch.setattr(serial, "serial_for_url", refuse)
    monkeypatch.setattr(serial, "Serial", refuse)
    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    yield attempts
    assert attempts == []


def check_outcome(data: bytes | str) -> Topology | TopologyError:
    """Load ``data``; a TopologyError is returned (after checking its message), anything else propagates."""
    try:
        t = loads_topology(data, source=SOURCE)
    except TopologyError as e:
        msg = str(e)
        assert msg.startswith(SOURCE) and e.problem, msg
        assert "\n" not in e.problem and len(msg) < 600, msg
        return e
    assert isinstance(t, Topology)
    assert 1 <= t.modules and len(t.bases) == 2 * t.modules
    assert all(math.isfinite(e.weight) for e in t.edges)
    assert len({(e.src, e.dst) for e in t.edges}) == len(t.edges)
    return t


# ---------------------------------------------------------------- documents built from plausible pieces
NODE_NAMES = st.sampled_from(["L0", "R0", "L1", "R1", "L2", "R8", "L63", "R64", "X1", "L01", "l0", "", "L-1",
                              "L" + "9" * 30, "R\u00e9", "L0 "])
SCALARS = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, 2, 9, 64, 65, 2000, 2001, -1, 2**63 - 1]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e308, -0.0, 16.7]),
    st.booleans(),
    st.text(max_size=12),
    NODE_NAMES,
)
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4) |
                      st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)
KEYS = st.sampled_from(["modules", "tick_ms", "base", "nodes", "frequencies", "edges", "complete", "regular",
                        "inter", "n_positive", "leader_follower", "src", "dst", "weight", "k", "g", "d", "seed",
                        "side", "members", "links", "sign", "signs", "total", "positive", "leader",
                        "leader_sign", "mean_hz", "std_hz", "calibration", "other"])
EDGE = st.fixed_dictionaries({}, optional={"src": NODE_NAMES | SCALARS, "dst": NODE_NAMES | SCALARS,
                                           "weight": SCALARS, "extra": SCALARS})
SHORTHAND = st.dictionaries(KEYS, VALUES | NODE_NAMES, max_size=5)
DOCS = st.fixed_dictionaries({}, optional={
    "modules": st.one_of(st.integers(-3, 70), SCALARS),
    "tick_ms": SCALARS,
    "base": SCALARS,
    "nodes": st.dictionaries(NODE_NAMES, SCALARS, max_size=6) | SCALARS,
    "frequencies": st.dictionaries(KEYS, SCALARS, max_size=4),
    "edges": st.lists(EDGE, max_size=6) | SCALARS,
    "complete": st.lists(SHORTHAND, max_size=3),
    "regular": st.lists(SHORTHAND, max_size=2),
    "inter": st.lists(SHORTHAND, max_size=2),
    "n_positive": st.lists(SHORTHAND, max_size=2),
    "leader_follower": SHORTHAND,
    "other": VALUES,
})


def _toml(doc: dict) -> str | None:
    try:
        return tomli_w.dumps(doc)
    except (TypeError, ValueError):  # tomli-w cannot write this document (e.g. a non-table element mix)
        return None


@SETTINGS
@given(DOCS)
def test_random_documents_give_a_topology_or_a_topology_error(doc: dict) -> None:
    text = _toml(doc)
    if text is not None:
        check_outcome(text)


# ---------------------------------------------------------------- valid files, mutated
def _valid_texts() -> list[str]:
    out = [build_family("phase", modules=9, k=300, g=450, total=6, positive=2).to_toml(),
           build_family("complete", modules=3, k=100, tick_ms=20).to_toml(),
           "modules = 2\nbase = 1000\n[[complete]]\nk = 10\n[[inter]]\ng = 5\nlinks = [[\"L0\", \"R1\"]]\nsign = -1\n",
           "modules = 4\n[frequencies]\nmean_hz = 2.0\nstd_hz = 0.1\nseed = 3\n[[regular]]\nd = 2\nk = 50\nseed = 1\n",
           "modules = 3\nbase = 900\n[leader_follower]\ng = 100\nleader = 1\n[[n_positive]]\ntotal = 2\n"
           "positive = 1\ng = 40\nmembers = [0, 2]\n"]
    for t in out:
        assert isinstance(check_outcome(t), Topology), t  # the seeds themselves are valid
    return out


VALID = _valid_texts()
MUTATION = st.tuples(st.sampled_from(["replace", "insert", "delete", "dup_line", "swap_lines", "flip"]),
                     st.integers(0, 10**6), st.binary(min_size=1, max_size=8))


def mutate(text: str, ops: list[tuple[str, int, bytes]]) -> bytes:
    data = bytearray(text.encode())
    for op, pos, b in ops:
        if not data:
            data += b
            continue
        i = pos % len(data)
        if op == "replace":
            data[i:i + len(b)] = b
        elif op == "insert":
            data[i:i] = b
        elif op == "delete":
            del data[i:i + len(b)]
        elif op == "flip":
            data[i] ^= 1 << (b[0] % 8)
        else:
            lines = bytes(data).split(b"\n")
            j, k = pos % len(lines), (pos // 7) % len(lines)
            if op == "dup_line":
                lines.insert(j, lines[k])
            else:
                lines[j], lines[k] = lines[k], lines[j]
            data = bytearray(b"\n".join(lines))
    return bytes(data)


@SETTINGS
@given(st.sampled_from(VALID), st.lists(MUTATION, min_size=1, max_size=6))
def test_mutated_valid_files_give_a_topology_or_a_topology_error(text: str, ops: list) -> None:
    check_outcome(mutate(text, ops))


@SETTINGS
@given(st.binary(max_size=400))
def test_random_bytes_give_a_topology_error(data: bytes) -> None:
    check_outcome(data)


@SETTINGS
@given(st.sampled_from(["edges", "complete", "nodes.L0", "modules", "tick_ms", "frequencies.seed",
                        "inter[0].signs", "n_positive[0].total"]),
       SCALARS)
def test_any_value_at_any_field_is_checked(path: str, value: object) -> None:
    """Set one field of a valid document to an arbitrary value: still a Topology or a TopologyError."""
    doc: dict = {"modules": 2, "base": 1000, "edges": [{"src": "L0", "dst": "L1", "weight": 1.0}],
                 "frequencies": {"mean_hz": 2.0, "std_hz": 0.1, "seed": 1},
                 "inter": [{"g": 1.0, "links": [["L0", "R1"]], "signs": [1]}],
                 "n_positive": [{"total": 1, "positive": 0, "g": 2.0}]}
    del doc["base"]
    head, _, key = path.partition(".")
    name, _, idx = head.partition("[")
    target = doc.setdefault(name, {}) if not idx else doc[name][int(idx[:-1])]
    if key:
        target[key] = value
    else:
        doc[name] = value
    text = _toml(doc)
    if text is not None:
        check_outcome(text)


@pytest.mark.parametrize("text,problem", [
    ("a = " + "[" * 5000 + "]" * 5000 + "\nmodules = 1\n", "nested too deeply"),
    ("modules = " + "1" * 5000 + "\n", "not valid TOML"),
    ("modules = 1000000000000000000\n", "capacity exceeded"),
    ("modules = 1\nbase = 1\ntick_ms = 1e300\n", "outside 5..100 ms"),
    ("modules = 2\nbase = 1\n[[edges]]\nsrc = \"L0\"\ndst = \"L1\"\nweight = " + "9" * 400 + "\n", "non-finite"),
    ("modules = 2\nbase = 1\n[[inter]]\ng = 1\nlinks = [[\"L0\", \"R1\"]]\nsigns = 1.5\n", "must be an array"),
    ("modules = 2\n[frequencies]\nmean_hz = 2\nstd_hz = 0.1\nseed = -1\n", "must be >= 0"),
    ("modules = 2\nbase = 1\n[[edges]]\nsrc = \"L" + "1" * 5000 + "\"\ndst = \"L1\"\nweight = 1\n", "unknown node"),
    ("modules = 64\nbase = 1\n" + "[[complete]]\nk = 1\n" * 5000, "capacity exceeded"),
])
def test_inputs_that_used_to_escape_as_other_exceptions(text: str, problem: str) -> None:
    """Cases the properties found (RecursionError, ValueError, OverflowError, MemoryError, a long hang)."""
    e = check_outcome(text)
    assert isinstance(e, TopologyError) and problem in str(e), e


def test_a_calibration_path_to_a_device_node_is_refused_without_reading_it(tmp_path) -> None:
    text = "modules = 1\n[frequencies]\nmean_hz = 2\nstd_hz = 0\nseed = 1\ncalibration = \"/dev/zero\"\n"
    e = check_outcome(text)
    assert isinstance(e, TopologyError) and "not a regular file" in str(e) and "frequencies.calibration" in str(e)
