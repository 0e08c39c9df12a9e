"""`nurbs run` computed: fit -> interpolate (-> IK) -> the constant-feed comparison.

It computes a typed :class:`RunResult`; :mod:`nurbscli.io.run_folder` writes it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from nurbscli.curve.fitting import Fit
from nurbscli.errors import InputError, WaypointError
from nurbscli.io.job_file import Job
from nurbscli.io.setpoint_output import check_format_robot
from nurbscli.job.interpolation import (
    Interpolation,
    SchedulerOptions,
    check_scheduler_options,
    interpolate,
)
from nurbscli.job.options import parse_angular, parse_limits, parse_value, planner_settings
from nurbscli.job.start import resolve_start
from nurbscli.job.summary import ConstantFeedSummary, Summary
from nurbscli.plan.guards import ScheduleTooLarge
from nurbscli.plan.limits import Limits
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings


@dataclass(frozen=True, kw_only=True, eq=False)
class RunResult:
    """What `nurbs run` computed, ready to be written."""

    job: Job
    fit: Fit
    interpolation: Interpolation
    constant_feed: Setpoints | None  # None: skipped (a long run, see COMPARISON_MAX_SETPOINTS)
    summary: Summary


def run_job(job: Job) -> RunResult:
    """fit -> interpolate (-> IK) -> constant-feed comparison, for one job."""
    try:
        limits = parse_limits(
            period=job.period,
            tol=job.tol,
            vmax=job.vmax,
            amax=job.amax,
            jmax=job.jmax,
            label=job.label,
        )
        options = SchedulerOptions(
            scheduler=job.scheduler, vstep=parse_value(job.vstep, "speed", "vstep", job.label)
        )
        check_scheduler_options(options, limits)
        check_format_robot(job.setpoint_format, job.robot is not None)
        settings = planner_settings(job.max_setpoints)
        angular = parse_angular(wmax=job.wmax, alphamax=job.alphamax, label=job.label)
    except InputError as exc:
        raise job.locate(exc) from None
    fit = fit_job_waypoints(job)
    robot = None
    if job.robot is not None:
        from nurbscli.io.robot_file import load_robot

        robot = load_robot(job.robot)
    try:
        start = resolve_start(robot, approach=job.approach, **start_of(job))
    except InputError as exc:
        raise job.locate(exc) from None
    try:  # the guards name the limits as the job gave them
        result = interpolate(
            fit,
            limits,
            options=options,
            source="curve.yaml",
            name=job.name,
            robot=robot,
            joint_limits=job.joint_limits,
            start=start,
            settings=settings,
            angular=angular,
        )
        constant = constant_feed_run(fit, limits, settings)
    except (ScheduleTooLarge, InputError) as exc:
        raise job.locate(exc) from None
    compared = None if constant is None else constant_feed_summary(constant, limits)
    summary = result.summary.named(job.name, compared)
    return RunResult(
        job=job, fit=fit, interpolation=result, constant_feed=constant, summary=summary
    )


def fit_job_waypoints(job: Job) -> Fit:
    """The job's waypoint file fitted with its fit options (warnings printed)."""
    from nurbscli.io.atomic import display_path
    from nurbscli.job.fit_stage import fit_file, parse_fit_options

    try:
        options = parse_fit_options(
            label=job.label,
            param=job.param,
            end=job.end,
            start_tangent=job.start_tangent,
            end_tangent=job.end_tangent,
            corners=job.corners,
            blend=job.blend,
            corner_angle=job.corner_angle,
            fit_tol=job.fit_tol,
            orientation=job.orientation,
        )
        return fit_file(
            display_path(job.waypoints),
            options,
            units=job.units,
            angle_units=job.angle_units,
            name=job.name,
        )
    except WaypointError:
        raise
    except InputError as exc:
        raise job.locate(exc) from None


def start_of(job: Job) -> dict:
    """start_q and start_from of the job; a start given on the command line
    replaces the job file's other one."""
    start = {"start_q": job.start_q, "start_from": job.start_from}
    given = [k for k in start if k in job.overrides]
    if len(given) == 1:
        start = {k: (v if k in given else None) for k, v in start.items()}
    return start


# The constant-feed comparison is the paper's method, a Python step per
# setpoint (~40 us each, and the whole run in memory): past this many
# setpoints (~10 s of it) a run skips it and says so.
COMPARISON_MAX_SETPOINTS = 2**18


def constant_feed_run(
    fit: Fit, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Setpoints | None:
    """The paper's Fig. 7 comparison: the same path at constant feed vmax, piece
    by piece between its stops (the paper's method has none); None, with a
    warning, for a path of more than COMPARISON_MAX_SETPOINTS steps of vmax T."""
    from nurbscli.errors import warn
    from nurbscli.plan.lookahead import grid_spacing
    from nurbscli.plan.paper import interpolate_paper
    from nurbscli.plan.path_plan import join_runs
    from nurbscli.plan.stops import corner_knots, path_pieces, turn_backs

    curve = fit.curve
    steps = curve.length / (limits.vmax * limits.period)
    if steps > COMPARISON_MAX_SETPOINTS:
        warn(
            f"the constant-feed comparison is skipped: {steps:.3g} setpoints at constant feed "
            f"(over {COMPARISON_MAX_SETPOINTS}; the paper's method steps them one by one)"
        )
        return None
    plain = Limits(period=limits.period, tol=limits.tol, vmax=limits.vmax)
    detected = np.union1d(
        corner_knots(curve), turn_backs(curve, grid_spacing(curve.length, limits))
    )
    pieces, _ = path_pieces(curve, fit.stops, detected)
    if len(pieces) == 1:
        return interpolate_paper(curve, plain, adapt=False, settings=settings)
    runs = [
        interpolate_paper(curve, plain, adapt=False, u_range=(p.u0, p.u1), settings=settings)
        for p in pieces
    ]
    return join_runs(runs, [replace(p, dwell=0.0) for p in pieces], 0.0, limits.period).setpoints


def constant_feed_summary(constant: Setpoints, limits: Limits) -> ConstantFeedSummary:
    k = int(np.argmax(constant.chord_error))
    return ConstantFeedSummary(
        max_chord_error=float(constant.chord_error.max()),
        time_of_max_chord_error=float(constant.t[k]),
        s_of_max_chord_error=float(constant.s[k]),
        duration=float(constant.t[-1]),
        chord_error_over_tol=int(np.count_nonzero(constant.chord_error > limits.tol)),
    )
