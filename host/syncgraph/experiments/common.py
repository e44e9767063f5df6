"""Shared plumbing of every experiment: opening a rig from a URL, seeds, progress, output files."""

from __future__ import annotations

import csv
import json
import math
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence
from urllib.parse import parse_qsl, urlencode, urlsplit

import numpy as np
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)
from rich.table import Table

from .rig import Rig
from .session_rig import SessionRig, plant_of

DEFAULT_URL = "emu://?plant=realistic&radio=realistic"
"""Where experiments run when no --port is given: the emulator with its realistic models."""

RigFactory = Callable[[str, int, int], Rig]
_FACTORIES: dict[str, RigFactory] = {}


def register_rig_factory(scheme: str, factory: RigFactory) -> None:
    """Let ``open_rig`` build rigs for URLs of ``scheme`` (tests use it to wrap a rig that records its calls)."""
    _FACTORIES[scheme] = factory


def emulator_url(url: str, modules: int, seed: int) -> str:
    """An ``emu://`` URL with ``modules`` and ``seed`` set unless the URL already fixes them."""
    parts = urlsplit(url)
    query = dict(parse_qsl(parts.query, keep_blank_values=True))
    query.setdefault("modules", str(modules))
    query.setdefault("seed", str(seed))
    # urlunsplit would drop the "//" of an empty authority (emu://?...), which pyserial needs
    frag = f"#{parts.fragment}" if parts.fragment else ""
    return f"{parts.scheme}://{parts.netloc}{parts.path}?{urlencode(query)}{frag}"


def open_rig(url: str, modules: int, seed: int) -> Rig:
    """Connect to the collective at ``url`` for an experiment with ``modules`` modules.

    ``emu://`` URLs start an emulator with that many modules and that seed (the seed also
    draws the emulated plant's per-leg spread, i.e. the natural frequencies); any other URL
    is a real coordinator, which must drive at least ``modules`` modules.
    """
    scheme = urlsplit(url).scheme
    if scheme in _FACTORIES:
        return _FACTORIES[scheme](url, modules, seed)

    if scheme == "emu":
        return SessionRig.open(emulator_url(url, modules, seed), modules)
    return SessionRig.open(url, modules)


class Meter:
    """Adds up the device seconds an experiment ran (the benchmark reports them) and, when the
    emulator ran both laws side by side (``emu://?law-compare``), how far they ever differed."""

    def __init__(self) -> None:
        self.device_seconds = 0.0
        self.law = LawComparison()
        self.rig_settings: dict[str, Any] = {}
        self.plant: str | None = None
        """The plant the trials ran on, as the rigs report it."""

    def rig_choices(self) -> dict[str, Any]:
        """The settings the rigs chose on the device (the re-arm policy and why), for results.json "choices"."""
        return dict(self.rig_settings)

    def law_summary(self) -> dict[str, Any]:
        """``{"law_comparison": {...}}`` if any trial compared the laws, else nothing."""
        return {"law_comparison": self.law.as_dict()} if self.law.ticks else {}


@dataclass
class LawComparison:
    """Ticks computed with both the float and the integer law, and their largest difference."""

    ticks: int = 0
    ticks_differing: int = 0
    max_difference: int = 0

    def add(self, other: "LawComparison") -> None:
        self.ticks += other.ticks
        self.ticks_differing += other.ticks_differing
        self.max_difference = max(self.max_difference, other.max_difference)

    def as_dict(self) -> dict[str, int]:
        return {"ticks": self.ticks, "ticks_differing": self.ticks_differing,
                "max_difference_counts": self.max_difference}

    @classmethod
    def from_stats(cls, stats: dict[str, int]) -> "LawComparison":
        return cls(stats.get("law_compare_ticks", 0), stats.get("law_compare_differing", 0),
                   stats.get("law_compare_max_diff", 0))


