"""Full-size host reliability campaign (fuzzing, foreign schema, malformed files, link loss, peers); writes JSON.

    python tests/reliability/host_campaign.py --out host-campaign.json [--minutes 10] [--quick]

Every figure is measured here: property-test example counts and outcomes for the
topology loader and frame decoder, the mismatch refusal time, bytes reaching
the port for each malformed file, the link-loss scenarios plus the long run at
the maximum telemetry rate (tick 5 ms): ``--minutes`` of wall clock on a
realtime emulator and the same device time in lockstep; hostile peers against
the receive path (time until the reply after the junk is processed, peak traced
memory) and the topology loader's time on hostile files. Each step has
``pass``; the exit status is 0 only if all pass. tools/host_figures.py turns the
steps into the report's figures, named after the step keys below.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import random
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "host"))

import link_scenarios as sc  # noqa: E402
from hostile_peers import PeerProcess, hello_through  # noqa: E402
from net_rig import CountingServer, fake_device_server  # noqa: E402

from syncgraph.errors import SchemaMismatchError, TopologyError  # noqa: E402
from syncgraph.proto import generated as g  # noqa: E402
from syncgraph.proto.framing import MAX_PENDING, Frame, FrameDecoder, encode_frame  # noqa: E402
from syncgraph.session.device import connect  # noqa: E402
from syncgraph.topology.loader import loads_topology  # noqa: E402

RECONNECT_LIMIT_S = 3.0
ANSWER_LIMIT_S = 1.0
"""A valid reply must be processed this soon after the junk stopped (or amid a flood)."""
MEMORY_LIMIT_BYTES = 1 << 20
"""Traced Python memory the host may peak at while fed any amount of junk."""


def fuzz_loader(n: int, seed: int) -> dict[str, Any]:
    """Random byte mutations of valid topology files: outcomes by kind (anything but TopologyError fails)."""
    from test_host_fuzz_topology import VALID  # noqa: PLC0415  (the same seed files as the tests)

    rng = random.Random(seed)
    outcomes = {"topology": 0, "topology_error": 0, "other_exception": 0}
    other: list[str] = []
    for _ in range(n):
        data = bytearray(rng.choice(VALID).encode())
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(len(data) or 1)
            op = rng.randrange(3)
            if op == 0 and data:
                data[i] = rng.randrange(256)
            elif op == 1:
                data[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 4)))
            elif data:
                del data[i:i + rng.randint(1, 4)]
        try:
            loads_topology(bytes(data), source="campaign.toml")
            outcomes["topology"] += 1
        except TopologyError:
            outcomes["topology_error"] += 1
        except Exception as e:  # noqa: BLE001  (counted: this is what the check looks for)
            outcomes["other_exception"] += 1
            other.append(f"{type(e).__name__}: {e}"[:120])
    return {"cases": n, **outcomes, "examples_of_other": other[:5], "pass": outcomes["other_exception"] == 0}


def fuzz_decoder(n_bytes: int, seed: int) -> dict[str, Any]:
    """Random bytes through the frame decoder: false frames and exceptions (both must be zero)."""
    rng = random.Random(seed)
    dec = FrameDecoder()
    false_frames = errors = exceptions = 0
    left = n_bytes
    while left > 0:
        chunk = rng.randbytes(min(left, 1 << 16))
        left -= len(chunk)
        try:
            for item in dec.feed(chunk):
                if isinstance(item, Frame):
                    false_frames += 1
                else:
                    errors += 1
        except Exception:  # noqa: BLE001
            exceptions += 1
    good = encode_frame(g.Ack(), 1)
    recovered = sum(isinstance(i, Frame) for i in dec.feed(b"\x00" + good))
    return {"random_bytes": n_bytes, "false_frames": false_frames, "rejected_frames": errors,
            "exceptions": exceptions, "good_frame_after_garbage": recovered,
            "pass": false_frames == 0 and exceptions == 0 and recovered == 1}


def mismatch() -> dict[str, Any]:
    """A foreign schema through the API: class, both fingerprints in the message, time to refusal, bytes sent."""
    other = g.FINGERPRINT ^ 0x00A55A01
    with fake_device_server(fingerprint=other) as srv:
        t0 = time.monotonic()
        try:
            connect(srv.url, timeout_s=1.0)
            err: Exception | None = None
        except Exception as e:  # noqa: BLE001
            err = e
        took = time.monotonic() - t0
        sent = len(srv.received)
    msg = str(err)
    ok = isinstance(err, SchemaMismatchError) and f"0x{g.FINGERPRINT:08X}" in msg and f"0x{other:08X}" in msg
    return {"error_class": type(err).__name__, "message": msg, "refused_after_s": took, "bytes_sent": sent,
            "pass": ok}


def malformed(tmp: Path) -> dict[str, Any]:
    """Each malformed file pushed by the CLI; bytes and connections seen by the port."""
    from test_host_malformed import CASES, _push  # noqa: PLC0415

    rows = {}
    with CountingServer() as port:
        for i, (name, (data, parts)) in enumerate(CASES.items()):
            f = tmp / f"bad{i}.toml"
            f.write_bytes(data)
            before = len(port.received)
            r = _push(["push", str(f), "--port", port.url])
            line = r.stderr.strip()
            rows[name] = {"exit_code": r.returncode, "message": line[:200],
                          "names_file": str(f) in line, "names_parts": all(p in line for p in parts),
                          "bytes_to_port": len(port.received) - before}
        connections = port.connections
    ok = connections == 0 and all(r["exit_code"] != 0 and r["names_file"] and r["names_parts"]
                                  and r["bytes_to_port"] == 0 for r in rows.values())
    return {"cases": rows, "connections": connections, "pass": ok}


def hostile(quick: bool) -> dict[str, Any]:
    """Hostile peers on 127.0.0.1 against the host's receive path (socket:// port and Connection).

    Each scenario runs twice: once timed, once under tracemalloc (which slows
    allocation, so it is not timed). ``after_junk_s`` counts from the moment the
    peer handed its last junk byte to the kernel; ``seconds`` from the hello.
    """
    big = (4 << 20) if quick else (64 << 20)
    plan = {"random_bytes": ("garbage", big, 0.0, 5.0), "no_delimiter": ("no_delimiter", big, 0.0, 5.0),
            "flood": ("flood", 0, 2.0 if quick else 10.0, 5.0), "half_close": ("half_close", 0, 0.0, 30.0),
            "silent": ("silent", 0, 0.0, 0.5)}
    want = {"random_bytes": "reply", "no_delimiter": "reply", "flood": "reply", "half_close": "lost",
            "silent": "timeout"}
    out: dict[str, Any] = {}
    for name, (scenario, nbytes, read_on_s, timeout_s) in plan.items():
        with PeerProcess(scenario, nbytes=nbytes) as peer:
            timed = hello_through(peer.url, timeout_s=timeout_s, read_on_s=read_on_s)
            done = peer.junk_done(0.5) if nbytes else None
        with PeerProcess(scenario, nbytes=nbytes) as peer:
            mem = hello_through(peer.url, timeout_s=timeout_s * 20, read_on_s=read_on_s, trace_memory=True)
        after = None if done is None else max(0.0, timed["answered_at"] - done)
        latency = timed["seconds"] - (timeout_s if scenario == "silent" else 0.0)
        row = {"junk_bytes": nbytes, "outcome": timed["outcome"], "seconds": timed["seconds"], "timeout_s": timeout_s,
               "after_junk_s": after, "junk_mb_per_s": nbytes / timed["seconds"] / 1e6 if nbytes else None,
               "peak_traced_bytes": mem["peak_traced_bytes"],
               "peak_pending_bytes": max(timed["peak_pending_bytes"], mem["peak_pending_bytes"]),
               "pending_cap_bytes": MAX_PENDING, "replies_kept_most": max(timed["replies_kept_most"],
                                                                          mem["replies_kept_most"]),
               "bytes_rx_timed_run": timed["bytes_rx"], "overlong_runs": timed["overlong_runs"],
               "frame_errors": timed["frame_errors"], "stale_replies": timed["stale_replies"]}
        row["pass"] = (timed["outcome"] == mem["outcome"] == want[name]
                       and (after if after is not None else latency) <= ANSWER_LIMIT_S
                       and row["peak_pending_bytes"] <= MAX_PENDING and row["replies_kept_most"] <= 1
                       and (mem["peak_traced_bytes"] or 0) < MEMORY_LIMIT_BYTES)
        out[name] = row
    out["pass"] = all(v["pass"] for v in out.values())
    return out


def loader_time(quick: bool) -> dict[str, Any]:
    """Hostile topology files within the size limit: each must parse or fail (TopologyError) in time."""
    from hostile_topologies import LIMIT_S, hostile_files  # noqa: PLC0415

    rows: dict[str, Any] = {}
    for name, data in hostile_files(quick).items():
        t0, c0 = time.monotonic(), time.process_time()
        try:
            loads_topology(data, source=f"{name}.toml")
            outcome = "topology"
        except TopologyError as e:
            outcome = "topology_error: " + e.problem[:80]
        except Exception as e:  # noqa: BLE001  (counted: only TopologyError may come out)
            outcome = f"other_exception: {type(e).__name__}"
        wall, cpu = time.monotonic() - t0, time.process_time() - c0
        rows[name] = {"bytes": len(data), "wall_s": wall, "cpu_s": cpu, "outcome": outcome,
                      "pass": cpu <= LIMIT_S and not outcome.startswith("other")}
    worst = max(rows.values(), key=lambda r: r["cpu_s"])
    return {"files": rows, "worst_cpu_s": worst["cpu_s"], "limit_s": LIMIT_S,
            "pass": all(r["pass"] for r in rows.values())}


def link(tmp: Path, minutes: float, quick: bool) -> dict[str, Any]:
    """Link-loss scenarios and the long count at tick 5 ms."""
    out: dict[str, Any] = {}
    cut = sc.proxy_cut(seconds=6.0, cut_at_s=1.5, outage_s=2.0)
    out["proxy_cut"] = cut | {"pass": cut["gaps"] == 1 and cut["received_everything"]
                              and (cut["reconnect_latency_s"] or 99) < RECONNECT_LIMIT_S}
    reset = sc.cli_record_reset(tmp, seconds=8.0, kill_after_s=2.0, down_s=1.5)
    out["cli_record_reset"] = reset | {"pass": reset["exit_code"] == 0 and reset["gaps_in_json"] == 1
                                       and reset["gaps_in_sglog"] == 1 and reset["received_everything"]
                                       and reset["new_table_after_gap"]
                                       and (reset["reconnect_latency_s"] or 99) < RECONNECT_LIMIT_S}
    pty = sc.pty_reappear(tmp, seconds=5.0, kill_at_s=1.5, down_s=1.0)
    out["pty_reappear"] = pty | {"pass": pty["gaps"] == 1 and (pty["reconnect_latency_s"] or 99) < RECONNECT_LIMIT_S}
    seconds = 60.0 * (0.1 if quick else minutes)
    for name, run in (("count_lockstep", lambda: sc.count_lockstep(device_s=seconds)),
                      ("count_realtime", lambda: sc.count_realtime(seconds=seconds))):
        fig = run()
        out[name] = fig | {"pass": fig["host_good_telemetry"] == fig["device_telemetry_tx"] > 0
                           and fig["host_frame_errors"] == 0}
    out["pass"] = all(v["pass"] for v in out.values() if isinstance(v, dict))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="JSON file to write")
    ap.add_argument("--minutes", type=float, default=10.0, help="length of the long runs at tick 5 ms")
    ap.add_argument("--quick", action="store_true", help="6 s long runs and fewer fuzz cases (smoke test)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", type=Path, default=None,
                    help="keep the files the checks write here (default: a temporary folder, removed after)")
    a = ap.parse_args(argv)
    t0 = time.monotonic()
    if a.work is not None:
        a.work.mkdir(parents=True, exist_ok=True)
    with (contextlib.nullcontext(str(a.work)) if a.work is not None
          else tempfile.TemporaryDirectory(prefix="sg-host-campaign-")) as d:
        tmp = Path(d)
        steps: dict[str, Callable[[], dict[str, Any]]] = {
            "loader_fuzz": lambda: fuzz_loader(2_000 if a.quick else 50_000, a.seed),
            "decoder_fuzz": lambda: fuzz_decoder(10**6 if a.quick else 10**8, a.seed),
            "schema_mismatch": mismatch,
            "malformed_files": lambda: malformed(tmp),
            "link_loss": lambda: link(tmp, a.minutes, a.quick),
            "hostile_peers": lambda: hostile(a.quick),
            "loader_time": lambda: loader_time(a.quick),
        }
        report: dict[str, Any] = {"tick_ms": sc.FAST_TICK_MS, "minutes": 0.1 if a.quick else a.minutes}
        for name, step in steps.items():
            s0 = time.monotonic()
            report[name] = step()
            report[name]["wall_s"] = time.monotonic() - s0
            print(f"{name}: {'pass' if report[name]['pass'] else 'FAIL'} ({report[name]['wall_s']:.1f} s)",
                  file=sys.stderr)
    report["wall_s"] = time.monotonic() - t0
    report["pass"] = all(v["pass"] for v in report.values() if isinstance(v, dict))
    text = json.dumps(report, indent=2, default=str)
    a.out.write_text(text + "\n")
    print(text)
    return 0 if report["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
