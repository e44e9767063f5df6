"""syncgraph host package: talk to a coordinator or the emulator, push graph
tables, record what the robots do, and run the paper's experiments."""

__version__ = "0.1.0"