@contextmanager
def rig_for(url: str, modules: int, seed: int, meter: Meter | None = None) -> Iterator[Rig]:
    """Open a rig for one trial and close it afterwards, adding its device time to ``meter``."""
    rig = open_rig(url, modules, seed)
    try:
        yield rig
    finally:
        if meter is not None:
            meter.device_seconds += float(getattr(rig, "device_seconds", 0.0))
            meter.plant = str(getattr(rig, "plant", plant_of(url)))
            meter.rig_settings.update(getattr(rig, "choices", {}))
            read = getattr(rig, "device_stats", None)
            if read is not None:
                meter.law.add(LawComparison.from_stats(read()))
        rig.close()


def with_query(url: str, **options: Any) -> str:
    """``url`` with these query options set (replacing any given), e.g. ``plant="ideal"``."""
    parts = urlsplit(url)
    query = dict(parse_qsl(parts.query, keep_blank_values=True))
    query.update({k.replace("_", "-"): str(v) for k, v in options.items()})
    frag = f"#{parts.fragment}" if parts.fragment else ""
    return f"{parts.scheme}://{parts.netloc}{parts.path}?{urlencode(query)}{frag}"


def header(name: str, protocol: Mapping[str, Any], trials: int, trials_reason: str, url: str, seed: int,
           quick: bool, meter: "Meter") -> dict[str, Any]:
    """The keys every results.json starts with: the protocol, the trial count behind each headline
    number and why, the plant, and the run's bookkeeping."""
    return {"experiment": name, "protocol": dict(protocol), "trials": trials, "trials_reason": trials_reason,
            "plant": meter.plant or plant_of(url), "quick": quick, "seed": seed, "device": url,
            "device_seconds": meter.device_seconds, "choices": meter.rig_choices(), "sensitivity": [],
            "sensitivity_note": "filled by syncgraph reproduce; syncgraph experiment NAME --vary PARAM=... writes "
                                "one entry to OUT/sensitivity.json", **meter.law_summary()}


def trial_seed(seed: int, *parts: int) -> int:
    """A reproducible 31-bit seed for one trial, distinct for every (seed, parts) combination."""
    ss = np.random.SeedSequence([int(seed), *[int(p) for p in parts]])
    return int(ss.generate_state(1, dtype=np.uint32)[0] & 0x7FFFFFFF)


def jsonable(x: Any) -> Any:
    """Plain JSON data from numpy values; NaN and infinities become null."""
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        f = float(x)
        return f if math.isfinite(f) else None
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def write_results(out_dir: Path, results: Mapping[str, Any]) -> Path:
    """Write ``out_dir/results.json`` (creating the folder) and return its path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "results.json"
    path.write_text(json.dumps(jsonable(results), indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return path


def write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> Path:
    """Write a CSV table with a header row."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in rows:
            w.writerow(["" if v is None else (f"{v:.6g}" if isinstance(v, float) else v) for v in jsonable(list(row))])
    return path


def console() -> Console:
    return Console(stderr=False, highlight=False)


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]], quiet: bool = False) -> None:
    """The short summary every experiment prints."""
    if quiet:
        return
    t = Table(title=title)
    for c in columns:
        t.add_column(c)
    for r in rows:
        t.add_row(*[_fmt(v) for v in r])
    console().print(t)


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, (float, np.floating)):
        return "nan" if not math.isfinite(float(v)) else f"{float(v):.3g}"
    return str(v)


class Steps:
    """Progress over a known number of steps: a rich bar with its ETA and the r of the last
    step's recording, or nothing when quiet."""

    def __init__(self, description: str, total: int, quiet: bool = False) -> None:
        self._progress: Progress | None = None
        self._task = None
        if not quiet:
            self._progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                      TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                                      TextColumn("{task.fields[r]}"), transient=True)
            self._task = self._progress.add_task(description, total=total, r="")

    def __enter__(self) -> "Steps":
        if self._progress is not None:
            self._progress.start()
        return self

    def advance(self, n: int = 1, rec: Any = None) -> None:
        """``n`` steps done; ``rec`` (a Recording), if given, is the last one measured: its final r is shown."""
        if self._progress is not None:
            self._progress.advance(self._task, n)
            if rec is not None and len(rec):
                self._progress.update(self._task, r=f"r_L {float(rec.r_left[-1]):.3f} r_R {float(rec.r_right[-1]):.3f}")

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.stop()
