"""Start-up of `syncgraph record --port emu://...`: wall time before the first tick.

Runs the real CLI as a user would (a new process each time) and reads the
phases from what it already records, without touching the host code: the
sglog's metadata holds the time `record` began (after the interpreter
started and imported the package) and every frame after the handshake with
its host time (Unix ns). So:

    cli_start_s     process launch -> `record` begins (interpreter, imports, loading
                    the topology file)
    connect_s       -> first frame of the push (spawn the emulator, handshake)
    push_s          -> the start request (table upload and commit)
    first_tick_s    -> the first telemetry of the running device arrives (start,
                    first sim_step, the first tick of the run)
    before_first_tick_s            the sum: launch -> that telemetry
    in_record_before_first_tick_s  connect + push + first tick: what `record` itself spends

Each configuration is run `--repeats` times; the median and the minimum are
printed (the median is the figure to compare; the machine's load average is
printed too, since wall times on a busy machine are longer). The packages
that cost the CLI most to import are listed, as cli_start_s is mostly
imports.

Prints one JSON object: {"bench": "record_startup", "entries": [...]}.

Usage: .venv/bin/python bench/startup/bench_startup.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from syncgraph.proto import framing
from syncgraph.proto import generated as g
from syncgraph.recording.sglog import read_sglog

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(sys.executable).parent / "syncgraph"

# name -> (topology command, emulator URL)
CONFIGS = {
    "paper": (["phase", "--modules", "9", "--k", "300", "--g", "450", "--positive", "0"],
              "emu://?modules=9&seed=1"),
    "64x6": (["regular", "--modules", "64", "--d", "6", "--k", "300"], "emu://?modules=64&seed=1"),
}


def decoded(raw: bytes) -> framing.Frame | None:
    """The logged frame decoded, or None if it does not decode."""
    for f in framing.FrameDecoder().feed(raw):
        if isinstance(f, framing.Frame):
            return f
    return None


def is_running_telemetry(f: framing.Frame | None) -> bool:
    # Pushing a table already makes the emulator tick (a commit takes effect
    # at a tick boundary), so the first tick of the run is the first
    # telemetry that says the device is running.
    return f is not None and f.msg_id == g.Telemetry.ID and bool(f.message.state & g.StateFlag.running)


def phases(launch_ns: int, sglog: Path) -> dict[str, float]:
    meta, frames = read_sglog(sglog)
    started_ns = int(float(meta["started"]) * 1e9)
    to_device = [(f.t_ns, decoded(f.raw)) for f in frames if f.direction == 1]
    from_device = [(f.t_ns, decoded(f.raw)) for f in frames if f.direction == 0]
    if not to_device:
        raise RuntimeError(f"{sglog}: no request was logged")
    push_ns = to_device[0][0]
    start_ns = next((t for t, m in to_device if m is not None and m.msg_id == g.RunControl.ID), None)
    tick_ns = next((t for t, m in from_device if t >= (start_ns or 0) and is_running_telemetry(m)), None)
    if start_ns is None or tick_ns is None:
        raise RuntimeError(f"{sglog}: no start request or no telemetry logged")
    return {
        "cli_start_s": (started_ns - launch_ns) / 1e9,
        "connect_s": (push_ns - started_ns) / 1e9,
        "push_s": (start_ns - push_ns) / 1e9,
        "first_tick_s": (tick_ns - start_ns) / 1e9,
        "before_first_tick_s": (tick_ns - launch_ns) / 1e9,
        "in_record_before_first_tick_s": (tick_ns - started_ns) / 1e9,
    }


def run_once(tmp: Path, name: str, topology: Path, url: str, i: int) -> dict[str, float]:
    out = tmp / f"{name}_{i}"
    cmd = [str(CLI), "record", "--port", url, "--topology", str(topology), "--seconds", "0.3", "--out", str(out)]
    launch_ns = time.time_ns()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = (time.time_ns() - launch_ns) / 1e9
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {proc.stderr.strip()}")
    p = phases(launch_ns, out.with_suffix(".sglog"))
    p["whole_command_s"] = wall
    return p


def import_costs(n: int = 5) -> dict[str, object]:
    """What importing the CLI costs (python -X importtime): in all, and its heaviest third-party packages."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-c", "import syncgraph.cli"],
                          capture_output=True, text=True)
    seen: dict[str, int] = {}
    cli_us = 0
    for line in proc.stderr.splitlines():
        parts = line.split("|")
        if len(parts) != 3 or not parts[1].strip().isdigit():
            continue
        name = parts[2].strip()
        if name == "syncgraph.cli":
            cli_us = int(parts[1])
        if "." not in name and not name.startswith("_") and name != "syncgraph":
            seen[name] = max(seen.get(name, 0), int(parts[1]))
    top = sorted(seen.items(), key=lambda kv: -kv[1])[:n]
    return {"import_syncgraph_cli_s": round(cli_us / 1e6, 4),
            "heaviest": [{"package": k, "cumulative_import_s": round(us / 1e6, 4)} for k, us in top]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    if not CLI.exists():
        print(f"bench_startup: {CLI} not found: run make build first", file=sys.stderr)
        return 1
    entries = []
    with tempfile.TemporaryDirectory(prefix="sg-startup-") as d:
        tmp = Path(d)
        for name, (family, url) in CONFIGS.items():
            topo = tmp / f"{name}.toml"
            subprocess.run([str(CLI), "topology", *family, "-o", str(topo)], check=True, capture_output=True)
            runs = [run_once(tmp, name, topo, url, i) for i in range(args.repeats)]
            e: dict[str, object] = {"size": name, "url": url, "repeats": args.repeats}
            for key in runs[0]:
                vals = [r[key] for r in runs]
                e[key] = round(statistics.median(vals), 4)
                e[key[:-2] + "_min_s"] = round(min(vals), 4)
            entries.append(e)
    print(json.dumps({"bench": "record_startup", "recorded_seconds": 0.3, "cpus": os.cpu_count(),
                      "load_average_1min": round(os.getloadavg()[0], 2), "entries": entries,
                      "imports": import_costs()}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
