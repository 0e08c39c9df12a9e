"""The interpolation stage: a curve (and a robot) to setpoints, their summary and metadata.

It computes; it writes nothing (``nurbscli.io`` does).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.fitting import Fit
from nurbscli.errors import InputError
from nurbscli.job.summary import (
    JointExtreme,
    JointSummary,
    Summary,
    binding_masks,
    binding_shares,
    feed_fluctuation,
    summarize,
)
from nurbscli.modes import JointLimitPolicy, Scheduler
from nurbscli.plan.limits import Limits
from nurbscli.plan.lookahead import Plan
from nurbscli.plan.setpoints import SetpointMeta, Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings


@dataclass(frozen=True, kw_only=True)
class SchedulerOptions:
    """How to schedule: the scheduler and the paper baseline's own options."""

    scheduler: Scheduler = Scheduler.LOOKAHEAD
    adapt: bool = True  # paper only: False is the constant-feed comparison
    vstep: float | None = None  # paper only: the velocity decrement [m/s]


@dataclass(frozen=True, kw_only=True, eq=False)
class Interpolation:
    """The result of the interpolation stage."""

    setpoints: Setpoints
    summary: Summary
    meta: SetpointMeta
    plan: Plan | None = None


def check_scheduler_options(options: SchedulerOptions, limits: Limits) -> None:
    """Reject option combinations that do not belong together (exit 2)."""
    if options.scheduler is Scheduler.PAPER:
        if limits.amax is not None or limits.jmax is not None:
            raise InputError(
                "{scheduler} paper takes no {amax} or {jmax}",
                expected="the paper's limits only: period, tol, vmax",
                fields=("scheduler", "amax", "jmax"),
            )
        if options.vstep is not None and not options.vstep > 0:
            raise InputError(f"{{vstep}} {options.vstep!r}", expected="a speed > 0", fields="vstep")
        return
    if not options.adapt:
        raise InputError(
            "{no_adapt} belongs to {scheduler} paper",
            expected="{scheduler} paper {no_adapt}",
            fields=("no_adapt", "scheduler"),
        )
    if options.vstep is not None:
        raise InputError(
            "{vstep} belongs to {scheduler} paper",
            expected="the paper scheduler with vstep, or no vstep",
            fields=("vstep", "scheduler"),
        )


def interpolate(
    fit: Fit,
    limits: Limits,
    *,
    options: SchedulerOptions = SchedulerOptions(),
    source: str | None = None,
    name: str | None = None,
    robot=None,
    joint_limits: JointLimitPolicy = JointLimitPolicy.SLOW,
    bound: bool = True,
    settings: PlannerSettings = DEFAULT_PLANNER,
) -> Interpolation:
    """Run the interpolation stage, and IK when a robot is given."""
    check_scheduler_options(options, limits)
    joint_path, sources = _joint_path(fit, limits, robot, joint_limits, options, settings)
    if options.scheduler is Scheduler.PAPER:
        sp, fluct, masks, label, plan = _paper(fit, limits, options)
    else:
        sp, fluct, masks, label, plan = _lookahead(fit, limits, sources, joint_path, settings)
    lower = None
    if bound:
        from nurbscli.plan.bound import time_optimal_bound

        lower = time_optimal_bound(fit.curve, limits, sources=sources, settings=settings)
    joint_masks = joints = None
    if robot is not None:
        sp, joints, joint_masks = _attach_joints(sp, robot, joint_path, plan, limits, joint_limits)
    summary = summarize(
        sp,
        limits,
        scheduler=label,
        fluctuation=fluct,
        lower_bound=lower,
        masks=masks,
        joint_masks=joint_masks,
        joints=joints,
    )
    meta = setpoint_meta(fit, limits, label, source, name, robot)
    return Interpolation(setpoints=sp, summary=summary, meta=meta, plan=plan)


def _joint_path(fit, limits, robot, policy, options, settings):
    """The joint path on the planning grid and the joint limits as planner sources."""
    if robot is None:
        return None, ()
    from nurbscli.plan.grid import build_grid
    from nurbscli.plan.lookahead import grid_spacing
    from nurbscli.robot.ik import singular_check, solve_path
    from nurbscli.robot.joint_limits import JointLimits

    curve = fit.curve
    if options.scheduler is Scheduler.PAPER:
        spacing = max(limits.vmax * limits.period, curve.length / 2000)
    else:
        spacing = grid_spacing(curve.length, limits, settings)
    grid = build_grid(curve, spacing, settings)
    path = solve_path(robot, grid.s, grid.point)
    if policy is not JointLimitPolicy.SLOW or options.scheduler is Scheduler.PAPER:
        return (grid, path), ()
    singular_check(path, robot, limits.vmax)
    source = JointLimits(
        robot=robot, path=path, period=limits.period, margin=settings.joint_check_margin
    )
    return (grid, path), (source,)


