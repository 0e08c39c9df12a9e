"""The interpolation stage: a curve (and a robot) to setpoints, their summary and metadata.

It computes; it writes nothing (``nurbscli.io`` does).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.fitting import Fit
from nurbscli.errors import InputError
from nurbscli.job.path_stream import PathRun, SetpointStream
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
from nurbscli.plan.rows import take_rows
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
    """The result of the interpolation stage.

    ``rows`` are the setpoints chunk by chunk (``rows.chunks()``, re-readable:
    a long run is never whole in memory); ``setpoints`` joins them.
    """

    rows: SetpointStream
    summary: Summary
    meta: SetpointMeta
    plan: PathRun | None = None

    @property
    def setpoints(self) -> Setpoints:
        return self.rows.setpoints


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
    if options.scheduler is Scheduler.LOOKAHEAD:
        args = (fit, limits, robot, joint_limits, bound, settings, start)
        return _lookahead(*args, source=source, name=name, ori=ori)
    _paper_allowed(fit)
    result = _paper(fit, limits, options, robot, bound, settings, start_q)
    sp, fluct, masks, label, path_plan, lower, joints = result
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
    if limits.amax is None and stops:
        _warn_steps(sp, path_plan, limits.period)
    meta = setpoint_meta(fit, limits, label, source, name, robot, stops)
    if robot is not None:
        from nurbscli.job.approach_stage import finish_joints

        at_rest = limits.amax is not None and options.scheduler is Scheduler.LOOKAHEAD
        sp, summary, meta = finish_joints(
            robot, sp, summary, meta, start, limits.period, starts_at_rest=at_rest, tool=limits
        )
    return Interpolation(rows=SetpointStream(whole=sp), summary=summary, meta=meta, plan=path_plan)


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


def _lookahead(fit, limits, robot, policy, bound, settings, start, *, source, name, ori=None):
    """The look-ahead stage, planned once and read chunk by chunk."""
    from nurbscli.job.summary_stream import stream_summary

    start_q = None if start is None else start.q
    run, bounds = _plan_pieces(fit, limits, robot, policy, settings, start_q, ori, bound)
    lower = _bound_total(run, bounds, limits.period) if bound else None
    summary, fig = stream_summary(run, fit.curve, limits, lower_bound=lower)
    if robot is not None and policy is JointLimitPolicy.ERROR:
        from nurbscli.robot.joint_limits import first_violation

        whole = SetpointStream(run=run).setpoints  # (error mode: the run in memory)
        first_violation(robot, whole, whole.q, limits.amax is not None)
    if limits.amax is None and run.stops:
        _warn_steps(run, limits.period)
    meta = setpoint_meta(fit, limits, "lookahead", source, name, robot, run.stops, ori)
    prefix = None
    if robot is not None:
        from nurbscli.job.approach_stage import finish_stream

        first = take_rows(next(run.chunks()), 0, 1)
        prefix, summary, meta = finish_stream(
            robot,
            first,
            fig.last,
            summary,
            meta,
            start,
            limits.period,
            starts_at_rest=limits.amax is not None,
            tool=limits,
        )
    rows = SetpointStream(run=run, prefix=prefix)
    return Interpolation(rows=rows, summary=summary, meta=meta, plan=run)


def _plan_pieces(fit, limits, robot, policy, settings, start_q=None, ori=None, bound=False):
    """Plan the path piece by piece between its stops (the IK continued across
    them, the first piece from ``start_q``'s branch when given); with ``bound``
    each piece's time-optimal bound [s] too, before its plan (so its fine
    grid is never held together with the plan's arrays)."""
    from nurbscli.job.path_stream import plan_run
    from nurbscli.job.turn_stage import end_turn, turn_before
    from nurbscli.plan.grid import build_grid
    from nurbscli.plan.lookahead import grid_spacing, interpolate_lookahead
    from nurbscli.plan.stops import corner_knots, path_pieces, turn_backs

    curve = fit.curve
    spacing = grid_spacing(curve.length, limits, settings)
    detected = np.union1d(corner_knots(curve), turn_backs(curve, spacing))
    pieces, start_dwell = path_pieces(curve, fit.stops, detected)
    plans, paths, bounds, start, frames, turns = [], [], [], start_q, [], []
    from nurbscli.robot.ik import PathPointError

    try:
        for piece in pieces:
            grid = build_grid(curve, spacing, settings, (piece.u0, piece.u1))
            sources, piece_frames = (), None
            if ori is not None:
                piece_frames = ori.piece(piece, grid, frames[-1] if frames else None)
                where = (frames[-1:], plans, piece, grid.point[0])
                slow = policy is JointLimitPolicy.SLOW
                turn = turn_before(ori, piece_frames, where, robot, start, limits.period, slow)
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
                from nurbscli.job.orientation_stage import angular_sources

                sources = sources + angular_sources(ori, piece_frames, limits, settings)
            if bound:
                bounds.append(_piece_bound(fit, limits, piece, sources, settings))
            # handed over, not kept here: the coarse grid is freed once refined
            held, grid = [grid], None
            plans.append(
                interpolate_lookahead(
                    curve,
                    limits,
                    sources=sources,
                    grid=held.pop(),
                    piece=piece,
                    feeds=fit.feeds,
                    settings=settings,
                )
            )
        if ori is not None:  # a turn in place after the path arrives
            last = (len(plans) - 1, plans[-1].rows.last)
            slow = policy is JointLimitPolicy.SLOW
            turn = end_turn(ori, frames[-1], last, robot, start, limits.period, slow)
            turns += [] if turn is None else [turn]
    except PathPointError as exc:  # named by the taught waypoint nearest to it
        from nurbscli.job.path_errors import at_waypoint

        s0 = float(curve.arc_length(np.array([piece.u0]))[0])
        raise at_waypoint(exc, fit, s0) from None
    angular = None if ori is None else ori.angular
    args = (plans, pieces, paths, robot, limits, start_dwell, settings, frames, angular, turns)
    return plan_run(*args), bounds


def _piece_bound(fit, limits, piece, sources, settings) -> float:
    """One piece's time-optimal lower bound [s] (with its joint and angular limits)."""
    from nurbscli.plan.bound import time_optimal_bound

    return time_optimal_bound(
        fit.curve, limits, sources=sources, piece=piece, feeds=fit.feeds, settings=settings
    )


def _bound_total(run, bounds, period: float) -> float:
    """The lower bound: the dwells, the turns' shortest times, plus each piece's
    (summed in path order, as the whole run's)."""
    total = float(run.dwell_rows) * period
    total += sum(turn.min_time for turn in run.turns)
    for value in bounds:
        total += value
    return total


def _with_joint_columns(sp, robot, q, dq, ddq):
    from nurbscli.robot.joint_limits import joint_names, joint_units

    return sp.with_joints(q, dq, ddq, joint_names(robot), joint_units(robot))


def _warn_steps(run, period: float) -> None:
    """Without an acceleration bound the feed steps to 0 at the stops: say how hard."""
    from nurbscli.curve.nurbs import row_norms
    from nurbscli.errors import warn

    rows = np.array([round(t / period) for t, _ in run.stops])
    near = np.concatenate([rows - 1, rows, rows + 1]) - 1  # the second differences there
    near = np.unique(np.clip(near, 0, run.count - 3))
    peak, seen, tail = 0.0, 0, None
    for sp in run.chunks():
        xyz = sp.xyz if tail is None else np.concatenate([tail, sp.xyz])
        first = seen - (0 if tail is None else len(tail))
        acc = row_norms(np.diff(xyz, 2, axis=0)) / period**2
        at = near[(near >= first) & (near < first + len(acc))] - first
        peak = max([peak, *acc[at].tolist()])
        seen += sp.count
        tail = xyz[-2:]
    warn(
        f"no --amax: the feed steps to 0 at {len(run.stops)} stops "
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
