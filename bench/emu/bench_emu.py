"""Emulator throughput: simulated seconds per wall-clock second in lockstep,
with every telemetry frame read by this process (run by `make bench`).

Prints one JSON object per configuration:
  9 modules, realistic plant and radio, complete subgraphs (k = 200) + 6 inter links;
  64 modules, realistic, random connected 6-regular subgraphs + 6 inter links;
  64 modules (128 legs, the node capacity), realistic, complete subgraphs +
  6 inter links: 8076 edges, next to the 8192-edge table limit.
A firmware module has two legs and the core drives at most 128 legs, so the
largest collective is 64 modules; its complete subgraphs are the heaviest
table the coordinator can run.
SYNCGRAPH_EMU picks the binary (to compare two builds); SYNCGRAPH_EMU_SIM_SCALE
scales every configuration's simulated time (e.g. 0.25 for quick comparisons).
Physics step and tick are the emulator's defaults (1 ms, 75 ms) and are printed.
"""
from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path

import networkx as nx

from syncgraph.proto import framing
from syncgraph.proto import generated as g
from syncgraph.proto import table_blob

ROOT = Path(__file__).resolve().parents[2]
EMU = Path(os.environ.get("SYNCGRAPH_EMU", ROOT / "build" / "sim_harness" / "syncgraph-emu"))
PHYSICS_US = 1000
TICK_US = 75000
SIM_SCALE = float(os.environ.get("SYNCGRAPH_EMU_SIM_SCALE", "1"))


class Reader(threading.Thread):
    """Drains stdout, counts telemetry frames, hands replies to the caller."""

    def __init__(self, stream) -> None:
        super().__init__(daemon=True)
        self.stream = stream
        self.decoder = framing.FrameDecoder()
        self.telemetry = 0
        self.bytes = 0
        self.replies: dict[int, object] = {}
        self.cond = threading.Condition()

    def run(self) -> None:
        while True:
            data = self.stream.read1(1 << 20) if hasattr(self.stream, "read1") else self.stream.read(1 << 20)
            if not data:
                return
            self.bytes += len(data)
            for f in self.decoder.feed(data):
                if not isinstance(f, framing.Frame):
                    continue
                if f.msg_id == g.Telemetry.ID:
                    self.telemetry += 1
                else:
                    with self.cond:
                        self.replies[f.seq] = f.message
                        self.cond.notify_all()

    def wait(self, seq: int, timeout: float = 600.0) -> object:
        with self.cond:
            if not self.cond.wait_for(lambda: seq in self.replies, timeout):
                raise RuntimeError(f"no reply to seq {seq}")
            return self.replies.pop(seq)


def edges_complete(modules: int, k: float) -> list[tuple[int, int, float]]:
    w = k / modules
    return [(2 * j + s, 2 * i + s, w) for s in (0, 1) for i in range(modules) for j in range(modules) if i != j]


def edges_regular(modules: int, degree: int, k: float, seed: int) -> list[tuple[int, int, float]]:
    w = k / modules
    edges = []
    for side in (0, 1):
        while True:
            graph = nx.random_regular_graph(degree, modules, seed=seed + side)
            if nx.is_connected(graph):
                break
            seed += 2
        for a, b in graph.edges():
            edges += [(2 * a + side, 2 * b + side, w), (2 * b + side, 2 * a + side, w)]
    return edges


def inter_links(g_inter: float, modules: int) -> list[tuple[int, int, float]]:
    w = -g_inter / modules
    return [e for i in range(6) for e in ((2 * i, 2 * i + 1, w), (2 * i + 1, 2 * i, w))]


def children_cpu_seconds() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run(name: str, modules: int, edges: list[tuple[int, int, float]], sim_seconds: float,
        emu_args: tuple[str, ...] = ()) -> dict:
    cpu_before = children_cpu_seconds()
    proc = subprocess.Popen([str(EMU), "--modules", str(modules), "--seed", "1", "--physics-us", str(PHYSICS_US),
                             "--tick-ms", str(TICK_US / 1000), *emu_args, "--stdio"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, bufsize=0)
    reader = Reader(proc.stdout)
    reader.start()
    seq = 0

    def request(msg: object) -> object:
        nonlocal seq
        seq += 1
        proc.stdin.write(framing.encode_frame(msg, seq))
        reply = reader.wait(seq)
        if isinstance(reply, g.Nack):
            raise RuntimeError(f"{type(msg).__name__} refused: {reply}")
        return reply

    request(g.Hello(protocol_version=g.PROTOCOL_VERSION, fingerprint=g.FINGERPRINT))
    blob = table_blob.encode_table(modules, TICK_US, [1000] * (2 * modules), edges)
    h = table_blob.table_hash(blob)
    request(g.TableBegin(total_len=len(blob), hash=h))
    for off in range(0, len(blob), g.MAX_CHUNK):
        request(g.TableChunk(offset=off, data=blob[off:off + g.MAX_CHUNK]))
    request(g.TableCommit(hash=h))
    request(g.RunControl(op=g.RunOp.start))
    request(g.SimStep(ticks=10))  # warm-up
    ticks = max(1, int(sim_seconds * SIM_SCALE * 1e6 / TICK_US))
    before = reader.telemetry
    t0 = time.perf_counter()
    chunk = 400
    for done in range(0, ticks, chunk):
        request(g.SimStep(ticks=min(chunk, ticks - done)))
    wall = time.perf_counter() - t0
    frames = reader.telemetry - before
    proc.stdin.close()
    proc.wait(30)
    # The emulator's own CPU time over the whole run (start-up and warm-up
    # included): it does not wait on this process's decoding, so it shows
    # the emulator's cost when the host is the slower side of the pipe.
    cpu = children_cpu_seconds() - cpu_before
    sim = ticks * TICK_US * 1e-6
    return {
        "bench": "emu_lockstep",
        "config": name,
        "modules": modules,
        "edges": len(edges),
        "plant": "realistic",
        "radio": "realistic (defaults)" + (" " + " ".join(emu_args) if emu_args else ""),
        "physics_step_us": PHYSICS_US,
        "tick_us": TICK_US,
        "sim_seconds": round(sim, 3),
        "wall_seconds": round(wall, 3),
        "realtime_factor": round(sim / wall, 1),
        "emulator_cpu_seconds": round(cpu, 3),
        "sim_seconds_per_emulator_cpu_second": round(sim / cpu, 1) if cpu > 0 else None,
        "telemetry_frames_read": frames,
        "telemetry_ok": frames == ticks,
    }


def main() -> int:
    if not EMU.exists():
        print(f"{EMU} not built (make build, or set SYNCGRAPH_EMU)", file=sys.stderr)
        return 1
    results = [
        run("9 modules, complete subgraphs + 6 inter links", 9, edges_complete(9, 200) + inter_links(200, 9), 600),
        run("64 modules, random 6-regular subgraphs + 6 inter links", 64,
            edges_regular(64, 6, 200, seed=1) + inter_links(200, 64), 120),
        run("64 modules (128 legs), complete subgraphs + 6 inter links", 64,
            edges_complete(64, 200) + inter_links(200, 64), 60),
    ]
    aims = {9: 1000.0, 64: 100.0}
    for r in results:
        r["emulator"] = str(EMU)
        r["aim_realtime_factor"] = aims[r["modules"]]
        print(json.dumps(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
