"""The terminal dashboard: a rich view of a :class:`~syncgraph.live.state.LiveState`.

:func:`render` draws one snapshot (so a test can print it to a recording Console and read
the numbers back); :class:`Dashboard` keeps it on screen with rich's Live display, redrawn
after every tick up to ``max_fps`` times a second, with a progress line for long work.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

from rich.console import Console
from rich.live import Live
from rich.text import Text

from syncgraph.live.state import LiveState

STATE_STYLES = {"armed": "green", "stale": "yellow", "missing": "red", "failsafe": "red", "estop": "bold red",
                "deactivated": "dim", "stopped": "blue", None: "dim"}

CIRCLE_COLS, CIRCLE_ROWS = 31, 15
"""Size of the phase circle in characters (a cell is about twice as tall as wide)."""


def _num(v: Any, fmt: str = ".3f") -> str:
    return "-" if v is None else format(v, fmt)


def phase_circle(snap: dict[str, Any], cols: int = CIRCLE_COLS, rows: int = CIRCLE_ROWS) -> list[Text]:
    """Every leg's angle on the unit circle (L left legs, R right legs, * both), and the
    two mean fields r e^{i psi} as l and r inside it; angle 0 points right, counter-clockwise.
    One Text per row, each ``cols`` wide."""
    grid = [[" "] * cols for _ in range(rows)]
    style = [[""] * cols for _ in range(rows)]
    cx, cy = (cols - 1) / 2, (rows - 1) / 2

    def put(angle: float, radius: float, ch: str, st: str) -> None:
        x = int(round(cx + radius * cx * math.cos(angle)))
        y = int(round(cy - radius * cy * math.sin(angle)))
        if grid[y][x] not in (" ", "·") and grid[y][x] != ch:
            ch, st = "*", "bold magenta"
        grid[y][x], style[y][x] = ch, st

    for k in range(4 * cols):
        put(2 * math.pi * k / (4 * cols), 1.0, "·", "dim")
    grid[int(cy)][int(cx)], style[int(cy)][int(cx)] = "+", "dim"
    for row in snap["module_table"]:
        if row["state"] == "deactivated":
            continue
        if row["theta_L"] is not None:
            put(row["theta_L"], 1.0, "L", "cyan")
        if row["theta_R"] is not None:
            put(row["theta_R"], 1.0, "R", "yellow")
    for side, ch, st in (("left", "l", "bold cyan"), ("right", "r", "bold yellow")):
        r, psi = snap[f"r_{side}"], snap[f"psi_{side}"]
        if r is not None and psi is not None:
            put(psi, max(0.0, min(1.0, r)) * 0.85, ch, st)
    lines = []
    for y in range(rows):
        line, x = Text(), 0
        while x < cols:  # one span per run of equal style: far fewer spans to draw than cells
            end = x
            while end < cols and style[y][end] == style[y][x]:
                end += 1
            line.append("".join(grid[y][x:end]), style=style[y][x] or None)
            x = end
        lines.append(line)
    return lines


def _bar(r: float | None, width: int = 20) -> str:
    if r is None:
        return ""
    full = int(round(max(0.0, min(1.0, r)) * width))
    return "█" * full + "░" * (width - full)


def _row(label: str, value: str, rest: str = "", rest_style: str | None = None) -> Text:
    line = Text(f"{label:<10}", style="bold")
    line.append(f" {value:>5} ")
    line.append(rest, style=rest_style)
    return line


def order_lines(snap: dict[str, Any]) -> list[Text]:
    """r_L, r_R, |psi_L - psi_R| and the radio loss."""
    d, loss = snap["psi_diff"], snap["radio_loss"]
    return [
        _row("r_L", _num(snap["r_left"]), _bar(snap["r_left"]), "cyan"),
        _row("r_R", _num(snap["r_right"]), _bar(snap["r_right"]), "yellow"),
        _row("|ψL−ψR|", _num(d), "rad" + (f" ({math.degrees(d):.1f}°)" if d is not None else "")),
        _row("radio loss", "-" if loss is None else f"{100 * loss:.1f}", "% stale, last 40 ticks"),
    ]


_ALWAYS = ("ticks", "ticks_missed", "device_resets", "link_gaps")


def link_line(counters: dict[str, int]) -> str:
    """The counters that are always shown, then only the error counters that are not 0."""
    shown = [f"{k} {counters[k]}" for k in _ALWAYS if k in counters]
    errors = [f"{k} {v}" for k, v in counters.items() if k not in _ALWAYS and v]
    read = any(k not in _ALWAYS for k in counters)
    return ", ".join(shown + (errors or (["no serial or radio errors"] if read else [])))


def module_lines(snap: dict[str, Any]) -> list[Text]:
    """One row per module: its state, both legs' angles and comparators."""
    lines = [Text(f"{'module':>6} {'state':<11} {'θL rad':>6} {'θR rad':>6} {'cmpL':>4} {'cmpR':>4}", style="bold")]
    for row in snap["module_table"]:
        line = Text(f"{row['module']:>6} ")
        line.append(f"{row['state'] or '-':<11}", style=STATE_STYLES.get(row["state"], ""))
        line.append(f" {_num(row['theta_L']):>6} {_num(row['theta_R']):>6} {row['cmp_L']:>4} {row['cmp_R']:>4}")
        lines.append(line)
    return lines


