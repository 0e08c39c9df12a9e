"""The feed profile on the grid: time-optimal under the constraints, jerk-limited with jmax.

Without a jerk limit the profile is the TOPP solution itself (constant
acceleration per interval). With one, it is the jerk-limited plan of
nurbscli.plan.jerk: the analytic double-S where that meets every limit of
the piece (then it is the piece's optimum: it is the optimum of the
tangential limits alone), else the sequential LP near the jerk-limited
optimum; a re-plan after a failed check of the samples starts from the
previous plan (the speed only comes down).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.nurbs import curvature_from_derivatives
from nurbscli.plan.constraints import CirclePolygon, PathConstraints, accel_interval
from nurbscli.plan.jerk import DoubleSProfile, JerkPlan, JerkProblem, JerkProfile, plan_jerk, replan
from nurbscli.plan.limits import Limits
from nurbscli.plan.path_grid import PathGrid
from nurbscli.plan.profile import Profile, profile_from_speed
from nurbscli.plan.settings import PlannerSettings
from nurbscli.plan.topp import plan_speed

# The double-S is the plan of a piece when it meets every row at the nodes
# within this share of the row's size (round-off: on a line its acceleration
# IS amax, the polygon's pure-tangential vertex).
DOUBLE_S_ROUNDOFF = 1e-9

# Bisection steps locating the double-S's node times (2^-60 of its duration).
NODE_TIME_STEPS = 60


@dataclass(frozen=True, kw_only=True, eq=False)
class FeedPlan:
    """A planned feed: the time profile, and the jerk-limited plan behind it.

    Attributes
    ----------
    profile : Profile (acceleration-limited), DoubleSProfile or JerkProfile (jerk-limited)
    jerk : the sequential-LP plan (for a re-plan), None otherwise
    """

    profile: Profile | DoubleSProfile | JerkProfile
    jerk: JerkPlan | None = None


def plan_profile(
    grid: PathGrid,
    speed: np.ndarray,
    limits: Limits,
    cons: PathConstraints,
    settings: PlannerSettings,
    previous: FeedPlan | None = None,
) -> FeedPlan:
    """The time profile on the grid under the speed limit (M,) [m/s] and the constraints.

    With an acceleration bound (Cartesian or a joint's) the profile starts
    and ends at rest: a standing robot cannot jump to speed; with a jerk
    limit also at zero acceleration. Without one it runs at its limit to the
    very end, and a stop is a step of the feed to 0 there (the sampler
    writes it). ``previous`` is the last round's plan when this is a re-plan.
    """
    s = grid.s
    bounds = cons.bounds
    if limits.amax is not None:
        circle = CirclePolygon(
            kappa=grid.kappa, amax=limits.amax, edges=settings.accel_polygon_edges
        )
        bounds = (circle, *bounds)
    if limits.jmax is None:
        rest = limits.amax is not None or bool(cons.bounds)
        b = plan_speed(s, speed, bounds, rest_ends=rest, settings=settings)
        return FeedPlan(profile=profile_from_speed(s, b))
    prob = JerkProblem(
        s=s,
        speed_limit=speed,
        bounds=bounds,
        jerks=cons.jerks,
        jmax=limits.jmax,
        amax=limits.amax,
        kappa_at=curvature_at(grid),
    )
    if previous is not None and previous.jerk is not None:
        try:
            plan = replan(previous.jerk, prob, settings)
            return FeedPlan(profile=plan.profile, jerk=plan)
        except RuntimeError:
            # the repair's windows could not meet the lowered limits from the
            # previous plan's borders: plan the lowered problem afresh
            pass
    line = double_s_plan(prob)
    if line is not None:
        return FeedPlan(profile=line)
    plan = plan_jerk(prob, settings)
    return FeedPlan(profile=plan.profile, jerk=plan)


def curvature_at(grid: PathGrid):
    """s (N,) -> the curve's curvature there (N,) [1/m], through the grid's map u(s)."""

    def kappa_at(s: np.ndarray) -> np.ndarray:
        _, d1, d2 = grid.curve.derivatives(grid.param_at(s), 2)
        with np.errstate(invalid="ignore", divide="ignore"):
            kappa = curvature_from_derivatives(d1, d2)
        return np.where(np.isfinite(kappa), kappa, 0.0)

    return kappa_at


def double_s_plan(prob: JerkProblem) -> DoubleSProfile | None:
    """The analytic double-S over the piece, when it meets every limit at the nodes.

    It is the time-optimal move under the tangential limits alone (a
    constant speed limit, |s''| <= amax, |s'''| <= jmax), a relaxation of
    the piece's problem, so where it also meets the |a| polygon (a straight
    piece), the joints' rows and their jerk rows at every node, it is the
    piece's optimum. None where the speed limit varies along the piece or a
    row fails (the sequential LP plans it then).
    """
    v_top = float(np.min(prob.speed_limit))
    if not (np.max(prob.speed_limit) <= v_top * (1.0 + 1e-12) and np.isfinite(v_top)):
        return None
    line = DoubleSProfile.of(float(prob.s[-1]), v_top, prob.amax, prob.jmax)
    _, v, a, jerk = line.evaluate(node_times(line, prob.s))
    b = v * v
    lo, hi = accel_interval(prob.bounds, b)
    slack = DOUBLE_S_ROUNDOFF * prob.amax
    if np.any(a > hi + slack) or np.any(a < lo - slack):
        return None
    moving = v > 0.0
    for rows in prob.jerks:
        k, ca, cx, c = (r[moving] for r in rows.rows(len(prob.s)))
        dads = (jerk[moving] / v[moving])[:, None]
        value = np.abs(k * dads + ca * a[moving, None] + cx * b[moving, None]) * v[moving, None]
        if np.any(value > c * (1.0 + DOUBLE_S_ROUNDOFF)):
            return None
    return line


def node_times(line: DoubleSProfile, s: np.ndarray) -> np.ndarray:
    """The times at which the double-S passes the positions s (N,), by bisection."""
    lo, hi = np.zeros(len(s)), np.full(len(s), line.duration)
    for _ in range(NODE_TIME_STEPS):
        mid = 0.5 * (lo + hi)
        ahead = line.evaluate(mid)[0] < s
        lo, hi = np.where(ahead, mid, lo), np.where(ahead, hi, mid)
    return 0.5 * (lo + hi)
