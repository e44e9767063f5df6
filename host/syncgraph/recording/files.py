"""RUN.csv and RUN.json: the human- and spreadsheet-readable side of a recording.

RUN.csv columns: ``time_s,tick,segment,theta_L0..theta_L{N-1},theta_R0..theta_R{N-1},
cmp_L0..cmp_R{N-1},active_L0..active_R{N-1}`` (left subgraph, then right; angles
in radians in [0, 2*pi); active is 0/1). ``time_s`` and ``tick`` only increase
over the whole run, also across a device reset; ``segment`` counts the link gaps
before the row (see syncgraph.recording.model). RUN.json holds the topology
(canonical form), run parameters, device info, host version, start time and
``gaps``: every link loss during the run (when it was lost and back, the device's
ticks either side, what was restored, the offsets carried into the time axis;
see syncgraph.session.reconnect).
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from syncgraph.errors import RunExistsError
from syncgraph.proto import generated as g
from syncgraph.recording.model import Recording
from syncgraph.version import __version__

FORMAT = "syncgraph-run-1"


def run_paths(run: str | Path) -> dict[str, Path]:
    """The three files of run ``run`` (a path without extension)."""
    base = Path(run)
    if base.suffix in (".sglog", ".csv", ".json"):
        base = base.with_suffix("")
    return {ext: base.with_name(base.name + "." + ext) for ext in ("sglog", "csv", "json")}


def refuse_existing_run(paths: dict[str, Path], force: bool = False) -> None:
    """Raise RunExistsError if any file of the run exists, unless ``force``.

    A new recording replaces all three files; a half-replaced run (new CSV beside an old log)
    would be worse than either, so any one of them existing is enough to refuse.
    """
    existing = [str(p) for p in paths.values() if p.exists()]
    if existing and not force:
        raise RunExistsError(f"run already exists: {', '.join(existing)}; choose another --out, "
                             "or pass --force to replace it")


def csv_columns(modules: int) -> list[str]:
    """Column names of RUN.csv for ``modules`` modules."""
    names = [f"L{m}" for m in range(modules)] + [f"R{m}" for m in range(modules)]
    return (["time_s", "tick", "segment"] + [f"theta_{n}" for n in names] + [f"cmp_{n}" for n in names]
            + [f"active_{n}" for n in names])


def _grouped(a: np.ndarray) -> np.ndarray:
    """Wire order (L0 R0 L1 R1 ...) -> grouped order (L0 L1 ... R0 R1 ...)."""
    return np.concatenate([a[:, 0::2], a[:, 1::2]], axis=1)


def write_csv(rec: Recording, path: str | Path) -> None:
    """Write the per-tick table (to a temporary file renamed at the end, so a reader, or an
    interrupted write, never sees half a table under the run's name)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(csv_columns(rec.modules))
        ang, cmp_, act = _grouped(rec.angles), _grouped(rec.comparators), _grouped(rec.active.astype(np.uint8))
        for i in range(len(rec)):
            w.writerow([f"{rec.time_s[i]:.6f}", int(rec.tick[i]), int(rec.segment[i])] + [f"{x:.6f}" for x in ang[i]]
                       + [int(x) for x in cmp_[i]] + [int(x) for x in act[i]])
    tmp.replace(path)


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read RUN.csv back as one array per column."""
    with open(path, newline="", encoding="utf-8") as f:
        r = csv.reader(f)
        head = next(r)
        rows = [list(map(float, row)) for row in r]
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(head))
    return {h: data[:, i] for i, h in enumerate(head)}


def run_summary(rec: Recording) -> str:
    """``N ticks (T s device time, P ms a tick)``, T being N tick periods, plus the span and the gaps
    when the link was lost: the counts a reader can check against each other."""
    period_s = rec.tick_period_s()
    text = f"{len(rec)} ticks ({rec.telemetry_s():.2f} s device time, {period_s * 1000:g} ms a tick)"
    if rec.gaps:
        lost = rec.duration_s() - max(0, len(rec) - 1) * period_s
        text += (f" over {rec.duration_s():.2f} s with {len(rec.gaps)} link gap{'s' if len(rec.gaps) != 1 else ''}"
                 f" ({max(0.0, lost):.2f} s without telemetry)")
    return text


def run_metadata(*, topology: Any = None, parameters: dict[str, Any] | None = None,
                 device: dict[str, Any] | None = None, started: float | None = None,
                 recording: Recording | None = None, status: str = "complete") -> dict[str, Any]:
    """The contents of RUN.json."""
    t0 = time.time() if started is None else started
    meta: dict[str, Any] = {
        "format": FORMAT,
        "host_version": __version__,
        "protocol_version": g.PROTOCOL_VERSION,
        "fingerprint": f"0x{g.FINGERPRINT:08X}",
        "start_time": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(t0)),
        "start_unix_s": t0,
        "status": status,
        "parameters": parameters or {},
        "device": device or {},
        "topology": topology.to_dict() if hasattr(topology, "to_dict") else topology,
    }
    if recording is not None:
        meta["samples"] = len(recording)
        meta["modules"] = recording.modules
        meta["device_seconds"] = recording.telemetry_s()
        meta["span_seconds"] = recording.duration_s()
        meta["tick_period_s"] = recording.tick_period_s()
        meta["segments"] = int(recording.segment[-1]) + 1 if len(recording) else 0
        meta["learner_events"] = recording.learner_events
        meta["logs"] = recording.logs
        meta["gaps"] = recording.gaps
    return meta


def write_json(meta: dict[str, Any], path: str | Path) -> None:
    """Write RUN.json."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(meta, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    tmp.replace(path)


def save_run(rec: Recording, run: str | Path, meta: dict[str, Any]) -> dict[str, Path]:
    """Write RUN.csv and RUN.json next to RUN.sglog; return the paths."""
    paths = run_paths(run)
    paths["csv"].parent.mkdir(parents=True, exist_ok=True)
    write_csv(rec, paths["csv"])
    write_json(meta, paths["json"])
    return paths
