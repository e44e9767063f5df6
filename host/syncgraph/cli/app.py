"""The top-level ``syncgraph`` group; commands live in the sibling modules."""

from __future__ import annotations

import click

from syncgraph.cli import device_cmds, experiment_cmds, network_cmds, offline_cmds, topology_cmds
from syncgraph.errors import SyncgraphError
from syncgraph.proto.errors import ProtocolError
from syncgraph.version import __version__


class SafeGroup(click.Group):
    """A group that turns expected failures into one-line click errors (exit status 1, no traceback)."""

    def invoke(self, ctx: click.Context) -> object:
        try:
            return super().invoke(ctx)
        except (SyncgraphError, ProtocolError) as e:
            raise click.ClickException(" ".join(str(e).split())) from None
        except OSError as e:  # a file we were asked to write or read (permissions, full disk)
            what = f"{e.filename}: " if getattr(e, "filename", None) else ""
            raise click.ClickException(f"{what}{e.strerror or e}") from None


@click.group(cls=SafeGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="syncgraph")
def cli() -> None:
    """syncgraph: push synchronization graphs to a robot collective (or its emulator) and record it.

    Device commands take --port (a serial port, socket://HOST:PORT or 'emu://?modules=9');
    offline commands work on files.
    """


for _mod in (device_cmds, offline_cmds, experiment_cmds, network_cmds):
    for _cmd in _mod.COMMANDS:
        cli.add_command(_cmd)
cli.add_command(topology_cmds.topology)
