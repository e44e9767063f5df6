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

from syncgraph.link.url_handler import register_url_handler
from syncgraph.session.device import connect
from syncgraph.version import __version__

__all__ = ["__version__", "connect"]

register_url_handler()
