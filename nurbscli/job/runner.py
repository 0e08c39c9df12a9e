"""`nurbs run` computed: fit -> interpolate (-> IK) -> the constant-feed comparison.

It computes a typed :class:`RunResult`; :mod:`nurbscli.io.run_folder` writes it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from nurbscli.curve.fitting import Fit
from nurbscli.errors import InputError
from nurbscli.io.job_file import Job
from nurbscli.job.interpolation import (
    Interpolation,
    SchedulerOptions,
    check_scheduler_options,
    interpolate,
)
from nurbscli.job.options import parse_limits, parse_value, planner_settings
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
    constant_feed: Setpoints
    summary: Summary


def run_job(job: Job) -> RunResult:
    """fit -> interpolate (-> IK) -> constant-feed comparison, for one job."""
    from nurbscli.curve.fitting import fit_waypoints
    from nurbscli.io.waypoint_file import load_waypoints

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
        settings = planner_settings(job.max_setpoints)
    except InputError as exc:
        raise job.locate(exc) from None
    points, wp_name = load_waypoints(job.waypoints, job.units)
    try:
        fit = fit_waypoints(
            points,
            param=job.param,
            end=job.end,
            start_tangent=job.start_tangent,
            end_tangent=job.end_tangent,
        )
    except InputError as exc:
        raise job.locate(exc.located(file=wp_name)) from None
    fit = replace(fit, name=job.name)
    robot = None
    if job.robot is not None:
        from nurbscli.io.robot_file import load_robot

        robot = load_robot(job.robot)
    try:  # the guards name the limits as the job gave them
        result = interpolate(
            fit,
            limits,
            options=options,
            source="curve.yaml",
            name=job.name,
            robot=robot,
            joint_limits=job.joint_limits,
            settings=settings,
        )
        constant = constant_feed_run(fit, limits, settings)
    except ScheduleTooLarge as exc:
        raise job.locate(exc) from None
    summary = result.summary.named(job.name, constant_feed_summary(constant, limits))
    return RunResult(
        job=job, fit=fit, interpolation=result, constant_feed=constant, summary=summary
    )


def constant_feed_run(
    fit: Fit, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Setpoints:
    """The paper's Fig. 7 comparison: the same path at constant feed vmax."""
    from nurbscli.plan.paper import interpolate_paper

    plain = Limits(period=limits.period, tol=limits.tol, vmax=limits.vmax)
    return interpolate_paper(fit.curve, plain, adapt=False, settings=settings)


def constant_feed_summary(constant: Setpoints, limits: Limits) -> ConstantFeedSummary:
    k = int(np.argmax(constant.chord_error))
    return ConstantFeedSummary(
        max_chord_error=float(constant.chord_error.max()),
        time_of_max_chord_error=float(constant.t[k]),
        s_of_max_chord_error=float(constant.s[k]),
        duration=float(constant.t[-1]),
        chord_error_over_tol=int(np.count_nonzero(constant.chord_error > limits.tol)),
    )
