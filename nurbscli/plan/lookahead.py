"""The look-ahead interpolator: plan on the grid, sample at the servo period, verify.

Data flow: curve -> grid -> constraints (Cartesian and every PathLimit) ->
time-optimal (or jerk-limited) profile -> period-locked samples -> u(s) ->
true chord check and every limit's check on the samples -> re-plan the few
places that need it (a jerk-limited re-plan starts from the previous plan).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nurbscli.curve.fitting import SegmentFeed
from nurbscli.curve.nurbs import NurbsCurve, row_norms
from nurbscli.errors import InfeasibleError
from nurbscli.plan.chord_limit import chord_limit
from nurbscli.plan.constraints import PathConstraints, PathLimit, SpeedLimit, Violations
from nurbscli.plan.feed_profile import FeedPlan, plan_profile
from nurbscli.plan.grid import PathGrid, build_grid
from nurbscli.plan.guards import check_setpoints
from nurbscli.plan.limits import Limits
from nurbscli.plan.sampler import sample_profile
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings
from nurbscli.plan.stops import Piece


@dataclass(frozen=True, kw_only=True, eq=False)
class Plan:
    """Everything the look-ahead produced, for the summary and for IK.

    Attributes
    ----------
    setpoints : the final setpoints
    grid, time_scale : the planning grid, the period-lock stretch
    feed : the planned feed (its ``profile``: a Profile, or with jmax a
        DoubleSProfile or JerkProfile; its ``jerk``: the sequential-LP plan)
    chord_speed, speed_limit : (M,) [m/s] the chord limit and the final speed limit
    speeds : the named speed limits on the grid (vmax, chord, joint_vmax, ...)
    rounds : planning rounds used
    checks : the last round's result of each source's check (its data reusable)
    """

    setpoints: Setpoints
    grid: PathGrid
    feed: FeedPlan
    time_scale: float
    chord_speed: np.ndarray
    speed_limit: np.ndarray
    speeds: tuple[SpeedLimit, ...]
    rounds: int
    checks: tuple[Violations, ...] = field(default=())

    @property
    def profile(self):
        """The time profile of the planned feed (before the period lock)."""
        return self.feed.profile


def grid_spacing(
    curve_length: float, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> float:
    """Grid spacing [m]: a few servo steps, and at least ``grid_min_nodes`` nodes a path."""
    return min(
        settings.grid_steps_per_node * limits.vmax * limits.period,
        curve_length / settings.grid_min_nodes,
    )


def interpolate_lookahead(
    curve: NurbsCurve,
    limits: Limits,
    *,
    sources: tuple[PathLimit, ...] = (),
    grid: PathGrid | None = None,
    piece: Piece | None = None,
    feeds: tuple[SegmentFeed, ...] = (),
    settings: PlannerSettings = DEFAULT_PLANNER,
) -> Plan:
    """Servo setpoints along the curve (or one piece of it), time-optimal under the limits.

    Parameters
    ----------
    curve : NurbsCurve
    limits : Limits
    sources : PathLimits (joint limits) whose constraints join the Cartesian
        ones and whose checks of the samples are re-planned like the chord.
    grid : the planning grid (built from the curve, or the piece, when not given)
    piece : the stretch between two stops to plan (default: the whole curve)
    feeds : segment speed limits, on the nodes within their parameter range
    settings : PlannerSettings

    Returns
    -------
    Plan
        The setpoints (t = k*T; first row at the curve's start, last row
        exactly its end) with the TRUE chord error of every segment <= tol.

    Raises
    ------
    InfeasibleError
        When a limit cannot be met after ``replan_rounds`` re-plans.
    """
    stops = (False, False) if piece is None else (piece.rest_start, piece.rest_end)
    if grid is None:
        u_range = None if piece is None else (piece.u0, piece.u1)
        grid = build_grid(curve, grid_spacing(curve.length, limits, settings), settings, u_range)
    grid, v_chord = chord_limit(grid, limits, settings)
    cons = PathConstraints(
        speeds=(
            SpeedLimit(name="vmax", limit=np.full(len(grid.s), limits.vmax)),
            SpeedLimit(name="chord", limit=v_chord),
            *feed_limits(grid, feeds),
        )
    )
    for source in sources:
        cons = cons + source.on_grid(grid)
    speed = cons.speed_limit(len(grid.s))
    cap = np.full(len(grid.s), np.inf)  # re-planning caps on the speed limit [m/s]
    feed = None
    for rounds in range(1, settings.replan_rounds + 1):
        feed = plan_profile(grid, np.minimum(speed, cap), limits, cons, settings, feed)
        check_setpoints(feed.profile.duration, limits, settings, "the planned feed")
        sp, lam = sample_profile(curve, grid, feed.profile, limits, stops)
        checks = tuple(source.check(sp) for source in sources)
        over, ratio, span = _violations(sp, limits, checks, rounds, settings)
        if over.size == 0:
            return Plan(
                setpoints=sp,
                grid=grid,
                feed=feed,
                time_scale=lam,
                chord_speed=v_chord,
                speed_limit=np.minimum(speed, cap),
                speeds=cons.speeds,
                rounds=rounds,
                checks=checks,
            )
        cap_segments(cap, grid.s, sp, over, ratio, span)
    raise _still_over(sp, int(over[0]), limits, settings)


def feed_limits(grid: PathGrid, feeds: tuple[SegmentFeed, ...]) -> tuple[SpeedLimit, ...]:
    """The segment feeds as one speed limit on the grid's nodes (none without feeds)."""
    if not feeds:
        return ()
    limit = np.full(len(grid.u), np.inf)
    for feed in feeds:
        inside = (grid.u >= feed.u0) & (grid.u <= feed.u1)
        limit[inside] = np.minimum(limit[inside], feed.vmax)
    return (SpeedLimit(name="feed", limit=limit),) if np.isfinite(limit).any() else ()


