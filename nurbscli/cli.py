"""The thin command-line shell: parse, load, call the core, write.

Heavy modules (numpy, scipy, matplotlib) are imported inside the commands,
so ``nurbs --help`` and ``nurbs --version`` start fast in shell pipelines.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer
from typer._click import exceptions as click_exceptions

from nurbscli import __version__
from nurbscli.errors import InputError, NurbsError

app = typer.Typer(
    name="nurbs",
    help="Trajectory compiler for robot manipulators: waypoints -> cubic NURBS -> servo setpoints -> joints -> plots.",
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        print(f"nurbs {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")] = False,
    debug: Annotated[bool, typer.Option("--debug", help="Show a full traceback on errors.")] = False,
) -> None:
    """nurbs: smooth, exact, chord-error-bounded trajectories from taught points.

    Stages compose in a pipeline, e.g.
    nurbs fit pts.csv | nurbs interpolate - --robot r.yaml | nurbs plot - -o plots/
    """


def parse_vector(text: str | None, what: str):
    """Parse 'X,Y,Z' into a 3-vector (or None)."""
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{what} {text!r} is not three numbers", expected="X,Y,Z, e.g. 1,0,0") from None
    if len(values) != 3:
        raise InputError(f"{what} {text!r} has {len(values)} components", expected="X,Y,Z")
    return values


OutOpt = Annotated[str | None, typer.Option("-o", "--output", help="Output file; '-' or omitted: stdout.")]


@app.command("fit")
def fit_command(
    waypoints: Annotated[str, typer.Argument(help="Waypoint file (.yaml or .csv), or '-' for stdin.")],
    output: OutOpt = None,
    units: Annotated[str | None, typer.Option("--units", help="Length unit of CSV coordinates (default m), e.g. mm.")] = None,
    param: Annotated[str, typer.Option("--param", help="Parametrization: chord (paper eq. 6), centripetal or uniform.")] = "chord",
    end: Annotated[str, typer.Option("--end", help="End conditions: natural (C''=0) or tangent.")] = "natural",
    start_tangent: Annotated[str | None, typer.Option("--start-tangent", help="Start direction X,Y,Z (with --end tangent).")] = None,
    end_tangent: Annotated[str | None, typer.Option("--end-tangent", help="End direction X,Y,Z (with --end tangent).")] = None,
) -> None:
    """Fit a cubic NURBS through waypoints (paper section 2.2).

    Example: nurbs fit samples/ffsr_demo.yaml -o out/curve.yaml
    """
    from nurbscli.fitting import fit_waypoints
    from nurbscli.io.curvefile import write_curve
    from nurbscli.io.waypoints import load_waypoints

    points, name = load_waypoints(waypoints, units)
    try:
        fit = fit_waypoints(
            points,
            param=param,
            end=end,
            start_tangent=parse_vector(start_tangent, "--start-tangent"),
            end_tangent=parse_vector(end_tangent, "--end-tangent"),
        )
    except InputError as exc:
        raise exc.located(file=name) from None
    write_curve(fit, output)


def _register_subapps() -> None:
    try:
        from nurbscli.cli_robot import robot_app
    except ImportError:  # pragma: no cover - only while the module is absent
        return
    app.add_typer(robot_app, name="robot")


_register_subapps()


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the app, turn every failure into one stderr line and an exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    command = typer.main.get_command(app)
    try:
        code = command.main(args=args, prog_name="nurbs", standalone_mode=False)
    except click_exceptions.UsageError as exc:
        where = exc.ctx.command_path if exc.ctx is not None else "nurbs"
        print(f"error: {where}: {_one_line(exc.format_message())} (see '{where} --help')", file=sys.stderr)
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
        print(f"error: internal error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug and report it)", file=sys.stderr)
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)
