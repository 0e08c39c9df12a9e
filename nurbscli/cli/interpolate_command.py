"""``nurbs interpolate``: a curve to servo setpoints, joints with a robot."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from nurbscli.cli.options import (
    DEFAULT_PERIOD,
    DEFAULT_TOL,
    DEFAULT_VMAX,
    Alphamax,
    Amax,
    Approach,
    Jmax,
    JointLimits,
    MaxSetpoints,
    Name,
    OrientationOpt,
    Output,
    Period,
    Quiet,
    RobotOpt,
    SchedulerOpt,
    SetpointFormatOpt,
    StartFrom,
    StartQ,
    Tol,
    Vmax,
    Wmax,
)


def interpolate(
    curve: Annotated[
        str, typer.Argument(metavar="CURVE", help="Curve file from 'nurbs fit', or '-' for stdin.")
    ],
    output: Output = None,
    period: Period = None,
    tol: Tol = None,
    vmax: Vmax = None,
    amax: Amax = None,
    jmax: Jmax = None,
    scheduler: SchedulerOpt = None,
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
    robot: RobotOpt = None,
    joint_limits: JointLimits = None,
    summary: Annotated[
        str | None,
        typer.Option("--summary", metavar="FILE", help="Write the summary as JSON to this file."),
    ] = None,
    name: Name = None,
    quiet: Quiet = False,
    setpoint_format: SetpointFormatOpt = None,
    start_q: StartQ = None,
    start_from: StartFrom = None,
    approach: Approach = False,
    max_setpoints: MaxSetpoints = None,
    orientation: OrientationOpt = None,
    wmax: Wmax = None,
    alphamax: Alphamax = None,
) -> None:
    """Sample the curve at the servo period with an adaptive feed (paper sections 2.3, 3).

    Example: nurbs fit pts.csv | nurbs interpolate - --amax 5m/s^2 --jmax 200m/s^3 > sp.csv

    The setpoint file is CSV, or by -o's extension npz (.npz) or a ROS 2
    JointTrajectory (.yaml/.yml, .json; with --robot), or --setpoint-format.
    """
    from nurbscli.errors import option_label
    from nurbscli.job import (
        SchedulerOptions,
        check_scheduler_options,
        parse_limits,
        parse_value,
        planner_settings,
    )
    from nurbscli.modes import Scheduler

    limits = parse_limits(
        period=period or DEFAULT_PERIOD,
        tol=tol or DEFAULT_TOL,
        vmax=vmax or DEFAULT_VMAX,
        amax=amax,
        jmax=jmax,
        label=option_label,
    )
    policy = _policy(joint_limits, robot)
    options = SchedulerOptions(
        scheduler=Scheduler.parse(scheduler or Scheduler.LOOKAHEAD, "scheduler"),
        adapt=not no_adapt,
        vstep=parse_value(vstep, "speed", "vstep", option_label),
    )
    check_scheduler_options(options, limits)
    fmt = output_format(output, setpoint_format, robot is not None)
    start = (start_q, start_from, approach)
    settings = planner_settings(max_setpoints)
    ori = _orientation_options(orientation, wmax, alphamax)
    run = (start, settings, ori)
    _run(curve, output, limits, options, robot, policy, summary, name, quiet, fmt, run)


def _policy(joint_limits, robot):
    """--joint-limits, which needs --robot unless it is the default."""
    from nurbscli.errors import InputError
    from nurbscli.modes import JointLimitPolicy

    policy = JointLimitPolicy.parse(joint_limits or JointLimitPolicy.SLOW, "joint_limits")
    if robot is None and joint_limits is not None and policy is not JointLimitPolicy.SLOW:
        raise InputError(
            "{joint_limits} without {robot}",
            expected="{robot} ROBOT.yaml",
            fields=("joint_limits", "robot"),
        )
    return policy


def _orientation_options(orientation, wmax, alphamax):
    """(--orientation as an Orientation or None, the angular limits)."""
    from nurbscli.errors import option_label
    from nurbscli.job import parse_angular
    from nurbscli.modes import Orientation

    mode = None if orientation is None else Orientation.parse(orientation, "orientation")
    return mode, parse_angular(wmax=wmax, alphamax=alphamax, label=option_label)


def output_format(output, given, has_robot: bool):
    """The setpoint format: --setpoint-format, else -o's extension (formats-2
    section 5: an unknown one writes CSV with a warning); the ROS 2 formats
    need a robot."""
    from nurbscli.errors import InputError, warn
    from nurbscli.io.setpoint_output import check_format_robot, format_of_output
    from nurbscli.modes import SetpointFormat

    if given is not None:
        fmt = SetpointFormat.parse(given, "setpoint_format")
        check_format_robot(fmt, has_robot)
        return fmt
    fmt = format_of_output(output)
    if fmt is None:
        warn(f"-o {output}: unknown extension, writing CSV (choose one with --setpoint-format)")
        return SetpointFormat.CSV
    if fmt.needs_robot and not has_robot:
        raise InputError(
            f"{{output}} {output}: a ROS 2 JointTrajectory ({fmt.value}) needs {{robot}}",
            expected="{robot} ROBOT.yaml, or {setpoint_format} csv",
            fields=("output", "robot", "setpoint_format"),
        )
    return fmt


def _run(curve, output, limits, options, robot, policy, summary, name, quiet, fmt, run) -> None:
    import json
    from pathlib import Path

    from nurbscli.errors import warn
    from nurbscli.io.atomic import write_text
    from nurbscli.io.curve_file import load_curve
    from nurbscli.io.setpoint_output import write_setpoint_file
    from nurbscli.job import human_line, interpolate
    from nurbscli.job.start import resolve_start
    from nurbscli.modes import Scheduler

    start, settings, (orientation, angular) = run
    fit = load_curve(curve)
    robot_model = None
    if robot is not None:
        from nurbscli.io.robot_file import load_robot

        robot_model = load_robot(robot)
    start_q, start_from, approach = start
    begin = resolve_start(robot_model, start_q=start_q, start_from=start_from, approach=approach)
    job = name or fit.name or (Path(curve).stem if curve != "-" else "stdin")
    result = interpolate(
        fit,
        limits,
        options=options,
        source=curve,
        name=job,
        robot=robot_model,
        joint_limits=policy,
        start=begin,
        settings=settings,
        orientation=orientation,
        angular=angular,
    )
    if summary is not None:
        write_text(summary, json.dumps(result.summary.to_dict(), indent=2) + "\n")
    write_setpoint_file(output, fmt, result.setpoints, result.meta)
    if not quiet:
        print(human_line(result.summary), file=sys.stderr)
    over = result.summary.chord_error_over_tol
    if options.scheduler is Scheduler.PAPER and over:
        warn(
            f"the paper's rule let the TRUE chord error exceed tol on {over} segments "
            f"(up to {result.summary.max_chord_error * 1e6:.3f} um): it estimates the error "
            "from the curvature at the current point only; the look-ahead scheduler guarantees it"
        )
