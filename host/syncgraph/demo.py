"""The main job: emulator, a 9-module two-subgraph topology, inter links negative then positive.

One continuous recording of ``seconds`` of device time: the first half with all
six inter links negative (out of phase, trot-like), then the same links pushed
positive (in phase, gallop-like). Writes DIR/demo.{sglog,csv,json}, DIR/demo.png
and DIR/summary.json.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from syncgraph.plots import plot_run
from syncgraph.recording.files import run_metadata, run_paths, save_run
from syncgraph.recording.model import Recording
from syncgraph.recording.sglog import SglogWriter
from syncgraph.session.device import connect
from syncgraph.topology.build import build_family

DEFAULT_URL = "emu://?modules=9&seed=1&plant=realistic&radio=realistic"


def _steady(rec: Recording, frac: float = 0.4) -> dict[str, float]:
    """Means over the last ``frac`` of a segment: r per side and |phase difference|."""
    n = len(rec)
    tail = rec.slice(int(n * (1 - frac))) if n else rec
    d = np.abs(tail.phase_difference()) if len(tail) else np.array([np.nan])
    return {"r_left": float(np.mean(tail.r_left)) if len(tail) else float("nan"),
            "r_right": float(np.mean(tail.r_right)) if len(tail) else float("nan"),
            "phase_diff_rad": float(np.angle(np.mean(np.exp(1j * d)))) if len(tail) else float("nan")}


def run_demo(out: str | Path, *, url: str = DEFAULT_URL, modules: int = 9, seconds: float = 30.0,
             k: float = 300.0, g: float = 450.0, progress: Callable[[float, float], None] | None = None
             ) -> dict[str, Any]:
    """Run the demo and return a summary (paths and steady-state numbers)."""

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = run_paths(out / "demo")
    negative = build_family("phase", modules=modules, k=k, g=g, total=6, positive=0)
    positive = build_family("phase", modules=modules, k=k, g=g, total=6, positive=6)
    half = seconds / 2
    started = time.time()
    with connect(url) as dev:
        with SglogWriter(paths["sglog"], {"url": url, "started": started, "modules": modules,
                                          "fingerprint": dev.describe()["fingerprint"]}) as log:
            dev.set_sink(log)
            dev.push(negative)
            dev.start()
            first = dev.run_for(half, keep_earlier=True, progress=(lambda d, t: progress(d, seconds)) if progress else None)
            dev.push(positive)
            second = dev.run_for(half, keep_earlier=True, progress=(lambda d, t: progress(half + d, seconds)) if progress else None)
            dev.stop()
            stats = dev.stats()
            info = dev.describe()
            dev.set_sink(None)
    rec = Recording.concat([first, second])
    summary = {"negative": _steady(first), "positive": _steady(second)}
    meta = run_metadata(topology=negative, parameters={
        "experiment": "demo", "seconds": seconds, "k": k, "g": g, "inter_links": 6,
        "switch_at_s": half, "second_topology": positive.to_dict(), "summary": summary},
        device=info, started=started, recording=rec)
    meta["device_stats"] = stats
    save_run(rec, out / "demo", meta)
    png = plot_run(rec, out / "demo.png", title=f"demo: {modules} modules, inter links negative then positive")
    result = {"out": str(out), "files": {k2: str(v) for k2, v in paths.items()} | {"png": str(png)},
              "samples": len(rec), "device_seconds": rec.duration_s(), "summary": summary}

    (out / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    return result
