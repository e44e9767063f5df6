"""syncgraph host package: talk to a coordinator or the emulator, push graph
tables, record what the robots do, and run the paper's experiments.

    import syncgraph
    with syncgraph.connect("emu://?modules=9") as dev:
        dev.push("two_subgraphs.toml")
        dev.start()
        rec = dev.run_for(10.0)

Importing the package registers pyserial's ``emu://`` URL handler.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"


def connect(url: str | None = None, **kwargs: Any) -> Any:
    """Open ``url`` and handshake; see :func:`syncgraph.session.device.connect`."""
    from syncgraph.session.device import connect as _connect

    return _connect(url, **kwargs)


def _register() -> None:
    try:
        from syncgraph.link import register_url_handler
    except ImportError:  # pyserial missing: the package still imports for offline use
        return
    register_url_handler()


_register()
