"""The look-ahead interpolator: plan on the grid, sample at the servo period, verify.

Data flow: curve -> grid -> constraints (Cartesian and every PathLimit) ->
time-optimal (or jerk-limited) profile -> period-locked samples -> u(s) ->
true chord check and every limit's check on the samples -> re-plan the few
places that need it (a jerk-limited re-plan starts from the previous plan).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.fitting import SegmentFeed
from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.errors import InfeasibleError
from nurbscli.plan.chord_limit import chord_points, chord_speeds
from nurbscli.plan.constraints import PathConstraints, PathLimit, SpeedLimit, Violations
from nurbscli.plan.feed_profile import FeedPlan, plan_profile
from nurbscli.plan.grid import PathGrid, build_grid, refined
from nurbscli.plan.guards import check_setpoints
from nurbscli.plan.limits import Limits
from nurbscli.plan.rows import SetpointRows
from nurbscli.plan.sampler import period_lock
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings
from nurbscli.plan.stops import Piece
from nurbscli.plan.verify import check_round, difference_segments


@dataclass(frozen=True, kw_only=True, eq=False)
class Plan:
    """Everything the look-ahead produced, for the summary and for IK.

    Attributes
    ----------
    rows : the final setpoints and each source's check data at them, chunk by
        chunk (:class:`~nurbscli.plan.rows.SetpointRows`)
    setpoints : the final setpoints, whole (joined from ``rows`` when asked)
    grid, time_scale : the planning grid, the period-lock stretch
    feed : the planned feed (its ``profile``: a Profile, or with jmax a
        DoubleSProfile or JerkProfile; its ``jerk``: the sequential-LP plan)
    chord_speed, speed_limit : (M,) [m/s] the chord limit and the final speed limit
    speeds : the named speed limits on the grid (vmax, chord, joint_vmax, ...)
    rounds : planning rounds used
    checks : the last round's result of each source's check, whole (its data reusable)
    """

    rows: SetpointRows
    grid: PathGrid
    feed: FeedPlan
    time_scale: float
    chord_speed: np.ndarray
    speed_limit: np.ndarray
    speeds: tuple[SpeedLimit, ...]
    rounds: int

    @property
    def setpoints(self) -> Setpoints:
        return self.rows.joined()[0]

    @property
    def checks(self) -> tuple[Violations, ...]:
        return tuple(Violations.none(data) for data in self.rows.joined()[1:])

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
    chord = chord_points(grid, limits, settings)
    if chord is not None:
        # rebinding frees the coarse grid (its caller hands it over): on a long
        # path the grid is the largest thing the plan holds
        grid = refined(grid, chord.s_new)
    v_chord = chord_speeds(grid, chord, limits, settings)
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
        result = check_round(curve, grid, feed.profile, limits, stops, sources, rounds, settings)
        if result.over.size == 0:
            return Plan(
                rows=result.rows,
                grid=grid,
                feed=feed,
                time_scale=period_lock(feed.profile.duration, limits.period)[1],
                chord_speed=v_chord,
                speed_limit=np.minimum(speed, cap),
                speeds=cons.speeds,
                rounds=rounds,
            )
        result.rows.close()
        cap_values(cap, grid.s, result.segments, result.ratio)
    raise _still_over(result.first, limits, settings)


def feed_limits(grid: PathGrid, feeds: tuple[SegmentFeed, ...]) -> tuple[SpeedLimit, ...]:
    """The segment feeds as one speed limit on the grid's nodes (none without feeds)."""
    if not feeds:
        return ()
    limit = np.full(len(grid.u), np.inf)
    for feed in feeds:
        inside = (grid.u >= feed.u0) & (grid.u <= feed.u1)
        limit[inside] = np.minimum(limit[inside], feed.vmax)
    return (SpeedLimit(name="feed", limit=limit),) if np.isfinite(limit).any() else ()


def _still_over(first: tuple[float, float], limits: Limits, settings: PlannerSettings):
    rounds = settings.replan_rounds
    err, t = first
    if err > limits.tol:
        return InfeasibleError(
            f"chord error {err * 1e6:.3f} um > tol {limits.tol * 1e6:.3f} um at t = {t:.4f} s after {rounds} re-plans",
            expected="a larger tolerance or a smoother path",
        )
    return InfeasibleError(
        f"|a| or a joint's rate is still over its limit at t = {t:.4f} s after {rounds} re-plans",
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
    cap_values(cap, grid_s, difference_segments(sp, over, span), ratio)


def cap_values(cap: np.ndarray, grid_s: np.ndarray, segments: np.ndarray, ratio) -> None:
    """:func:`cap_segments` from each difference's (feed0, feed1, s0, s1), (K, 4)
    [m/s, m] (:func:`~nurbscli.plan.verify.difference_segments`)."""
    value = ratio * np.maximum(segments[:, 1], segments[:, 0])
    first = np.maximum(np.searchsorted(grid_s, segments[:, 2], side="right") - 1, 0)
    count = (
        np.minimum(np.searchsorted(grid_s, segments[:, 3], side="left") + 1, len(grid_s)) - first
    )
    nodes = np.repeat(first, count) + (
        np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    )
    np.minimum.at(cap, nodes, np.repeat(value, count))
