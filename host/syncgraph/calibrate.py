"""Calibration: measure every leg's comparator -> frequency curve and store it.

At each comparator step the device gets an edgeless table with every base equal
to that comparator, so all legs run free at the same drive; after a settling
time each leg's frequency is the slope of its unwrapped angle over device time.
A quadratic is fitted per leg over the steps where it turns, stored on the
device (calib_set) and in a host JSON file that topologies can name in
``[frequencies] calibration = "..."``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from syncgraph.errors import CalibrationError, DeviceError
from syncgraph.proto import generated as g
from syncgraph.proto.table_blob import decode_table
from syncgraph.recording.model import Recording
from syncgraph.session.device import Device
from syncgraph.topology.calibration import Calibration, Curve, fit_curve
from syncgraph.topology.model import Edge, Topology, node_index, node_name


@dataclass
class CalibrationResult:
    """Measured points and fitted curves."""

    comparators: np.ndarray      # (steps,)
    freqs_hz: np.ndarray         # (steps, nodes)
    curves: dict[str, Curve]
    failed: dict[str, str]

    def calibration(self) -> Calibration:
        """The curves as a host calibration."""
        return Calibration(dict(self.curves))

    def to_json(self) -> dict:
        """Plain data for --json and the host file."""
        d = self.calibration().to_json()
        d["points"] = {"comparators": [int(c) for c in self.comparators],
                       "freqs_hz": {node_name(i): [round(float(f), 5) for f in self.freqs_hz[:, i]]
                                    for i in range(self.freqs_hz.shape[1])}}
        d["failed"] = self.failed
        return d


def leg_frequencies(rec: Recording) -> np.ndarray:
    """Mean frequency of every leg over the recording (Hz), from unwrapped angles.

    Samples whose angle was stale (no fresh report) are left out of the fit.
    """
    if len(rec) < 3:
        raise CalibrationError(f"only {len(rec)} telemetry samples to measure from; run longer")
    out = np.full(rec.nodes, np.nan)
    stale = (rec.flags & int(g.NodeFlag.stale | g.NodeFlag.missing)) != 0
    for i in range(rec.nodes):
        ok = ~stale[:, i]
        if ok.sum() < 3:
            continue
        # Unwrap only over fresh samples so a stale repeat is not mistaken for a stop.
        phase = np.unwrap(rec.angles[ok, i])
        out[i] = np.polyfit(rec.time_s[ok], phase, 1)[0] / (2 * np.pi)
    return out


def calibrate(dev: Device, modules: int, *, steps: int = 14, cmp_min: int = 300, cmp_max: int = g.TOP,
              settle_s: float = 2.0, measure_s: float = 4.0,
              progress: Callable[[int, int], None] | None = None, store: bool = True) -> CalibrationResult:
    """Sweep the comparator and fit a curve per leg; store them on the device if ``store``.

    The previous table is read first and pushed back at the end (when one was active).
    """
    if steps < 3:
        raise CalibrationError("need at least 3 comparator steps")
    if not 0 <= cmp_min < cmp_max <= g.TOP:
        raise CalibrationError(f"sweep range {cmp_min}..{cmp_max} must satisfy 0 <= min < max <= {g.TOP}")
    previous = _active_table(dev)
    cmps = np.linspace(cmp_min, cmp_max, steps).round().astype(int)
    freqs = np.full((steps, 2 * modules), np.nan)
    try:
        for k, c in enumerate(cmps):
            dev.push(Topology(modules, tuple([int(c)] * (2 * modules)), (), None, "<calibration>"))
            if k == 0:
                _start(dev)
            dev.run_for(settle_s)
            freqs[k] = leg_frequencies(dev.run_for(measure_s))
            if progress:
                progress(k + 1, steps)
    finally:
        if previous is not None:
            try:
                dev.push(previous)
            except DeviceError:
                pass
    curves: dict[str, Curve] = {}
    failed: dict[str, str] = {}
    for i in range(2 * modules):
        try:
            curves[node_name(i)] = fit_curve(cmps, freqs[:, i])
        except CalibrationError as e:
            failed[node_name(i)] = str(e)
    result = CalibrationResult(cmps, freqs, curves, failed)
    if store:
        store_curves(dev, result)
    return result


def store_curves(dev: Device, result: CalibrationResult) -> None:
    """Write every fitted curve to the device (calib_set per leg)."""

    for name, curve in result.curves.items():
        dev.calib_set(node_index(name, g.MAX_MODULES), curve)


def _start(dev: Device) -> None:
    try:
        dev.start()
    except DeviceError as e:
        if e.status in ("estop_latched", "not_armed"):
            raise CalibrationError(f"device will not start ({e.status}); clear it with `syncgraph arm` first") from None
        raise


def _active_table(dev: Device) -> Topology | None:
    """The device's active table as a Topology, or None if it has none."""
    if not dev.info.modules and not dev.modules:
        return None
    try:
        _, blob = dev.read_table()
        t = decode_table(blob)
    except (DeviceError, Exception):  # a device without a table, or a blob we cannot parse
        return None
    return _topology_from_decoded(t)


def _topology_from_decoded(t: object) -> Topology | None:
    """Adapt table_blob.decode_table's result (object or tuple) to a Topology."""

    try:
        modules = getattr(t, "modules", None)
        if modules is None:
            modules, tick_us, bases, edges = t  # type: ignore[misc]
        else:
            tick_us, bases, edges = t.tick_period_us, t.bases, t.edges  # type: ignore[attr-defined]
        es = tuple(Edge(int(e[0]), int(e[1]), float(e[2])) if isinstance(e, tuple)
                   else Edge(int(e.src), int(e.dst), float(e.weight)) for e in edges)
        return Topology(int(modules), tuple(int(b) for b in bases), es,
                        None if not tick_us else tick_us / 1000.0, "<previous table>")
    except Exception:
        return None


def save_calibration(result: CalibrationResult, path: str | Path) -> Path:
    """Write the host calibration file (curves plus the measured points)."""

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(result.to_json(), indent=2) + "\n", encoding="utf-8")
    return p
