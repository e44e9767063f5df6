"""Fast path for the per-tick telemetry: decode many payloads into numpy arrays.

A telemetry payload with n nodes is 28 + 5n bytes with a fixed layout, so
payloads of equal length are decoded together by one ``np.frombuffer`` over a
structured dtype instead of one dataclass per tick. Payloads whose three
counts disagree with their length fall back to the generated decoder, which
raises the precise error.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import generated as g
from .errors import ProtocolError
from .generated import Status

_FIXED = 28  # tick u32, time_us u64, table_hash u32, state u8, three counts u8, four u16
_PER_NODE = 5  # angle u16, cmp u16, flags u8


def _dtype(n: int) -> np.dtype:
    return np.dtype([
        ("tick", "<u4"), ("time_us", "<u8"), ("table_hash", "<u4"), ("state", "u1"),
        ("n_angle", "u1"), ("angle", "<u2", (n,)),
        ("n_cmp", "u1"), ("cmp", "<u2", (n,)),
        ("n_flags", "u1"), ("node_flags", "u1", (n,)),
        ("r_left", "<u2"), ("psi_left", "<u2"), ("r_right", "<u2"), ("psi_right", "<u2"),
    ])


@dataclass
class TelemetryBatch:
    """Telemetry of N ticks. Per-node arrays are (N, max nodes), zero padded
    where a row has fewer nodes (see ``nodes``)."""

    tick: np.ndarray  # (N,) uint32
    time_us: np.ndarray  # (N,) uint64, device time
    table_hash: np.ndarray  # (N,) uint32
    state: np.ndarray  # (N,) uint8 StateFlag bits
    nodes: np.ndarray  # (N,) int64 node count of each row
    angle: np.ndarray  # (N, M) uint16, ANGLE_COUNTS per turn
    cmp: np.ndarray  # (N, M) uint16 comparators
    node_flags: np.ndarray  # (N, M) uint8 NodeFlag bits
    r_left: np.ndarray  # (N,) uint16, R_COUNTS = 1.0
    psi_left: np.ndarray  # (N,) uint16, ANGLE_COUNTS per turn
    r_right: np.ndarray
    psi_right: np.ndarray

    def __len__(self) -> int:
        return int(self.tick.shape[0])

    def angle_rad(self) -> np.ndarray:
        """Angles in radians, [0, 2*pi)."""
        return self.angle.astype(np.float64) * (2.0 * math.pi / g.ANGLE_COUNTS)

    def time_s(self) -> np.ndarray:
        return self.time_us.astype(np.float64) * 1e-6

    def order(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(r_left, psi_left_rad, r_right, psi_right_rad) as float64."""
        k = 2.0 * math.pi / g.ANGLE_COUNTS
        return (self.r_left / g.R_COUNTS, self.psi_left * k, self.r_right / g.R_COUNTS, self.psi_right * k)


_SCALARS = ("tick", "time_us", "table_hash", "state", "r_left", "psi_left", "r_right", "psi_right")
_PER_NODE_FIELDS = ("angle", "cmp", "node_flags")


def decode_telemetry_batch(payloads: Sequence[bytes]) -> TelemetryBatch:
    """Decodes telemetry payloads (not frames) into arrays, in the given order.

    Raises ProtocolError naming the index of the first bad payload.
    """
    count = len(payloads)
    lengths = np.fromiter((len(p) for p in payloads), dtype=np.int64, count=count)
    nodes = (lengths - _FIXED) // _PER_NODE
    if count and int(lengths.min()) < _FIXED:
        i = int(np.argmin(lengths))
        _fail(i, payloads[i])
    width = int(nodes.max()) if count else 0
    out = {
        "tick": np.zeros(count, np.uint32), "time_us": np.zeros(count, np.uint64),
        "table_hash": np.zeros(count, np.uint32), "state": np.zeros(count, np.uint8),
        "r_left": np.zeros(count, np.uint16), "psi_left": np.zeros(count, np.uint16),
        "r_right": np.zeros(count, np.uint16), "psi_right": np.zeros(count, np.uint16),
        "angle": np.zeros((count, width), np.uint16), "cmp": np.zeros((count, width), np.uint16),
        "node_flags": np.zeros((count, width), np.uint8),
    }
    for length in np.unique(lengths):
        idx = np.flatnonzero(lengths == length)
        n = int(length - _FIXED) // _PER_NODE
        if (length - _FIXED) % _PER_NODE or n > g.MAX_NODES:
            _fail(int(idx[0]), payloads[int(idx[0])])
        rows = np.frombuffer(b"".join(payloads[i] for i in idx), dtype=_dtype(n))
        good = (rows["n_angle"] == n) & (rows["n_cmp"] == n) & (rows["n_flags"] == n)
        if not good.all():
            _fail(int(idx[np.flatnonzero(~good)[0]]), payloads[int(idx[np.flatnonzero(~good)[0]])])
        for name in _SCALARS:
            out[name][idx] = rows[name]
        for name in _PER_NODE_FIELDS:
            out[name][idx, :n] = rows[name]
    return TelemetryBatch(nodes=nodes, **out)


def _fail(index: int, payload: bytes) -> None:
    """Explain why payload `index` is not decodable on the fast path."""
    try:
        t = g.Telemetry.decode(payload)
    except ProtocolError as exc:
        raise ProtocolError(exc.status, f"telemetry payload {index}: {exc.message}") from None
    raise ProtocolError(
        Status.bad_field,
        f"telemetry payload {index}: angle, cmp and node_flags counts differ "
        f"({len(t.angle)}, {len(t.cmp)}, {len(t.node_flags)})",
    )
