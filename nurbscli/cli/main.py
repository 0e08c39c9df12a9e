"""The entry point: run the app, turn every failure into one stderr line and an exit code.

The command is invoked directly (``make_context`` and ``invoke``), not through
click's ``main``: that one turns a broken pipe into exit 1 and Ctrl-C into an
empty line before this module sees them. Here a broken pipe on stdout is a
quiet exit 0 whatever the output's size, and SIGINT, SIGTERM and SIGHUP are
handled by :mod:`nurbscli.cli.signals` (temporaries removed, exit 130/143/129).
"""

from __future__ import annotations

import os
import sys

import typer

from nurbscli.cli.signals import handled_signals
from nurbscli.errors import NurbsError

# click's UsageError, reached through typer's public BadParameter (its subclass):
# typer < 0.26 raises click's own exceptions, typer >= 0.26 those of the click it
# vendors privately, and neither exports UsageError, so naming the base class of
# what typer exports is the one route that works on both without a private import.
UsageError = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the app, turn every failure into one stderr line and an exit code."""
    from nurbscli.cli.app import build_app

    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    with handled_signals():
        code = _run(typer.main.get_command(build_app()), args, debug)
    sys.exit(code)


def _invoke(command, args: list[str]) -> int:
    """Parse and run the command; stdout flushed inside, so a closed pipe shows here."""
    try:
        with command.make_context("nurbs", args) as ctx:
            code = command.invoke(ctx)
    except typer.Exit as exc:  # --help, --version, ctx.exit()
        code = exc.exit_code
    except EOFError:
        raise typer.Abort() from None
    if sys.stdout is not None:  # None: started with stdout closed (>&-)
        sys.stdout.flush()
    return code if isinstance(code, int) else 0


def _run(command, args: list[str], debug: bool) -> int:
    """Run the command; every failure becomes one ``error:`` line and its exit code."""
    try:
        return _invoke(command, args)
    except UsageError as exc:
        where = exc.ctx.command_path if exc.ctx is not None else "nurbs"
        _error(f"{where}: {_one_line(exc.format_message())} (see '{where} --help')")
        return 2
    except typer.Abort:
        _error("aborted")
        return 130
    except NurbsError as exc:
        if debug:
            raise
        _error(_one_line(str(exc)))
        return exc.exit_code
    except BrokenPipeError:  # the reader of stdout went away: nothing to say
        _quiet_stdout()
        return 0
    except KeyboardInterrupt:  # only where the signal handlers could not be installed
        _error("interrupted")
        return 130
    except MemoryError:
        _error("out of memory (expected a smaller job)")
        return 1
    except Exception as exc:  # a bug: say so in one line, traceback only with --debug
        if debug:
            raise
        _error(
            f"internal error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug and report it)"
        )
        return 1


def _error(text: str) -> None:
    print(f"error: {text}", file=sys.stderr)


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's flush at exit has nowhere to fail."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no file under it (captured in tests)
        return
    try:
        null = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        return
    try:
        os.dup2(null, fd)
    finally:
        os.close(null)
