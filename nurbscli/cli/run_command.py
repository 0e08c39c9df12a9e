"""``nurbs run``: a job file (or waypoints and options) to curve, setpoints, summary and plots."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from nurbscli.cli.options import (
    Alphamax,
    Amax,
    AngleUnitsOpt,
    Approach,
    Blend,
    CornerAngle,
    CornersOpt,
    Dpi,
    End,
    FitTol,
    Jmax,
    JointLimits,
    MaxSetpoints,
    OrientationOpt,
    Param,
    Period,
    PlotFormatOpt,
    Quiet,
    RobotOpt,
    SchedulerOpt,
    SetpointFormatOpt,
    StartFrom,
    StartQ,
    Tol,
    Units,
    Vmax,
    Wmax,
)


def job_overrides() -> tuple[str, ...]:
    """The options that override a job file's keys of the same name: every job
    key but the file's own (format, waypoints) and those run has no option for
    (the tangents, the paper's vstep; --approach is a flag, always applied).
    Imported here, not at the top: ``nurbs --help`` imports no numerics."""
    from nurbscli.io.job_file import JOB_KEYS

    skip = {"format", "waypoints", "start_tangent", "end_tangent", "vstep", "approach"}
    return tuple(sorted(JOB_KEYS - skip))


def run(
    jobs: Annotated[
        list[str],
        typer.Argument(
            metavar="JOB...",
            help="Job files (YAML), or waypoint files with --robot and options.",
        ),
    ],
    output: Annotated[
        str | None,
        typer.Option(
            "-o",
            "--output",
            metavar="PATH",
            help="Output folder (default out/<name>/); with several jobs, each goes to PATH/<name>/.",
        ),
    ] = None,
    robot: RobotOpt = None,
    name: Annotated[
        str | None,
        typer.Option("--name", metavar="NAME", help="Job name (default: the file's stem)."),
    ] = None,
    period: Period = None,
    tol: Tol = None,
    vmax: Vmax = None,
    amax: Amax = None,
    jmax: Jmax = None,
    scheduler: SchedulerOpt = None,
    units: Units = None,
    end: End = None,
    param: Param = None,
    joint_limits: JointLimits = None,
    corners: CornersOpt = None,
    blend: Blend = None,
    corner_angle: CornerAngle = None,
    fit_tol: FitTol = None,
    angle_units: AngleUnitsOpt = None,
    setpoint_format: SetpointFormatOpt = None,
    start_q: StartQ = None,
    start_from: StartFrom = None,
    approach: Approach = False,
    fmt: PlotFormatOpt = "png",
    dpi: Dpi = 100,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the plots.")] = False,
    workers: Annotated[
        int | None,
        typer.Option(
            "--jobs", "-j", metavar="N", help="Jobs run at once (default: the number of cores)."
        ),
    ] = None,
    quiet: Quiet = False,
    max_setpoints: MaxSetpoints = None,
    orientation: OrientationOpt = None,
    wmax: Wmax = None,
    alphamax: Alphamax = None,
) -> None:
    """Run whole jobs: fit, interpolate, IK, a constant-feed comparison and plots.

    Writes DIR/curve.yaml, DIR/setpoints.csv (or .npz, .yaml, .json with
    --setpoint-format), DIR/summary.json and DIR/plots/*.png.
    Several jobs run side by side, each into DIR/<name>/, with a table at the end.
    Example: nurbs run configs/jobs/ffsr_demo.yaml -o out/ffsr_demo
    """
    given = dict(locals())
    overrides = {key: given[key] for key in job_overrides()}
    overrides["approach"] = True if approach else None
    plots = {"plots": not no_plots, "fmt": fmt, "dpi": dpi}
    if len(jobs) == 1:
        _run_single(jobs[0], output, overrides, plots, quiet)
    else:
        from nurbscli.cli.batch_run import run_several

        run_several(jobs, output, overrides, plots, workers, quiet)


def _run_single(job: str, output, overrides: dict, plots: dict, quiet: bool) -> None:
    from pathlib import Path

    from nurbscli.io.job_file import load_job_or_waypoints
    from nurbscli.io.run_folder import check_run_folder, write_run_folder
    from nurbscli.job import run_job, run_line

    spec = load_job_or_waypoints(job).with_overrides(**overrides)
    out = output if output is not None else str(Path("out") / spec.name)
    check_run_folder(out)  # before any work: refuse to clobber what is there
    result = run_job(spec)
    write_run_folder(result, out, **plots)
    if not quiet:
        print(run_line(result.summary), file=sys.stderr)
