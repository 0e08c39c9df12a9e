"""The tool's own lower bound on the traversal time, for the summary's ratio."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nurbscli.curve.fitting import SegmentFeed
from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.plan.chord_limit import chord_speed_limit
from nurbscli.plan.constraints import CirclePolygon, PathConstraints, PathLimit
from nurbscli.plan.grid import build_grid
from nurbscli.plan.limits import Limits
from nurbscli.plan.lookahead import feed_limits, grid_spacing
from nurbscli.plan.profile import profile_from_speed
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings
from nurbscli.plan.stops import Piece
from nurbscli.plan.topp import plan_speed


def time_optimal_bound(
    curve: NurbsCurve,
    limits: Limits,
    *,
    sources: tuple[PathLimit, ...] = (),
    piece: Piece | None = None,
    feeds: tuple[SegmentFeed, ...] = (),
    settings: PlannerSettings = DEFAULT_PLANNER,
) -> float:
    """The tool's own fine-grid lower bound on the traversal time [s].

    A relaxation of what the look-ahead plans: the chord limit from the
    curvature at each node (no window, full tol), |a| <= amax as a
    circumscribed polygon, no jerk limit, no period lock; on a grid
    ``bound_grid_refine`` times finer. The sources (joint limits) are
    evaluated on that grid. With ``piece``, the bound of that stretch.

    A long stretch is bounded in windows of about ``bound_window_nodes`` nodes,
    each with its ends free where it meets its neighbours (at rest only at
    the stretch's own ends). Dropping the coupling of the speeds at those
    joints is a further relaxation, so the sum stays a lower bound; it is
    looser only within an acceleration distance of a joint.
    """
    spacing = grid_spacing(curve.length, limits, settings) / settings.bound_grid_refine
    u0, u1 = curve.domain if piece is None else (piece.u0, piece.u1)
    s0, s1 = curve.arc_length(np.array([u0, u1]))
    count = max(int(np.ceil((s1 - s0) / (settings.bound_window_nodes * spacing))), 1)
    ends = _window_ends(curve, (u0, u1), np.linspace(s0, s1, count + 1))
    total = 0.0
    for k in range(len(ends) - 1):
        window = (float(ends[k]), float(ends[k + 1]))
        offset = 0.0 if k == 0 else float(curve.arc_length(ends[k : k + 1])[0] - s0)
        outer = (k == 0, k == len(ends) - 2)
        where = (window, offset, outer, spacing)
        total += _window_bound(curve, limits, where, sources, feeds, settings)
    return total


def _window_bound(curve, limits, where, sources, feeds, settings) -> float:
    """The bound [s] of one window, ``where`` = (its (u0, u1), its offset [m]
    into its piece (the sources see the piece's arc length), whether each
    end is the piece's (at rest there with bounded accelerations), the grid
    spacing [m])."""
    window, offset, outer, spacing = where
    grid = build_grid(curve, spacing, settings, window)
    cons = PathConstraints(speeds=feed_limits(grid, feeds))
    # the sources see the piece's arc length; the plan keeps the window's own
    # (its short intervals exact, not rounded at the offset's magnitude)
    in_piece = replace(grid, s=grid.s + offset) if offset else grid
    for source in sources:
        cons = cons + source.on_grid(in_piece)
    speed = cons.speed_limit(len(grid.s))
    speed = speed.clip(max=limits.vmax)
    speed = speed.clip(max=chord_speed_limit(grid.kappa, limits.tol, limits.period))
    bounds = cons.bounds
    if limits.amax is not None:
        circle = CirclePolygon(
            kappa=grid.kappa,
            amax=limits.amax,
            edges=settings.accel_polygon_edges,
            inscribed=False,
        )
        bounds = (circle, *bounds)
    rest = limits.amax is not None or bool(bounds)
    rests = (rest and outer[0], rest and outer[1])
    b = plan_speed(grid.s, speed, bounds, rest_ends=rests, settings=settings)
    return profile_from_speed(grid.s, b).duration


def _window_ends(curve: NurbsCurve, stretch: tuple[float, float], s_ends: np.ndarray) -> np.ndarray:
    """The windows' end parameters, (K+1,): the stretch's ends and, between
    them, the parameters at arc lengths ``s_ends[1:-1]``, each moved to the
    nearest knot when one lies within half a window (so no window starts a
    hair from a knot, with a sliver of a span for its first interval)."""
    u0, u1 = stretch
    joints = curve.param_at_length(s_ends[1:-1])
    bp = curve.breakpoints
    inner = bp[(bp > u0) & (bp < u1)]
    if inner.size and joints.size:
        k = np.searchsorted(inner, joints)
        lo, hi = inner[np.maximum(k - 1, 0)], inner[np.minimum(k, inner.size - 1)]
        pick = np.where(np.abs(joints - lo) <= np.abs(hi - joints), lo, hi)
        half = 0.5 * (u1 - u0) / (joints.size + 1)
        joints = np.unique(np.where(np.abs(pick - joints) <= half, pick, joints))
    return np.concatenate([[u0], joints, [u1]])
