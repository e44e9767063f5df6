"""Benchmark (not a test): update rates of the live view during a 9-module emulator run. Prints JSON.

    .venv/bin/python bench/host/bench_live_view.py [--seconds S]   (tools/bench.sh runs it with the others)

The terminal dashboard draws to a terminal-like console that discards its output; the web
view streams to one Server-Sent Events client on loopback, which counts the events it
receives. Two runs: paced at real time (what `syncgraph monitor --port emu://...` shows,
one tick every 75 ms) and unpaced (the lockstep emulator as fast as it goes, the views
capped at their default 30 updates/s).
"""
from __future__ import annotations

import argparse
import json
import os
import threading
import time
import urllib.request

from rich.console import Console

from syncgraph.live.dashboard import Dashboard
from syncgraph.live.feed import watch
from syncgraph.live.state import LiveState
from syncgraph.live.web import WebView
from syncgraph.session.device import connect
from syncgraph.topology import build_family

MODULES = 9


class SseClient(threading.Thread):
    """Reads an event stream and notes when each event arrived."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True)
        self.url = url
        self.times: list[float] = []
        self.connected = threading.Event()

    def run(self) -> None:
        with urllib.request.urlopen(self.url, timeout=30) as resp:
            self.connected.set()
            for line in resp:
                if line.startswith(b"data: "):
                    self.times.append(time.monotonic())

    def rate_hz(self) -> float | None:
        t = self.times
        return (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else None


def one_run(seconds: float, speed: float) -> dict[str, float | int | None]:
    with connect(f"emu://?modules={MODULES}", timeout_s=5.0) as dev, open(os.devnull, "w") as null:
        dev.push(build_family("phase", modules=MODULES, k=200.0, g=80.0, total=4, positive=0))
        dev.start()
        state = LiveState(source=dev.url)
        console = Console(file=null, width=120, force_terminal=True)
        with Dashboard(console) as dash, WebView(0) as web:
            client = SseClient(web.url + "events")
            client.start()
            client.connected.wait(5)

            def update(s: LiveState) -> None:
                dash.update(s)
                web.update(s)

            t0 = time.monotonic()
            watch(dev, state, update, seconds=seconds, speed=speed)
            wall = time.monotonic() - t0
            time.sleep(0.2)  # let the last events reach the client
        return {"device_s": seconds, "wall_s": round(wall, 3), "ticks": state.updates,
                "ticks_per_s": round(state.updates / wall, 2),
                "terminal_updates_per_s": _r(dash.rate_hz), "web_events_published_per_s": _r(web.rate_hz),
                "web_events_received_per_s": _r(client.rate_hz()), "web_events_received": len(client.times)}


def _r(v: float | None) -> float | None:
    return None if v is None else round(v, 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="device seconds per run")
    args = ap.parse_args()
    out = {"bench": "live_view", "modules": MODULES, "tick_ms": 75,
           "realtime": one_run(args.seconds, speed=1.0), "unpaced": one_run(args.seconds * 4, speed=0.0)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
