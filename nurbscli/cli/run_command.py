"""``nurbs run``: a job file (or waypoints and options) to curve, setpoints, summary and plots."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from nurbscli.cli.options import (
    Amax,
    End,
    Jmax,
    JointLimits,
    MaxSetpoints,
    Param,
    Period,
    PlotFormatOpt,
    RobotOpt,
    SchedulerOpt,
    Tol,
    Units,
    Vmax,
)


def run(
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
    fmt: PlotFormatOpt = "png",
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the plots.")] = False,
    max_setpoints: MaxSetpoints = None,
) -> None:
    """Run a whole job: fit, interpolate, IK, a constant-feed comparison and plots.

    Writes DIR/curve.yaml, DIR/setpoints.csv, DIR/summary.json and DIR/plots/*.png.
    Example: nurbs run configs/jobs/ffsr_demo.yaml -o out/ffsr_demo
    """
    from pathlib import Path

    from nurbscli.io.run_folder import check_run_folder, write_run_folder
    from nurbscli.job import run_job, run_line

    spec = load_job_or_waypoints(job).with_overrides(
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
        max_setpoints=max_setpoints,
    )
    out = output if output is not None else str(Path("out") / spec.name)
    check_run_folder(out)  # before any work: refuse to clobber what is there
    result = run_job(spec)
    write_run_folder(result, out, plots=not no_plots, fmt=fmt)
    print(run_line(result.summary), file=sys.stderr)


def load_job_or_waypoints(path: str):
    """A job file as a Job, or a waypoint file as a Job with defaults."""
    from pathlib import Path

    from nurbscli.errors import InputError
    from nurbscli.io.job_file import Job, load_job

    p = Path(path)
    if path != "-" and p.is_file() and not p.read_text(errors="replace").strip():
        raise InputError(
            "the file is empty",
            expected="a job file (waypoints: ..., robot: ...) or a waypoint file (points: ...)",
            file=path,
        )
    if _is_job_file(path):
        return load_job(path)
    stem = p.stem if path != "-" else "job"
    return Job(name=stem, waypoints=path, source=path)


def _is_job_file(path: str) -> bool:
    """A job file is a YAML mapping of job keys; a waypoint file has 'points'."""
    from pathlib import Path

    from nurbscli.errors import InputError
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
