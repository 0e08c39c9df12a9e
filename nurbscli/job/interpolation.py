"""The interpolation stage: a curve (and a robot) to setpoints, their summary and metadata.

It computes; it writes nothing (``nurbscli.io`` does).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.fitting import Fit
from nurbscli.errors import InputError
from nurbscli.job.summary import (
    Summary,
    binding_masks,
    feed_fluctuation,
    summarize,
)
from nurbscli.modes import JointLimitPolicy, Scheduler
from nurbscli.plan.angular_limits import AngularLimits
from nurbscli.plan.guards import check_schedule
from nurbscli.plan.limits import Limits
from nurbscli.plan.path_plan import PathPlan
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
    plan: PathPlan | None = None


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
    start=None,
    orientation=None,
    angular: AngularLimits = AngularLimits(),
) -> Interpolation:
    """Run the interpolation stage, and IK when a robot is given.

    ``start`` (a :class:`nurbscli.job.start.Start`, with a robot) is where
    the robot starts: the IK follows the path from its branch, and with its
    ``approach`` the setpoints begin with the approach move from it.
    ``orientation`` (an Orientation, or None: the curve's own mode) is how
    the tool's orientation follows the path, under the ``angular`` limits.
    """
    check_scheduler_options(options, limits)
    from nurbscli.job.orientation_stage import check_orientation_options, orientation_job

    ori = orientation_job(fit, robot, angular, orientation)
    check_orientation_options(ori, angular, options.scheduler)
    start_q = None if start is None else start.q
    lookahead = options.scheduler is Scheduler.LOOKAHEAD
    check_schedule(fit.curve.length, limits, settings, grid=lookahead or bound, bound=bound)
    if options.scheduler is Scheduler.PAPER:
        _paper_allowed(fit)
        result = _paper(fit, limits, options, robot, bound, settings, start_q)
    else:
        result = _lookahead(fit, limits, robot, joint_limits, bound, settings, start_q, ori)
    sp, fluct, masks, label, path_plan, lower, joints = result
    if ori is not None:
        from nurbscli.job.orientation_stage import orientation_masks

        masks = {**masks, **orientation_masks(sp, ori.angular, limits.period)}
    joint_summary = joint_masks = None
    if robot is not None:
        from nurbscli.job.joint_stage import joint_summary as summarize_joints

        paths, residual = joints[:2]
        joint_summary, joint_masks = summarize_joints(robot, sp, paths, residual, limits.period)
        if options.scheduler is Scheduler.PAPER:
            from nurbscli.job.joint_stage import warn_paper_joint_limits

            warn_paper_joint_limits(robot, sp)
    stops = () if path_plan is None else path_plan.stops
    summary = summarize(
        sp,
        limits,
        scheduler=label,
        fluctuation=fluct,
        lower_bound=lower,
        masks=masks,
        joint_masks=joint_masks,
        joints=joint_summary,
        stops=len(stops),
        dwell_rows=0 if path_plan is None else int(np.count_nonzero(path_plan.dwell)),
    )
    if ori is not None:
        from nurbscli.job.orientation_stage import orientation_summary

        summary = orientation_summary(summary, sp, joints, limits.period)
    if limits.amax is None and stops:
        _warn_steps(sp, path_plan, limits.period)
    meta = setpoint_meta(fit, limits, label, source, name, robot, stops, ori)
    if robot is not None:
        from nurbscli.job.approach_stage import finish_joints

        at_rest = limits.amax is not None and options.scheduler is Scheduler.LOOKAHEAD
        sp, summary, meta = finish_joints(
            robot, sp, summary, meta, start, limits.period, starts_at_rest=at_rest
        )
    return Interpolation(setpoints=sp, summary=summary, meta=meta, plan=path_plan)


def _paper_allowed(fit: Fit) -> None:
    if fit.interior_stops or fit.feeds:
        raise InputError(
            "{scheduler} paper on a curve with interior stops or segment feeds",
            expected="the look-ahead scheduler: the paper's method has neither",
            fields="scheduler",
        )


def _paper(fit, limits, options, robot, bound, settings, start_q=None):
    from nurbscli.curve.chord import segment_arc_lengths
    from nurbscli.plan.paper import interpolate_paper

    sp = interpolate_paper(
        fit.curve, limits, adapt=options.adapt, vstep=options.vstep, settings=settings
    )
    scheduled = sp.feed[1:] * limits.period
    arc = segment_arc_lengths(fit.curve, sp.u)
    # the final step is cut short to land on the end; it has no schedule
    fluct = feed_fluctuation(arc[:-1], scheduled[:-1], limits.vmax * limits.period)
    label = "paper" if options.adapt else "paper (no adaptation)"
    lower = None
    if bound:
        from nurbscli.plan.bound import time_optimal_bound

        lower = time_optimal_bound(fit.curve, limits, settings=settings)
    joints = None
    if robot is not None:
        sp, joints = _paper_joints(fit, limits, robot, sp, settings, start_q)
    return sp, fluct, binding_masks(sp, limits), label, None, lower, joints


def _paper_joints(fit, limits, robot, sp, settings, start_q=None):
    from nurbscli.job.joint_stage import joint_columns, piece_joints
    from nurbscli.plan.grid import build_grid
    from nurbscli.robot.ik import solve_path

    curve = fit.curve
    grid = build_grid(curve, max(limits.vmax * limits.period, curve.length / 2000), settings)
    path = solve_path(robot, grid.s, grid.point, start_q=start_q)
    q, residual, _ = piece_joints(robot, path, None, sp)
    q_all, dq_all, ddq_all = joint_columns(robot, [path], [sp], [(q, residual)])
    sp = _with_joint_columns(sp, robot, q_all[0], dq_all[0], ddq_all[0])
    return sp, ([path], residual)


def _lookahead(fit, limits, robot, policy, bound, settings, start_q=None, ori=None):
    from nurbscli.curve.chord import segment_arc_lengths

    planned = _plan_pieces(fit, limits, robot, policy, settings, start_q, ori)
    path_plan, paths, sources, frames = planned
    sp = path_plan.setpoints
    arc = segment_arc_lengths(fit.curve, sp.u)
    fluct = feed_fluctuation(arc, np.diff(sp.s), limits.vmax * limits.period)
    masks = _piece_masks(path_plan, limits)
    lower = _bound(fit, limits, path_plan, sources, settings) if bound else None
    joints = None
    if robot is not None:
        sp, joints = _attach_joints(robot, path_plan, paths, limits, policy, frames)
    if ori is not None:
        from nurbscli.job.orientation_stage import with_orientation

        sp = with_orientation(sp, path_plan, frames)
    return sp, fluct, masks, "lookahead", path_plan, lower, joints


def _plan_pieces(fit, limits, robot, policy, settings, start_q=None, ori=None):
    """Plan the path piece by piece between its stops (the IK continued across
    them, the first piece from ``start_q``'s branch when given)."""
    from nurbscli.plan.grid import build_grid
    from nurbscli.plan.lookahead import grid_spacing, interpolate_lookahead
    from nurbscli.plan.path_plan import join_pieces
    from nurbscli.plan.stops import corner_knots, path_pieces, turn_backs

    curve = fit.curve
    spacing = grid_spacing(curve.length, limits, settings)
    detected = np.union1d(corner_knots(curve), turn_backs(curve, spacing))
    pieces, start_dwell = path_pieces(curve, fit.stops, detected)
    plans, paths, all_sources, start, frames, turns = [], [], [], start_q, [], []
    from nurbscli.robot.ik import PathPointError

    try:
        for piece in pieces:
            grid = build_grid(curve, spacing, settings, (piece.u0, piece.u1))
            sources, piece_frames = (), None
            if ori is not None:
                from nurbscli.job.orientation_stage import angular_sources
                from nurbscli.job.turn_stage import piece_turn

                piece_frames = ori.piece(piece, grid, frames[-1] if frames else None)
                if frames:
                    turn = piece_turn(
                        ori,
                        (frames[-1], piece_frames),
                        (len(plans) - 1, plans[-1]),
                        piece,
                        robot,
                        start,
                        limits.period,
                    )
                    if turn is not None:
                        turns.append(turn)
                        start = start if turn.end_q is None else turn.end_q
                frames.append(piece_frames)
            if robot is not None:
                from nurbscli.job.joint_stage import solve_piece

                path, sources = solve_piece(
                    robot, grid, limits, policy, start, settings, piece_frames
                )
                paths.append(path)
                start = path.q[-1]
            if ori is not None:
                sources = sources + angular_sources(ori, piece_frames, limits, settings)
            all_sources.append(sources)
            plans.append(
                interpolate_lookahead(
                    curve,
                    limits,
                    sources=sources,
                    grid=grid,
                    piece=piece,
                    feeds=fit.feeds,
                    settings=settings,
                )
            )
    except PathPointError as exc:  # named by the taught waypoint nearest to it
        from nurbscli.job.path_errors import at_waypoint

        s0 = float(curve.arc_length(np.array([piece.u0]))[0])
        raise at_waypoint(exc, fit, s0) from None
    path_plan = join_pieces(plans, pieces, start_dwell, limits.period, turns)
    return path_plan, paths, all_sources, frames


def _piece_masks(path_plan, limits) -> dict[str, np.ndarray]:
    per_piece = [binding_masks(p.setpoints, limits, p.speeds, p.grid.s) for p in path_plan.plans]
    names = list(dict.fromkeys(k for m in per_piece for k in m))
    return {
        k: path_plan.gather(
            [
                m.get(k, np.zeros(len(p.setpoints.t), dtype=bool))
                for m, p in zip(per_piece, path_plan.plans, strict=True)
            ],
            rest=False,
        )
        for k in names
    }


def _bound(fit, limits, path_plan, sources, settings) -> float:
    """The lower bound: each piece's (with its joint limits), plus the dwells."""
    from nurbscli.plan.bound import time_optimal_bound

    total = float(np.count_nonzero(path_plan.dwell)) * limits.period
    total += sum(turn.min_time for turn in path_plan.turns)
    for piece, piece_sources in zip(path_plan.pieces, sources, strict=True):
        total += time_optimal_bound(
            fit.curve,
            limits,
            sources=piece_sources,
            piece=piece,
            feeds=fit.feeds,
            settings=settings,
        )
    return total


def _attach_joints(robot, path_plan, paths, limits, policy, frames=()):
    """Joint columns on the joined setpoints, and (paths, residual, orientation
    residual) for the summary."""
    from nurbscli.job.joint_stage import joint_columns, piece_joints
    from nurbscli.robot.joint_limits import first_violation

    runs = [p.setpoints for p in path_plan.plans]
    frames = list(frames) or [None] * len(paths)
    joints = [
        piece_joints(robot, path, plan, sp, f)
        for path, plan, sp, f in zip(paths, path_plan.plans, runs, frames, strict=True)
    ]
    q_all, dq_all, ddq_all = joint_columns(robot, paths, runs, joints)
    columns = [
        path_plan.fill_turns(path_plan.gather(v, rest=r), [getattr(x, k) for x in path_plan.turns])
        for v, r, k in ((q_all, None, "q"), (dq_all, 0.0, "dq"), (ddq_all, 0.0, "ddq"))
    ]
    sp = _with_joint_columns(path_plan.setpoints, robot, *columns)
    if policy is JointLimitPolicy.ERROR:
        first_violation(robot, sp, sp.q, limits.amax is not None)
    return sp, (paths, max(j[1] for j in joints), max(j[2] for j in joints))


def _with_joint_columns(sp, robot, q, dq, ddq):
    from nurbscli.robot.joint_limits import joint_names, joint_units

    return sp.with_joints(q, dq, ddq, joint_names(robot), joint_units(robot))


def _warn_steps(sp, path_plan, period: float) -> None:
    """Without an acceleration bound the feed steps to 0 at the stops: say how hard."""
    from nurbscli.curve.nurbs import row_norms
    from nurbscli.errors import warn

    acc = row_norms(np.diff(sp.xyz, 2, axis=0)) / period**2
    rows = np.array([round(t / period) for t, _ in path_plan.stops])
    near = np.unique(np.clip(np.concatenate([rows - 1, rows, rows + 1]) - 1, 0, len(acc) - 1))
    peak = float(acc[near].max()) if len(acc) else 0.0
    warn(
        f"no --amax: the feed steps to 0 at {len(path_plan.stops)} stops "
        f"(finite-difference |a| up to {peak:.3g} m/s^2)"
    )


def setpoint_meta(
    fit: Fit, limits: Limits, label: str, source, name, robot, stops=(), ori=None
) -> SetpointMeta:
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
        stops=[[t, u] for t, u in stops] if stops else None,
        **robot_keys,
        **({} if ori is None else ori.meta_keys()),
    )
