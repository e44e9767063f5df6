"""A fake coordinator for what the real core cannot be made to do.

Host tests that need a device run the real core through the emulator. This fake
stays for the cases no real device produces on demand: a peer of another schema
or protocol version, a port that vanishes at a chosen tick or resets between
two runs, a refusal of a table the host accepts (a rule of its own: no base
above 1900), and inspection of each request exactly as the host sent it.

It is a pyserial-like port: bytes written to it are parsed as request frames and
answered at once into its read buffer. It does not compute the coupling law:
while running, each leg turns at a fixed rate set by its base comparator, which
is enough for telemetry that counts ticks and carries table hashes and flags.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from cobs import cobs

from syncgraph.proto import generated as g
from syncgraph.proto.framing import FrameDecoder, crc32c, encode_frame
from syncgraph.proto.table_blob import decode_table, table_hash

LEG_HZ_AT_TOP = 4.0
"""Leg revolutions per second at comparator TOP, while running."""


class FakeDevice:
    """The handful of requests the host tests send. ``fingerprint``/``version`` fake a foreign peer."""

    def __init__(self, *, fingerprint: int = g.FINGERPRINT, version: int = g.PROTOCOL_VERSION,
                 role: g.Role = g.Role.emulator, lockstep: bool = True) -> None:
        self.fingerprint = fingerprint
        self.version = version
        self.role = role
        self.lockstep = lockstep
        self.port = "fake://"
        self.is_open = True
        self.timeout = 0.01
        self._dec = FrameDecoder()
        self._out = bytearray()
        self.written = bytearray()      # every byte the host sent
        self.requests: list[Any] = []   # every decoded request
        self.blob = b""
        self.hash = 0
        self.modules = 0
        self.bases: list[int] = []
        self.staging: bytearray | None = None
        self.staging_hash = 0
        self.staging_len = 0
        self.pending: bytes | None = None
        self.tick_us = g.TICK_DEFAULT_US
        self.running = False
        self.estop = False
        self.theta = np.zeros(0)
        self.tick = 0
        self.time_us = 0
        self.event_seq = 0
        self.vanish_after_ticks: int | None = None

    # ------------------------------------------------------------ pyserial surface
    # Like a real port whose device vanished: bytes already sent can still be read, then it fails.
    @property
    def in_waiting(self) -> int:
        if not self.is_open and not self._out:
            raise OSError("device gone")
        return len(self._out)

    def read(self, size: int = 1) -> bytes:
        if not self.is_open and not self._out:
            raise OSError("device gone")
        data = bytes(self._out[:size])
        del self._out[:size]
        return data

    def write(self, data: bytes) -> int:
        if not self.is_open:
            raise OSError("device gone")
        self.written += data
        for item in self._dec.feed(bytes(data)):
            if hasattr(item, "message"):
                self.requests.append(item.message)
                self._handle(item.message, item.seq)
        return len(data)

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self.is_open = False

    # ------------------------------------------------------------ protocol
    def _send(self, msg: Any, seq: int) -> None:
        raw = encode_frame(msg, seq)
        if self.version != g.PROTOCOL_VERSION:
            # Re-frame with another version byte, as a foreign firmware would.
            body = bytearray(cobs.decode(raw[:-1]))
            body[0] = self.version
            body[-4:] = crc32c(bytes(body[:-4])).to_bytes(4, "little")
            raw = cobs.encode(bytes(body)) + b"\x00"
        self._out += raw

    def _ack(self, seq: int) -> None:
        self._send(g.Ack(), seq)

    def _nack(self, seq: int, status: g.Status, reason: str, detail: int = 0xFFFF) -> None:
        self._send(g.Nack(status=status, detail=detail, reason=reason), seq)

    def _handle(self, m: Any, seq: int) -> None:
        if isinstance(m, g.Hello):
            self._send(g.Info(protocol_version=self.version, fingerprint=self.fingerprint,
                              firmware_version="fake 1", role=self.role, modules=self.modules,
                              max_nodes=g.MAX_NODES, max_edges=g.MAX_EDGES, top=g.TOP,
                              tick_min_us=g.TICK_MIN_US, tick_max_us=g.TICK_MAX_US, tick_period_us=self.tick_us,
                              max_body=g.MAX_BODY, device_id=7), seq)
        elif isinstance(m, g.TableBegin):
            self.staging, self.staging_hash, self.staging_len = bytearray(), m.hash, m.total_len
            self._ack(seq)
        elif isinstance(m, g.TableChunk):
            if self.staging is None:
                return self._nack(seq, g.Status.bad_state, "chunk without begin")
            if m.offset != len(self.staging):
                return self._nack(seq, g.Status.table_bad_offset, "offset")
            self.staging += m.data
            self._ack(seq)
        elif isinstance(m, g.TableCommit):
            blob = bytes(self.staging or b"")
            if table_hash(blob) != m.hash or m.hash != self.staging_hash:
                return self._nack(seq, g.Status.table_hash_mismatch, "hash differs")
            t = decode_table(blob)
            if any(b > 1900 for b in t.bases):  # a rule the host does not know: lets tests see a NACK
                return self._nack(seq, g.Status.table_bad_comparator, "fake limit 1900", 0)
            self.pending, self.staging = blob, None
            self._ack(seq)
        elif isinstance(m, g.TableAbort):
            self.staging = None
            self._ack(seq)
        elif isinstance(m, g.TableRead):
            if not self.blob:  # as the firmware answers before its first table
                return self._nack(seq, g.Status.not_found, "no active table")
            data = self.blob[m.offset:m.offset + m.max_len]
            self._send(g.TableData(total_len=len(self.blob), hash=self.hash, offset=m.offset, data=data), seq)
        elif isinstance(m, g.RunControl):
            if m.op == g.RunOp.start:
                if self.estop:
                    return self._nack(seq, g.Status.estop_latched, "arm first")
                self.running = True
            elif m.op == g.RunOp.stop:
                self.running = False
            elif m.op == g.RunOp.estop:
                self.estop, self.running = True, False
            elif m.op == g.RunOp.arm:
                self.estop = False
            self._ack(seq)
        elif isinstance(m, g.GetStats):
            self._send(g.Stats(counters=(len(self.requests), 0, 0, self.tick, 0, 0, 0, 0, 0, self.tick)), seq)
        elif isinstance(m, g.SimStep):
            if not self.lockstep:
                return self._nack(seq, g.Status.unsupported, "realtime clock")
            for _ in range(m.ticks):
                if self.vanish_after_ticks is not None and self.tick >= self.vanish_after_ticks:
                    self.is_open = False
                    return
                self._tick()
            self._ack(seq)
        else:
            self._nack(seq, g.Status.unsupported, f"fake does not do {m.NAME}")

    def _tick(self) -> None:
        if self.pending is not None:
            t = decode_table(self.pending)
            self.blob, self.hash, self.pending = self.pending, table_hash(self.pending), None
            if t.modules != self.modules:
                self.theta = np.random.default_rng(3).uniform(0, 2 * math.pi, t.nodes)
            self.modules, self.bases = t.modules, list(t.bases)
            if t.tick_period_us:
                self.tick_us = t.tick_period_us
        n = 2 * self.modules
        if n == 0:
            return
        cmp_ = np.array(self.bases, dtype=np.float64) if self.running else np.zeros(n)
        flags = [int(g.NodeFlag.active)] * n
        z_l = np.mean(np.exp(1j * self.theta[0::2]))
        z_r = np.mean(np.exp(1j * self.theta[1::2]))
        to_counts = lambda a: int(round((a % (2 * math.pi)) / (2 * math.pi) * g.ANGLE_COUNTS)) % g.ANGLE_COUNTS  # noqa: E731
        self._send(g.Telemetry(tick=self.tick, time_us=self.time_us, table_hash=self.hash,
                               state=int(g.StateFlag.running) if self.running else 0,
                               angle=tuple(to_counts(a) for a in self.theta), cmp=tuple(int(c) for c in cmp_),
                               node_flags=tuple(flags), r_left=int(round(abs(z_l) * g.R_COUNTS)),
                               psi_left=to_counts(np.angle(z_l)), r_right=int(round(abs(z_r) * g.R_COUNTS)),
                               psi_right=to_counts(np.angle(z_r))), self.event_seq)
        self.event_seq = (self.event_seq + 1) & 0xFFFF
        dt = self.tick_us / 1e6
        self.theta = (self.theta + 2 * math.pi * LEG_HZ_AT_TOP * cmp_ / g.TOP * dt) % (2 * math.pi)
        self.tick += 1
        self.time_us += self.tick_us
