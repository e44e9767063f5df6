"""The ``syncgraph`` command line (console script ``syncgraph = syncgraph.cli:main``)."""

from __future__ import annotations

import sys

import click

from syncgraph.cli.app import cli


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; expected failures print one line and exit non-zero, without a traceback."""
    from syncgraph.errors import SyncgraphError
    from syncgraph.proto.errors import ProtocolError

    try:
        cli.main(args=argv, prog_name="syncgraph", standalone_mode=False)
    except click.exceptions.Exit as e:
        return int(e.exit_code)
    except click.ClickException as e:
        e.show()
        return e.exit_code
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        return 130
    except (SyncgraphError, ProtocolError) as e:
        click.echo(f"error: {e}", err=True)
        return 1
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
