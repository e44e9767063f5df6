"""The top-level ``syncgraph`` group; commands live in the sibling modules.

The command modules are imported when one of their commands runs (or when
help lists them all): the experiment commands pull in scipy and matplotlib,
which would otherwise cost every ``syncgraph record`` about a second before
it reaches the device.
"""

from __future__ import annotations

import importlib

import click

from syncgraph.errors import SyncgraphError
from syncgraph.proto.errors import ProtocolError
from syncgraph.version import __version__


# Command name -> the module (under syncgraph.cli) that defines it in its COMMANDS list.
# A test checks this table against the modules' own lists.
COMMAND_MODULES: dict[str, str] = {
    **{name: "device_cmds" for name in ("info", "push", "record", "calibrate", "flash", "start", "stop",
                                        "estop", "arm", "rearm-policy", "deactivate", "reactivate")},
    **{name: "offline_cmds" for name in ("ports", "replay", "plot")},
    **{name: "experiment_cmds" for name in ("experiment", "reproduce", "demo")},
    "network": "network_cmds",
    "topology": "topology_cmds",
}


def load_command(name: str) -> click.Command | None:
    """Import the module that defines ``name`` and return its command (None if unknown)."""
    module = COMMAND_MODULES.get(name)
    if module is None:
        return None
    mod = importlib.import_module(f"syncgraph.cli.{module}")
    commands = getattr(mod, "COMMANDS", None) or [getattr(mod, name)]
    return next((c for c in commands if c.name == name), None)


class SafeGroup(click.Group):
    """A group that turns expected failures into one-line click errors (exit status 1, no traceback),
    and imports each command's module only when the command is used."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMAND_MODULES)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        return load_command(cmd_name)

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

