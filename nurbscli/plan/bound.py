"""The tool's own lower bound on the traversal time, for the summary's ratio."""

from __future__ import annotations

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
    """
    spacing = grid_spacing(curve.length, limits, settings) / settings.bound_grid_refine
    grid = build_grid(curve, spacing, settings, None if piece is None else (piece.u0, piece.u1))
    cons = PathConstraints(speeds=feed_limits(grid, feeds))
    for source in sources:
        cons = cons + source.on_grid(grid)
    speed = cons.speed_limit(len(grid.s))
    speed = speed.clip(max=limits.vmax)
    speed = speed.clip(max=chord_speed_limit(grid.kappa, limits.tol, limits.period))
    bounds = cons.bounds
    rest = limits.amax is not None or bool(bounds)
    if limits.amax is not None:
        circle = CirclePolygon(
            kappa=grid.kappa,
            amax=limits.amax,
            edges=settings.accel_polygon_edges,
            inscribed=False,
        )
        bounds = (circle, *bounds)
    b = plan_speed(grid.s, speed, bounds, rest_ends=rest, settings=settings)
    return profile_from_speed(grid.s, b).duration