def header(snap: dict[str, Any]) -> Text:
    run = ", ".join(snap["run"]) or "not running"
    where = f"{snap['source']} · " if snap["source"] else ""
    tick = "-" if snap["tick"] is None else str(snap["tick"])
    time_s = "-" if snap["time_s"] is None else f"{snap['time_s']:.2f} s"
    done = " · finished" if snap["finished"] else ""
    return Text(f"syncgraph live · {where}tick {tick} · device time {time_s} · {run}{done}", style="bold")


def render(snap: dict[str, Any], progress: str | None = None) -> Text:
    """The whole dashboard for one snapshot (``LiveState.snapshot()``), laid out here line by line:
    rich's table layout costs tens of milliseconds a frame, more than a tick leaves."""
    circle = phase_circle(snap)
    width = (len(circle[0]) if circle else 0) + 2  # a space either side inside the frame
    left = [Text("╭" + " phases ".center(width, "─") + "╮", style="dim")]
    left += [Text("│ ", style="dim") + line + Text(" │", style="dim") for line in circle]
    left.append(Text("╰" + "─" * width + "╯", style="dim"))
    right = order_lines(snap) + [Text("")] + module_lines(snap)
    out = header(snap)
    for i in range(max(len(left), len(right))):
        out.append("\n")
        out.append_text(left[i] if i < len(left) else Text(" " * (width + 2)))
        if i < len(right):
            out.append("  ")
            out.append_text(right[i])
    out.append("\nlink  " + link_line(snap["counters"]))
    if progress:
        out.append("\n" + progress)
    return out


def progress_line(label: str, done: float, total: float, elapsed_s: float, r_left: float | None,
                  r_right: float | None) -> str:
    """``recording 4.0/10.0 s  40%  elapsed 0:00:02  ETA 0:00:03  r_L 0.873 r_R 0.912``."""
    frac = done / total if total > 0 else 1.0
    eta = elapsed_s * (total - done) / done if done > 0 else None
    return (f"{label} {done:.1f}/{total:.1f} s  {100 * frac:3.0f}%  elapsed {_clock(elapsed_s)}  "
            f"ETA {'-:--:--' if eta is None else _clock(eta)}  r_L {_num(r_left)} r_R {_num(r_right)}")


def _clock(s: float) -> str:
    s = int(round(max(0.0, s)))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Dashboard:
    """The dashboard on ``console``, redrawn after new ticks at most ``max_fps`` times a second.

    Use as a context manager; pass :meth:`update` to the feeders and :meth:`progress` to
    ``Device.run_for``. ``draws`` counts the redraws that new ticks caused (the view's update rate).
    """

    def __init__(self, console: Console, max_fps: float = 30.0, label: str = "",
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.console = console
        self.min_interval_s = 1.0 / max_fps if max_fps > 0 else 0.0
        self.label = label
        self.clock = clock
        self.draws = 0
        self._first_draw = self._last_draw = -math.inf
        self._started = clock()
        self._progress: tuple[float, float] | None = None
        self._state: LiveState | None = None
        self._live = Live(console=console, auto_refresh=False, transient=False)

    def __enter__(self) -> "Dashboard":
        self._started = self.clock()
        self._live.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._state is not None:
            self._draw(self._state)  # the last tick stays on screen
        self._live.__exit__(None, None, None)

    def update(self, state: LiveState) -> None:
        """Redraw if the last redraw is at least 1/max_fps old."""
        self._state = state
        now = self.clock()
        if now - self._last_draw >= self.min_interval_s:
            if not self.draws:
                self._first_draw = now
            self._last_draw = now
            self.draws += 1
            self._draw(state)

    def progress(self, done: float, total: float) -> None:
        """The ``(done, total)`` callback of long work: shown with its ETA and the current r."""
        self._progress = (done, total)
        if self._state is not None:
            self.update(self._state)

    def _draw(self, state: LiveState) -> None:
        snap = state.snapshot()
        line = None
        if self._progress is not None:
            line = progress_line(self.label or "progress", *self._progress, self.clock() - self._started,
                                 snap["r_left"], snap["r_right"])
        self._live.update(render(snap, line), refresh=True)

    @property
    def rate_hz(self) -> float | None:
        """Redraws per second between the first and the last one (None: fewer than two)."""
        span = self._last_draw - self._first_draw
        return (self.draws - 1) / span if self.draws > 1 and span > 0 else None