def _paper(fit, limits, options):
    from nurbscli.curve.chord import segment_arc_lengths
    from nurbscli.plan.paper import interpolate_paper

    sp = interpolate_paper(fit.curve, limits, adapt=options.adapt, vstep=options.vstep)
    scheduled = sp.feed[1:] * limits.period
    arc = segment_arc_lengths(fit.curve, sp.u)
    # the final step is cut short to land on the end; it has no schedule
    fluct = feed_fluctuation(arc[:-1], scheduled[:-1], limits.vmax * limits.period)
    label = "paper" if options.adapt else "paper (no adaptation)"
    return sp, fluct, binding_masks(sp, limits), label, None


def _lookahead(fit, limits, sources, joint_path, settings):
    from nurbscli.curve.chord import segment_arc_lengths
    from nurbscli.plan.lookahead import interpolate_lookahead

    grid = None if joint_path is None else joint_path[0]
    plan = interpolate_lookahead(fit.curve, limits, sources=sources, grid=grid, settings=settings)
    sp = plan.setpoints
    arc = segment_arc_lengths(fit.curve, sp.u)
    fluct = feed_fluctuation(arc, np.diff(sp.s), limits.vmax * limits.period)
    masks = binding_masks(sp, limits, plan.speeds, plan.grid.s)
    return sp, fluct, masks, "lookahead", plan


def _attach_joints(sp, robot, joint_path, plan, limits, policy):
    """Joint columns, the joint summary and the joints' binding masks."""
    from nurbscli.robot.ik import joints_at
    from nurbscli.robot.joint_limits import (
        JointSamples,
        first_violation,
        joint_masks,
        joint_units,
        with_joints,
    )

    _, path = joint_path
    samples = (
        next((c.data for c in plan.checks if isinstance(c.data, JointSamples)), None)
        if plan
        else None
    )
    if samples is None:
        q, residual = joints_at(robot, path, sp.s, sp.xyz)
    else:
        q, residual = samples.q, samples.residual
    if policy is JointLimitPolicy.ERROR:
        first_violation(robot, sp, q, limits.amax is not None)
    out = with_joints(sp, robot, path, q)
    T = limits.period
    fd_dq = np.abs(np.diff(q, axis=0)) / T
    fd_ddq = np.abs(np.diff(q, 2, axis=0)) / T**2
    units = joint_units(robot)
    masks = joint_masks(robot, q, T)
    extremes = {
        name: JointExtreme(
            min=float(q[:, j].min()),
            max=float(q[:, j].max()),
            max_abs_speed=float(fd_dq[:, j].max()),
            max_abs_accel=float(fd_ddq[:, j].max()) if len(fd_ddq) else 0.0,
            unit=units[j],
        )
        for j, name in enumerate(out.joint_names)
    }
    joints = JointSummary(
        robot=robot.name,
        ik_max_residual=float(max(residual, path.residual)),
        ik_iterations=int(path.iterations),
        ik_optimality=float(getattr(path, "optimality", 0.0)),
        start_distance=float(path.start_distance),
        joint_extremes=extremes,
        joint_binding_share=binding_shares(masks),
    )
    return out, joints, masks


def setpoint_meta(fit: Fit, limits: Limits, label: str, source, name, robot) -> SetpointMeta:
    """The metadata that travels with the setpoints."""
    robot_keys = {}
    if robot is not None:
        robot_keys = {
            "robot": robot.name,
            "joint_vmax": [None if not np.isfinite(v) else float(v) for v in robot.vmax],
            "joint_amax": [None if not np.isfinite(a) else float(a) for a in robot.amax],
            "joint_lower": robot.lower.tolist(),
            "joint_upper": robot.upper.tolist(),
        }
    return SetpointMeta(
        name=name,
        period=limits.period,
        tol=limits.tol,
        vmax=limits.vmax,
        amax=limits.amax,
        jmax=limits.jmax,
        scheduler=label,
        curve=source,
        waypoints=fit.waypoints.tolist(),
        control_points=fit.curve.control_points.tolist(),
        **robot_keys,
    )
