"""The live dashboard while ``syncgraph record --live`` records: the frame log is tapped,
and the dashboard's progress line replaces the plain progress bar."""

from __future__ import annotations

from contextlib import contextmanager
from typing import TYPE_CHECKING, Callable, Iterator

from rich.console import Console

from syncgraph.live.dashboard import Dashboard
from syncgraph.live.feed import TelemetryTap
from syncgraph.live.state import LiveState

if TYPE_CHECKING:
    from syncgraph.session.connection import FrameSink


class RecordingView:
    """A dashboard on ``console`` fed by the frames a recording logs.

    ``sink(log)`` is the frame sink to give the session instead of ``log`` (every frame
    still reaches ``log``); ``progress(label)`` shows the dashboard for the length of the
    recording and yields the ``(done, total)`` callback for ``Device.run_for``.
    """

    def __init__(self, console: Console, source: str = "", max_fps: float = 30.0) -> None:
        self.state = LiveState(source=source)
        self.dashboard = Dashboard(console, max_fps=max_fps)

    def sink(self, log: "FrameSink | None") -> TelemetryTap:
        return TelemetryTap(self.state, self.dashboard.update, inner=log)

    @contextmanager
    def progress(self, label: str) -> Iterator[Callable[[float, float], None]]:
        self.dashboard.label = label
        with self.dashboard:
            yield self.dashboard.progress
