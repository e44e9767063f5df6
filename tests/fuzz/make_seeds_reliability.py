"""Writes the seed corpora of the reliability fuzz targets (graph_table, dispatch).

Run from the repo root: .venv/bin/python tests/fuzz/make_seeds_reliability.py
Seeds are built with the host's generated codec, so they are valid messages
and tables that the fuzzers then mutate. File names are content hashes.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

from syncgraph.proto import generated as g
from syncgraph.proto.table_blob import encode_table, table_hash

ROOT = Path(__file__).resolve().parent / "corpus"


def table(modules: int, k: float, tick_us: int = 75000) -> bytes:
    edges = [(2 * a + s, 2 * b + s, k / modules) for s in (0, 1) for a in range(modules) for b in range(modules) if a != b]
    return encode_table(modules, tick_us, [1000] * (2 * modules), edges)


def write(target: str, data: bytes) -> None:
    d = ROOT / target
    d.mkdir(parents=True, exist_ok=True)
    (d / hashlib.sha1(data).hexdigest()[:12]).write_bytes(data)


def rec(msg) -> bytes:  # noqa: ANN001
    p = msg.encode()
    assert len(p) < 256
    return bytes([msg.ID, len(p)]) + p


def tick() -> bytes:
    return bytes([0xFF, 0])


def main() -> None:
    for m, k in ((1, 0.0), (2, 100.0), (3, 300.0), (9, 300.0)):
        blob = table(m, k)
        write("graph_table", b"\x00" + blob)          # raw mode
        write("graph_table", b"\x01" + bytes([m]) + blob[10:])  # structured mode: header made by the harness
    write("graph_table", b"\x00" + table(2, 1e5, 0))
    hello = g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT)
    blob = table(2, 200.0)
    h = table_hash(blob)
    push = rec(g.TableBegin(total_len=len(blob), hash=h)) + rec(g.TableChunk(offset=0, data=blob[:200])) + \
        rec(g.TableChunk(offset=200, data=blob[200:])) + rec(g.TableCommit(hash=h))
    start = rec(g.RunControl(op=g.RunOp.start))
    write("dispatch", rec(hello) + push + tick() + start + tick() + tick())
    write("dispatch", rec(hello) + push + tick() + start + rec(g.RunControl(op=g.RunOp.estop)) + tick() +
          rec(g.RunControl(op=g.RunOp.arm)) + start + tick())
    write("dispatch", rec(g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT ^ 1)) + start + rec(hello))
    write("dispatch", push + tick() + rec(g.SetBases(first=0, bases=(900, 1100))) + tick() +
          rec(g.TableRead(offset=0, max_len=64)) + rec(g.ModuleControl(module=1, op=g.ModuleOp.deactivate)) + tick())
    write("dispatch", rec(g.CalibSet(node=0, c0=0.1, c1=0.002, c2=0.0, cmp_min=500, cmp_max=2000)) +
          rec(g.CalibGet(node=0)) + rec(g.GetStats()) + rec(g.SetTick(period_us=50000)))
    write("dispatch", push + tick() + rec(g.LearnerConfig(target_rad=3.14, weight=50.0, period_ms=1350, epsilon_rad=0.5,
                                                          ucb_c=0.5, lock_cycles=2)) +
          rec(g.LearnerCandidates(clear=1, left=(0,), right=(3,), sign=(1,))) +
          rec(g.LearnerControl(op=g.LearnerOp.start)) + start + tick() * 30 + rec(g.LearnerStatus()))
    write("dispatch", rec(g.Provision(device_id=0, network_id=9, key=bytes(range(16)))) + rec(g.SimStep(ticks=3)) + tick())


if __name__ == "__main__":
    main()
