"""The ``syncgraph`` command line (console script ``syncgraph = syncgraph.cli:main``)."""

from __future__ import annotations

from syncgraph.cli.app import cli


def main(argv: list[str] | None = None) -> int:
    """Run the CLI. Expected failures print ``Error: <one line>`` and exit 1; usage errors exit 2."""
    try:
        cli.main(args=argv, prog_name="syncgraph")
    except SystemExit as e:
        return int(e.code or 0) if not isinstance(e.code, str) else 1
    return 0
