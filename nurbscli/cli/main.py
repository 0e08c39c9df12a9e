"""The thin command-line shell: parse, load, call the core, write.

Heavy modules (numpy, scipy, matplotlib) are imported inside the commands,
so ``nurbs --help`` and ``nurbs --version`` start fast in shell pipelines.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from nurbscli import __version__
from nurbscli.errors import InputError, NurbsError, warn
from nurbscli.units import parse_quantity

# click's UsageError, reached through typer's public BadParameter (its subclass):
# typer < 0.26 raises click's own exceptions, typer >= 0.26 those of the click it
# vendors privately, and neither exports UsageError, so naming the base class of
# what typer exports is the one route that works on both without a private import.
UsageError = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError")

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
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
    debug: Annotated[
        bool, typer.Option("--debug", help="Show a full traceback on errors.")
    ] = False,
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
        raise InputError(
            f"{what} {text!r} is not three numbers", expected="X,Y,Z, e.g. 1,0,0"
        ) from None
    if len(values) != 3:
        raise InputError(f"{what} {text!r} has {len(values)} components", expected="X,Y,Z")
    return values


OutOpt = Annotated[
    str | None,
    typer.Option("-o", "--output", metavar="PATH", help="Output file; '-' or omitted: stdout."),
]


@app.command("fit", short_help="Waypoints (YAML/CSV) to a cubic NURBS curve file.")
def fit_command(
    waypoints: Annotated[
        str,
        typer.Argument(
            metavar="WAYPOINTS", help="Waypoint file (.yaml or .csv), or '-' for stdin."
        ),
    ],
    output: OutOpt = None,
    units: Annotated[
        str | None,
        typer.Option(
            "--units",
            metavar="UNIT",
            help="Length unit of the coordinates (default m), e.g. mm; a YAML file's own units key must agree.",
        ),
    ] = None,
    param: Annotated[
        str,
        typer.Option(
            "--param",
            metavar="chord|centripetal|uniform",
            help="Parametrization: chord (paper eq. 6), centripetal or uniform.",
        ),
    ] = "chord",
    end: Annotated[
        str,
        typer.Option(
            "--end", metavar="natural|tangent", help="End conditions: natural (C''=0) or tangent."
        ),
    ] = "natural",
    start_tangent: Annotated[
        str | None,
        typer.Option(
            "--start-tangent", metavar="X,Y,Z", help="Start direction X,Y,Z (with --end tangent)."
        ),
    ] = None,
    end_tangent: Annotated[
        str | None,
        typer.Option(
            "--end-tangent", metavar="X,Y,Z", help="End direction X,Y,Z (with --end tangent)."
        ),
    ] = None,
) -> None:
    """Fit a cubic NURBS through waypoints (paper section 2.2).

    Example: nurbs fit samples/ffsr_demo.yaml -o out/curve.yaml
    """
    # options first: their errors name the option, and stdin is not read in vain
    if param not in ("chord", "centripetal", "uniform"):
        raise InputError(
            f"unknown parametrization --param {param!r}", expected="chord, centripetal or uniform"
        )
    if end not in ("natural", "tangent"):
        raise InputError(f"unknown end condition --end {end!r}", expected="natural or tangent")
    t0 = parse_vector(start_tangent, "--start-tangent")
    t1 = parse_vector(end_tangent, "--end-tangent")
    if end != "tangent" and (t0 is not None or t1 is not None):
        raise InputError(
            "--start-tangent/--end-tangent given without --end tangent", expected="--end tangent"
        )
    from nurbscli.io.waypoint_file import load_waypoints

    points, name = load_waypoints(waypoints, units)
    from nurbscli.curve.fitting import fit_waypoints
    from nurbscli.io.curve_file import write_curve

    try:
        fit = fit_waypoints(points, param=param, end=end, start_tangent=t0, end_tangent=t1)
    except InputError as exc:
        raise exc.located(file=name) from None
    if waypoints != "-":
        from dataclasses import replace
        from pathlib import Path

        fit = replace(fit, name=Path(waypoints).stem)
    write_curve(fit, output)


@app.command("interpolate", short_help="A curve to servo setpoints (CSV), joints with --robot.")
def interpolate_command(
    curve: Annotated[
        str, typer.Argument(metavar="CURVE", help="Curve file from 'nurbs fit', or '-' for stdin.")
    ],
    output: OutOpt = None,
    period: Annotated[
        str, typer.Option("--period", metavar="TIME", help="Servo period T, e.g. 2ms.")
    ] = "2ms",
    tol: Annotated[
        str, typer.Option("--tol", metavar="LENGTH", help="Chord tolerance, e.g. 2um.")
    ] = "2um",
    vmax: Annotated[
        str, typer.Option("--vmax", metavar="SPEED", help="Path speed limit, e.g. 500mm/s.")
    ] = "500mm/s",
    amax: Annotated[
        str | None,
        typer.Option(
            "--amax",
            metavar="ACCEL",
            help="Bound on |tool acceleration| (tangential and centripetal), e.g. 5m/s^2. Off unless given.",
        ),
    ] = None,
    jmax: Annotated[
        str | None,
        typer.Option(
            "--jmax",
            metavar="JERK",
            help="Bound on the tangential jerk, e.g. 200m/s^3; needs --amax.",
        ),
    ] = None,
    scheduler: Annotated[
        str,
        typer.Option(
            "--scheduler",
            metavar="lookahead|paper",
            help="lookahead (default: time-optimal, chord error guaranteed) or paper (the seed paper's baseline).",
        ),
    ] = "lookahead",
    no_adapt: Annotated[
        bool,
        typer.Option("--no-adapt", help="Paper scheduler at constant feed (Fig. 7's comparison)."),
    ] = False,
    vstep: Annotated[
        str | None,
        typer.Option(
            "--vstep",
            metavar="SPEED",
            help="Paper scheduler's velocity decrement (default 1% of vmax).",
        ),
    ] = None,
    robot: Annotated[
        str | None,
        typer.Option(
            "--robot",
            metavar="ROBOT",
            help="Robot file (D-H): add joint setpoints and honour joint limits.",
        ),
    ] = None,
    joint_limits: Annotated[
        str,
        typer.Option(
            "--joint-limits",
            metavar="slow|error",
            help="slow (lower the feed where a joint needs it) or error (exit 1 at the first violation).",
        ),
    ] = "slow",
    summary: Annotated[
        str | None,
        typer.Option("--summary", metavar="FILE", help="Write the summary as JSON to this file."),
    ] = None,
    name: Annotated[
        str | None,
        typer.Option(
            "--name", metavar="NAME", help="Job name written into the metadata (titles of plots)."
        ),
    ] = None,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No summary line on stderr.")
    ] = False,
) -> None:
    """Sample the curve at the servo period with an adaptive feed (paper sections 2.3, 3).

    Example: nurbs fit pts.csv | nurbs interpolate - --amax 5m/s^2 --jmax 200m/s^3 > sp.csv
    """
    import json
    from pathlib import Path

    from nurbscli.io.atomic import write_text
    from nurbscli.io.curve_file import load_curve
    from nurbscli.io.setpoint_csv import write_setpoints
    from nurbscli.job.interpolation import interpolate, parse_limits
    from nurbscli.job.summary import human_line

    limits = parse_limits(period=period, tol=tol, vmax=vmax, amax=amax, jmax=jmax)
    vstep_value = (
        None if vstep is None else parse_quantity(vstep, "speed", what="--vstep", positive=True)
    )
    if joint_limits not in ("slow", "error"):
        raise InputError(f"--joint-limits {joint_limits!r}", expected="slow or error")
    if robot is None and joint_limits != "slow":
        raise InputError("--joint-limits without --robot", expected="--robot ROBOT.yaml")
    from nurbscli.job.interpolation import check_scheduler_options

    check_scheduler_options(scheduler, limits, adapt=not no_adapt, vstep=vstep_value)
    fit = load_curve(curve)
    robot_model = None
    if robot is not None:
        from nurbscli.io.robot_file import load_robot

        robot_model = load_robot(robot)
    job = name or fit.name or (Path(curve).stem if curve != "-" else "stdin")
    result = interpolate(
        fit,
        limits,
        scheduler=scheduler,
        adapt=not no_adapt,
        vstep=vstep_value,
        source=curve,
        name=job,
        robot=robot_model,
        joint_limits=joint_limits,
    )
    if summary is not None:
        write_text(summary, json.dumps(result.summary, indent=2) + "\n")
    write_setpoints(output, result.setpoints, result.meta)
    if not quiet:
        print(human_line(result.summary), file=sys.stderr)
    over = result.summary["chord_error_over_tol"]
    if scheduler == "paper" and over:
        warn(
            f"the paper's rule let the TRUE chord error exceed tol on {over} segments "
            f"(up to {result.summary['max_chord_error'] * 1e6:.3f} um): it estimates the error "
            "from the curvature at the current point only; the look-ahead scheduler guarantees it"
        )


@app.command("plot", short_help="Setpoints to PNG/SVG plots: path, chord error, feed, joints.")
def plot_command(
    setpoints: Annotated[
        str,
        typer.Argument(
            metavar="SETPOINTS", help="Setpoint CSV from 'nurbs interpolate', or '-' for stdin."
        ),
    ],
    output: Annotated[
        str | None,
        typer.Option(
            "-o",
            "--output",
            metavar="PATH",
            help="Folder for the plots (default: plots/ beside the input, ./plots for stdin).",
        ),
    ] = None,
    fmt: Annotated[str, typer.Option("--format", metavar="png|svg", help="png or svg.")] = "png",
    dpi: Annotated[
        int,
        typer.Option("--dpi", metavar="N", help="Resolution; at 100 each figure is 1100x650 px."),
    ] = 100,
    compare: Annotated[
        str | None,
        typer.Option(
            "--compare",
            metavar="CSV",
            help="A constant-feed setpoint CSV to draw beside the chord error (Fig. 7).",
        ),
    ] = None,
) -> None:
    """Draw the path, chord error, feed and joints as headless PNG (or SVG) plots.

    Example: nurbs fit w.csv | nurbs interpolate - --robot r.yaml | nurbs plot - -o plots/
    """
    from nurbscli.io.setpoint_csv import read_setpoints
    from nurbscli.plotting import default_plot_dir, render_plots

    columns, meta = read_setpoints(setpoints)
    comparison = read_setpoints(compare)[0] if compare is not None else None
    out = output if output is not None else default_plot_dir(setpoints)
    for path in render_plots(columns, meta, out, fmt=fmt, dpi=dpi, comparison=comparison):
        print(path, file=sys.stderr)


@app.command("run", short_help="A job file to curve, setpoints, summary and plots.")
def run_command(
    job: Annotated[
        str,
        typer.Argument(
            metavar="JOB", help="A job file (YAML), or a waypoint file with --robot and options."
        ),
    ],
    output: Annotated[
        str | None,
        typer.Option("-o", "--output", metavar="PATH", help="Output folder (default out/<name>/)."),
    ] = None,
    robot: Annotated[
        str | None,
        typer.Option("--robot", metavar="ROBOT", help="Robot file (overrides the job's)."),
    ] = None,
    name: Annotated[
        str | None,
        typer.Option("--name", metavar="NAME", help="Job name (default: the file's stem)."),
    ] = None,
    period: Annotated[
        str | None, typer.Option("--period", metavar="TIME", help="Servo period, e.g. 2ms.")
    ] = None,
    tol: Annotated[
        str | None, typer.Option("--tol", metavar="LENGTH", help="Chord tolerance, e.g. 2um.")
    ] = None,
    vmax: Annotated[
        str | None, typer.Option("--vmax", metavar="SPEED", help="Path speed limit, e.g. 500mm/s.")
    ] = None,
    amax: Annotated[
        str | None,
        typer.Option("--amax", metavar="ACCEL", help="|tool acceleration| bound, e.g. 5m/s^2."),
    ] = None,
    jmax: Annotated[
        str | None,
        typer.Option("--jmax", metavar="JERK", help="Tangential jerk bound, e.g. 200m/s^3."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", metavar="lookahead|paper", help="lookahead or paper."),
    ] = None,
    units: Annotated[
        str | None, typer.Option("--units", metavar="UNIT", help="Length unit of CSV waypoints.")
    ] = None,
    end: Annotated[
        str | None, typer.Option("--end", metavar="natural|tangent", help="natural or tangent.")
    ] = None,
    param: Annotated[
        str | None,
        typer.Option(
            "--param", metavar="chord|centripetal|uniform", help="chord, centripetal or uniform."
        ),
    ] = None,
    joint_limits: Annotated[
        str | None, typer.Option("--joint-limits", metavar="slow|error", help="slow or error.")
    ] = None,
    fmt: Annotated[
        str, typer.Option("--format", metavar="png|svg", help="Plot format: png or svg.")
    ] = "png",
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the plots.")] = False,
) -> None:
    """Run a whole job: fit, interpolate, IK, a constant-feed comparison and plots.

    Writes DIR/curve.yaml, DIR/setpoints.csv, DIR/summary.json and DIR/plots/*.png.
    Example: nurbs run configs/jobs/ffsr_demo.yaml -o out/ffsr_demo
    """
    from pathlib import Path

    from nurbscli.io.job_file import Job, load_job
    from nurbscli.job.interpolation import run_job, run_line

    if job != "-" and Path(job).is_file() and not Path(job).read_text(errors="replace").strip():
        raise InputError(
            "the file is empty",
            expected="a job file (waypoints: ..., robot: ...) or a waypoint file (points: ...)",
            file=job,
        )
    if _is_job_file(job):
        spec = load_job(job)
    else:
        stem = Path(job).stem if job != "-" else "job"
        spec = Job(name=stem, waypoints=job, source=job)
    spec = spec.with_overrides(
        robot=robot,
        name=name,
        period=period,
        tol=tol,
        vmax=vmax,
        amax=amax,
        jmax=jmax,
        scheduler=scheduler,
        units=units,
        end=end,
        param=param,
        joint_limits=joint_limits,
    )
    out = output if output is not None else str(Path("out") / spec.name)
    summary = run_job(spec, out, plots=not no_plots, fmt=fmt)
    print(run_line(summary), file=sys.stderr)


def _is_job_file(path: str) -> bool:
    """A job file is a YAML mapping of job keys; a waypoint file has 'points'."""
    from pathlib import Path

    from nurbscli.io.job_file import JOB_KEYS
    from nurbscli.io.yamlsafe import load_yaml

    p = Path(path)
    if path == "-" or p.suffix.lower() not in (".yaml", ".yml") or not p.is_file():
        return False
    try:
        doc = load_yaml(p.read_text(encoding="utf-8", errors="replace"), path)
    except (InputError, OSError):
        return False  # the waypoint loader reports it properly
    return (
        isinstance(doc, dict)
        and "points" not in doc
        and any(k in doc for k in JOB_KEYS - {"format", "name", "units"})
    )


def _register_subapps() -> None:
    try:
        from nurbscli.cli.robot_command import robot_app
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
