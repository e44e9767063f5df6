"""Device sessions over any transport."""

from syncgraph.session.device import Device, connect

__all__ = ["Device", "connect"]
