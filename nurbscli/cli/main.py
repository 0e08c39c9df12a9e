"""The entry point: run the app, turn every failure into one stderr line and an exit code."""

from __future__ import annotations

import sys

import typer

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
    command = typer.main.get_command(build_app())
    try:
        code = command.main(args=args, prog_name="nurbs", standalone_mode=False)
    except UsageError as exc:
        where = exc.ctx.command_path if exc.ctx is not None else "nurbs"
        print(
            f"error: {where}: {_one_line(exc.format_message())} (see '{where} --help')",
            file=sys.stderr,
        )
        sys.exit(2)
    except typer.Abort:
        print("error: aborted", file=sys.stderr)
        sys.exit(130)
    except NurbsError as exc:
        if debug:
            raise
        print(f"error: {_one_line(str(exc))}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except BrokenPipeError:
        sys.stderr.close()
        sys.exit(0)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        sys.exit(130)
    except MemoryError:
        print("error: out of memory (expected a smaller job)", file=sys.stderr)
        sys.exit(1)
    except Exception as exc:  # a bug: say so in one line, traceback only with --debug
        if debug:
            raise
        print(
            f"error: internal error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug and report it)",
            file=sys.stderr,
        )
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)
