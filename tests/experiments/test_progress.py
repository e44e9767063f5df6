"""The progress bar of long experiment work: its ETA and the r of the last step's recording."""

from __future__ import annotations

import numpy as np
from rich.progress import TimeRemainingColumn

from syncgraph.experiments.common import Steps
from syncgraph.recording.model import from_angles


def test_steps_show_eta_and_the_last_steps_r() -> None:
    t = np.arange(5) * 0.075
    angles = np.array([[0.1 * i, 0.2 * i, 2.0, 0.3] for i in range(5)])  # two modules, L then R per module
    rec = from_angles(t, angles)
    steps = Steps("phase", 3)
    assert any(isinstance(c, TimeRemainingColumn) for c in steps._progress.columns)
    steps.advance(rec=rec)
    task = steps._progress.tasks[0]
    assert task.completed == 1
    assert task.fields["r"] == f"r_L {rec.r_left[-1]:.3f} r_R {rec.r_right[-1]:.3f}"
    steps.advance()  # a step without a recording keeps the last r shown
    assert steps._progress.tasks[0].completed == 2 and steps._progress.tasks[0].fields["r"] == task.fields["r"]
    assert Steps("quiet", 3, quiet=True)._progress is None
