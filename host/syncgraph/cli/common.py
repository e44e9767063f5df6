"""Shared CLI plumbing: one-line errors, --json output, --port, progress bars."""

from __future__ import annotations

import json
import math
import sys
from contextlib import contextmanager
from typing import Any, Callable, Iterator

import click
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
"""Exit statuses of every command; 130 is what shells report for a process ended by SIGINT."""


class CommandFailed(click.ClickException):
    """An expected failure on its way out: one line on stderr, and a JSON object on stdout under --json.

    ``kind`` is the name of the exception class that caused it (``TopologyError``, ``LinkError``,
    ``UsageError``, ``Interrupted``...), so a script can branch without parsing the message.
    """

    def __init__(self, message: str, kind: str, exit_code: int = EXIT_FAILURE) -> None:
        super().__init__(message)
        self.kind = kind
        self.exit_code = exit_code


EXTRA_MODULES = {"matplotlib": "plots", "scipy": "plots"}
"""Top-level modules that come with an optional extra of the package, and that extra's name."""


def missing_extra(e: ModuleNotFoundError) -> CommandFailed | None:
    """The failure to report when ``e`` is a module of an optional extra (None for any other module)."""
    module = (e.name or "").split(".")[0]
    extra = EXTRA_MODULES.get(module)
    if extra is None:
        return None
    return CommandFailed(f"this command needs {module}, which is not installed; install it with "
                         f"pip install 'syncgraph[{extra}]'", "MissingExtra")


out = Console(highlight=False)
err = Console(stderr=True, highlight=False)


def port_option(f: Callable) -> Callable:
    """``--port URL``: a serial path, socket://HOST:PORT or emu://?modules=N (default: auto)."""
    return click.option("--port", "port", metavar="URL", default=None, envvar="SYNCGRAPH_PORT",
                        help="serial port, socket://HOST:PORT, 'emu://?modules=9' (a one-shot emulator) or "
                             "emu://NAME (one started by `syncgraph emu start --name NAME`) "
                             "(default: $SYNCGRAPH_PORT, else the single ESP32 serial device attached)")(f)


def json_option(f: Callable) -> Callable:
    """``--json``: print machine-readable output instead of tables."""
    return click.option("--json", "as_json", is_flag=True, help="print JSON instead of text")(f)


def _clean(o: Any) -> Any:
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if hasattr(o, "item"):  # numpy scalar
        return _clean(o.item())
    return o


def emit_json(data: Any) -> None:
    """Print ``data`` as JSON on stdout (NaN becomes null)."""
    sys.stdout.write(json.dumps(_clean(data), indent=2) + "\n")


@contextmanager
def progress_bar(label: str, total: float, enabled: bool = True,
                 r_of: Callable[[], tuple[float, float] | None] | None = None
                 ) -> Iterator[Callable[[float, float], None]]:
    """A rich progress bar on stderr with its ETA; yields an update(done, total) callback.

    ``r_of`` returns the current (r_left, r_right) of the collective (None: not known yet),
    shown beside the bar while a recording runs.
    """
    if not enabled or not err.is_terminal:
        yield lambda done, tot: None
        return
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), TextColumn("{task.fields[r]}"),
                  console=err, transient=True) as p:
        task = p.add_task(label, total=total, r="")

        def update(done: float, tot: float) -> None:
            r = r_of() if r_of is not None else None
            p.update(task, completed=done, total=tot, r=f"r_L {r[0]:.3f} r_R {r[1]:.3f}" if r else "")

        yield update
