"""Benchmark (not a test): Python telemetry decode rates. Prints JSON.

    .venv/bin/python bench/host/bench_telemetry.py   (tools/bench.sh runs it with the others)
"""
from __future__ import annotations

import json
import random
import time

from syncgraph.proto import framing
from syncgraph.proto import generated as g
from syncgraph.proto.telemetry import decode_telemetry_batch


def _rate(fn, n: int) -> float:
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n / best


def main() -> None:
    rng = random.Random(1)
    nodes = g.MAX_NODES
    msgs = [g.Telemetry(tick=i, time_us=i * 75000, angle=[rng.randrange(65536) for _ in range(nodes)],
                        cmp=[rng.randrange(2001) for _ in range(nodes)], node_flags=[1] * nodes) for i in range(5000)]
    payloads = [m.encode() for m in msgs]
    stream = b"".join(framing.encode_frame(m, i & 0xFFFF) for i, m in enumerate(msgs))
    out = {
        "nodes": nodes,
        "batch_numpy_per_s": _rate(lambda: decode_telemetry_batch(payloads), len(payloads)),
        "dataclass_decode_per_s": _rate(lambda: [g.Telemetry.decode(p) for p in payloads], len(payloads)),
        "frames_decoded_per_s": _rate(lambda: framing.FrameDecoder().feed(stream), len(msgs)),
        "encode_per_s": _rate(lambda: [m.encode() for m in msgs], len(msgs)),
    }
    print(json.dumps({k: round(v) if isinstance(v, float) else v for k, v in out.items()}))


if __name__ == "__main__":
    main()