def _violations(sp, limits, checks, rounds, settings):
    """Setpoints over a limit, the speed factor each needs (with the round's
    margin) and the span of setpoints before each that its difference reaches.

    With a jerk limit the plan honours jerk, so the speed, the tangential
    jerk and every check's ``jerk`` part (the joints') are checked too."""
    err = sp.chord_error
    over = np.flatnonzero(err > limits.tol)
    # the margin grows with the rounds (to at most a halving per round):
    # re-planning moves the samples, and tiny new excesses elsewhere must not
    # exhaust the rounds. Termination: the caps only ever decrease (each round
    # caps an offending segment's nodes at a factor < 1 of the feed it had),
    # and as the feed on a stretch tends to 0 every check there is met (the
    # chord error falls with the square of the step, the centripetal and the
    # joints' speed terms with the feed; the tangential terms are the plan's
    # own, within its bounds), so a path the limits allow at some feed is met
    # within the rounds; only a path no feed can follow exhausts them.
    margin = min(settings.chord_tol_margin * 2.0 ** (rounds - 1), 0.5)
    ratio = np.sqrt(limits.tol * (1.0 - margin) / err[over])
    span = np.ones(over.size, dtype=np.int64)
    found = list(checks)
    if limits.jmax is not None:
        found += [c.jerk for c in checks if c.jerk is not None]
        found += [cartesian_violations(sp, limits, settings), jerk_violations(sp, limits, settings)]
        found.append(speed_violations(sp, limits, settings))
    for check in found:
        over = np.concatenate([over, check.index])
        ratio = np.concatenate([ratio, check.factor * (1.0 - margin)])
        span = np.concatenate([span, np.full(check.index.size, check.span, dtype=np.int64)])
    return over, ratio, span


def _still_over(sp: Setpoints, k: int, limits: Limits, settings: PlannerSettings):
    rounds = settings.replan_rounds
    if sp.chord_error[k] > limits.tol:
        return InfeasibleError(
            f"chord error {sp.chord_error[k] * 1e6:.3f} um > tol {limits.tol * 1e6:.3f} um at t = {sp.t[k]:.4f} s after {rounds} re-plans",
            expected="a larger tolerance or a smoother path",
        )
    return InfeasibleError(
        f"|a| or a joint's rate is still over its limit at t = {sp.t[k]:.4f} s after {rounds} re-plans",
        expected="limits the path can meet",
    )


def cap_segments(
    cap: np.ndarray,
    grid_s: np.ndarray,
    sp: Setpoints,
    over: np.ndarray,
    ratio: np.ndarray,
    span: np.ndarray | int = 1,
) -> None:
    """Cap the speed limit, in place, on the nodes around each offending difference.

    The difference at k reaches from setpoint k - span to k (span 1: a
    segment); its cap is ratio times the largest feed it had there, so the
    re-plan slows it down even where it was not at the limit.
    """
    span = np.broadcast_to(np.asarray(span, dtype=np.int64), np.shape(over))
    over = np.maximum(over, span)
    back = np.maximum(over - span, 0)
    value = ratio * np.max([sp.feed[np.maximum(over - d, back)] for d in range(4)], axis=0)
    first = np.maximum(np.searchsorted(grid_s, sp.s[back], side="right") - 1, 0)
    count = np.minimum(np.searchsorted(grid_s, sp.s[over], side="left") + 1, len(grid_s)) - first
    nodes = np.repeat(first, count) + (
        np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    )
    np.minimum.at(cap, nodes, np.repeat(value, count))


def cartesian_violations(
    sp: Setpoints, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Violations:
    """Setpoints where the servo's |second difference of x|/T^2 exceeds amax.

    The factor sqrt(amax/|a|) is what a centripetal excess needs (it scales
    with the square of the speed).
    """
    if limits.amax is None:
        return Violations.none()
    T = limits.period
    acc = row_norms(np.diff(sp.xyz, 2, axis=0)) / T**2
    ratio = limits.amax / np.maximum(acc, 1e-300)
    bad = np.flatnonzero(ratio * (1.0 + settings.cartesian_check_margin) < 1.0)
    return Violations(index=bad + 1, factor=np.sqrt(ratio[bad]))


def speed_violations(
    sp: Setpoints, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Violations:
    """Segments whose |first difference of x|/T exceeds vmax (factor vmax/speed)."""
    v = row_norms(np.diff(sp.xyz, axis=0)) / limits.period
    ratio = limits.vmax / np.maximum(v, 1e-300)
    bad = np.flatnonzero(ratio * (1.0 + settings.cartesian_check_margin) < 1.0)
    return Violations(index=bad + 1, factor=ratio[bad])


def jerk_violations(
    sp: Setpoints, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Violations:
    """Setpoints whose |third difference of s|/T^3 exceeds jmax.

    The factor (jmax/jerk)^(1/3): the tangential jerk scales with the cube
    of the speed. Index k names the last setpoint of the difference (span 3).
    """
    if limits.jmax is None or len(sp.s) < 4:
        return Violations.none()
    jerk = np.abs(np.diff(sp.s, 3)) / limits.period**3
    ratio = limits.jmax / np.maximum(jerk, 1e-300)
    bad = np.flatnonzero(ratio * (1.0 + settings.cartesian_check_margin) < 1.0)
    return Violations(index=bad + 3, factor=np.cbrt(ratio[bad]), span=3)
