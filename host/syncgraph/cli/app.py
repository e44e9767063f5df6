"""The top-level ``syncgraph`` group; commands live in the sibling modules.

The command modules are imported when one of their commands runs (or when
help lists them all): the experiment commands pull in scipy and matplotlib,
which would otherwise cost every ``syncgraph record`` about a second before
it reaches the device.
"""

from __future__ import annotations

import importlib
import json
import sys
from typing import Any, Sequence

import click

from syncgraph.cli.common import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, CommandFailed, missing_extra
from syncgraph.errors import Interrupted, SyncgraphError
from syncgraph.proto.errors import ProtocolError
from syncgraph.version import __version__


# Command name -> the module (under syncgraph.cli) that defines it in its COMMANDS list.
# A test checks this table against the modules' own lists.
COMMAND_MODULES: dict[str, str] = {
    **{name: "device_cmds" for name in ("info", "push", "record", "calibrate", "flash", "start", "stop",
                                        "estop", "arm", "rearm-policy", "deactivate", "reactivate")},
    **{name: "offline_cmds" for name in ("ports", "replay")},
    "plot": "plot_cmds",
    **{name: "experiment_cmds" for name in ("experiment", "reproduce", "demo")},
    "monitor": "monitor_cmds",
    "network": "network_cmds",
    "emu": "emu_cmds",
    "topology": "topology_cmds",
    "airtime": "airtime_cmds",
}


EXIT_CODES_HELP = ("Exit status: 0 ok, 1 failure (the message says what is wrong), 2 usage error "
                   "(unknown option, bad value), 130 interrupted (Ctrl-C). With --json a failure also "
                   'prints {"error": ..., "kind": ...} on stdout.')


def load_command(name: str) -> click.Command | None:
    """Import the module that defines ``name`` and return its command (None if unknown)."""
    module = COMMAND_MODULES.get(name)
    if module is None:
        return None
    try:
        mod = importlib.import_module(f"syncgraph.cli.{module}")
    except ModuleNotFoundError as e:
        failure = missing_extra(e)
        if failure is None:
            raise
        return _needs_extra(name, failure)
    commands = getattr(mod, "COMMANDS", None) or [getattr(mod, name)]
    cmd = next((c for c in commands if c.name == name), None)
    if cmd is not None:
        _document_exit_codes(cmd)
    return cmd


def _needs_extra(name: str, failure: CommandFailed) -> click.Command:
    """A stand-in for a command whose module needs an extra that is not installed: listed in --help
    with what to install, and failing with that message whatever arguments it is given."""

    def fail(args: tuple[str, ...]) -> None:
        raise failure

    help_text = f"(not installed: {failure.format_message().split('; ')[-1]})"
    return click.Command(name, callback=fail, help=help_text, short_help=help_text, add_help_option=False,
                         params=[click.Argument(["args"], nargs=-1, type=click.UNPROCESSED)],
                         context_settings={"ignore_unknown_options": True, "allow_extra_args": True})


def _document_exit_codes(cmd: click.Command) -> None:
    """Put the exit statuses at the foot of ``cmd``'s --help (and of its subcommands')."""
    if not cmd.epilog:
        cmd.epilog = EXIT_CODES_HELP
    for sub in getattr(cmd, "commands", {}).values():
        _document_exit_codes(sub)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _wants_json(argv: Sequence[str]) -> bool:
    """Whether ``--json`` was typed (before a ``--`` that ends option parsing).

    Read from the raw arguments rather than from the parsed command, because a usage error
    stops click before the command's options are known and that failure must be JSON too.
    """
    argv = list(argv)
    if "--" in argv:
        argv = argv[:argv.index("--")]
    return "--json" in argv


def _print_json_error(message: str, kind: str) -> None:
    sys.stdout.write(json.dumps({"error": message, "kind": kind}) + "\n")
    sys.stdout.flush()


def _as_failure(e: BaseException) -> CommandFailed:
    """Turn what a command raised into a :class:`CommandFailed` with the right exit status."""
    if isinstance(e, CommandFailed):
        return e
    if isinstance(e, Interrupted):
        return CommandFailed(_one_line(str(e)), "Interrupted", EXIT_INTERRUPTED)
    if isinstance(e, KeyboardInterrupt) or (isinstance(e, click.Abort) and isinstance(e.__cause__, KeyboardInterrupt)):
        return CommandFailed("interrupted", "Interrupted", EXIT_INTERRUPTED)
    if isinstance(e, click.Abort):
        return CommandFailed("aborted", "Aborted", EXIT_FAILURE)
    if isinstance(e, click.UsageError):
        return CommandFailed(_one_line(e.format_message()), "UsageError", EXIT_USAGE)
    if isinstance(e, click.ClickException):
        return CommandFailed(_one_line(e.format_message()), type(e).__name__, e.exit_code)
    if isinstance(e, (SyncgraphError, ProtocolError)):
        return CommandFailed(_one_line(str(e)), type(e).__name__)
    if isinstance(e, OSError):  # a file we were asked to write or read (permissions, full disk)
        what = f"{e.filename}: " if getattr(e, "filename", None) else ""
        return CommandFailed(f"{what}{e.strerror or e}", "OSError")
    raise e


class SafeGroup(click.Group):
    """The ``syncgraph`` group: expected failures become one line on stderr (no traceback) with the
    documented exit status, and under ``--json`` also a JSON object on stdout, for every command at
    once; each command's module is imported only when the command is used."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMAND_MODULES)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        return load_command(cmd_name)

    def invoke(self, ctx: click.Context) -> object:
        try:
            return super().invoke(ctx)
        except ModuleNotFoundError as e:  # a lazy import of an extra's module inside a command
            failure = missing_extra(e)
            if failure is None:
                raise
            raise failure from None
        except (SyncgraphError, ProtocolError, OSError) as e:
            raise _as_failure(e) from None

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True, **extra: Any) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        argv = list(sys.argv[1:] if args is None else args)
        try:
            code = super().main(argv, prog_name, complete_var, standalone_mode=False, **extra)
        except (click.ClickException, click.Abort, KeyboardInterrupt, SyncgraphError, ProtocolError,
                OSError) as e:
            failure = _as_failure(e)
            if failure.exit_code == EXIT_USAGE and isinstance(e, click.UsageError):
                e.show()  # click's own usage text: the command's usage line and a --help hint
            else:
                click.echo(f"Error: {failure.format_message()}", err=True)
            if _wants_json(argv):
                _print_json_error(failure.format_message(), failure.kind)
            sys.exit(failure.exit_code)
        except Exception as e:  # a bug: the traceback is wanted, and a script reading stdout still gets JSON
            if _wants_json(argv):
                _print_json_error(f"internal error: {_one_line(str(e))}", "InternalError")
            raise
        sys.exit(code if isinstance(code, int) else EXIT_OK)


@click.group(cls=SafeGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="syncgraph")
def cli() -> None:
    """syncgraph: push synchronization graphs to a robot collective (or its emulator) and record it.

    Device commands take --port (a serial port, socket://HOST:PORT, 'emu://?modules=9' for a
    one-shot emulator, or emu://NAME for one started with `syncgraph emu start`); offline
    commands work on files.

    \b
    Exit status: 0 ok, 1 failure (the message says what is wrong),
    2 usage error (unknown option, bad value), 130 interrupted (Ctrl-C).
    With --json, a failure also prints {"error": ..., "kind": ...} on stdout.
    """

