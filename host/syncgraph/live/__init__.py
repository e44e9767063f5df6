"""The live view: what a running collective (or a replayed recording) looks like tick by tick.

:mod:`~syncgraph.live.state` keeps the latest tick, the order parameters, each module's
state and the link counters; :mod:`~syncgraph.live.feed` fills it from a device session or
a recording; :mod:`~syncgraph.live.dashboard` draws it in the terminal and
:mod:`~syncgraph.live.web` serves it to a browser.
"""

from syncgraph.live.state import LiveState, ModuleState, module_state

__all__ = ["LiveState", "ModuleState", "module_state"]
