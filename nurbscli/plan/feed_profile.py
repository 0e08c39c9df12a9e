"""The feed profile on the grid: time-optimal under the constraints, jerk-filtered with jmax.

Without a jerk limit the profile is the TOPP solution itself. With one, the
acceleration-limited profile is filtered by a moving average of length
Tj >= max|a(t) - a(t - Tj)|/jmax (nurbscli.plan.profile), planned under speed
limits eroded and curvature dilated by the filter's reach so the averaged
profile still respects them.
"""

from __future__ import annotations

import numpy as np

from nurbscli.plan.chord_limit import window_max
from nurbscli.plan.constraints import AccelConstraint, CirclePolygon
from nurbscli.plan.grid import PathGrid
from nurbscli.plan.limits import Limits
from nurbscli.plan.profile import Profile, accel_jump, profile_from_speed, rest_to_rest_caps
from nurbscli.plan.settings import PlannerSettings
from nurbscli.plan.topp import plan_speed, variable_min_filter


def plan_profile(
    grid: PathGrid,
    speed: np.ndarray,
    limits: Limits,
    extra_bounds: tuple[AccelConstraint, ...],
    settings: PlannerSettings,
    stops: tuple[bool, bool] = (False, False),
) -> Profile:
    """The time profile on the grid under the speed limit (M,) [m/s] and the bounds.

    With an acceleration bound (Cartesian or a joint's) the profile starts
    and ends at rest: a standing robot cannot jump to speed. Without one it
    runs at its limit to the very end, and a stop is a step of the feed to
    0 there (the sampler writes it; ``stops`` is kept for the callers' record).
    """
    s = grid.s
    bounded = limits.amax is not None or bool(extra_bounds)
    rest = bounded
    if limits.jmax is None:
        bounds = (
            (CirclePolygon(kappa=grid.kappa, amax=limits.amax, edges=settings.accel_polygon_edges),)
            if limits.amax is not None
            else ()
        )
        b = plan_speed(s, speed, bounds + extra_bounds, rest_ends=rest, settings=settings)
        return profile_from_speed(s, b)
    full = _jerk_plan(grid, speed, limits, extra_bounds, settings, np.inf, limits.amax)
    # a move too short for vmax or amax under the jerk limit is faster with
    # lower peaks (exactly the double-S optimum on a line); both plans meet
    # every limit, so keep the faster
    v_cap, a_cap = rest_to_rest_caps(grid.length, limits.vmax, limits.amax, limits.jmax)
    if v_cap >= limits.vmax * (1.0 - 1e-12) and a_cap >= limits.amax * (1.0 - 1e-12):
        return full
    # a little under the peak speed, so that the raw cruise outlasts Tj by a
    # few grid intervals: the window then never spans both the end of the
    # acceleration and the start of the braking (that would double Tj). On a
    # line the raw cruise lasts L/v - v/a, so dv = dt/(L/v^2 + 1/a).
    margin = settings.short_move_cruise_intervals * float(np.max(np.diff(s))) / v_cap
    v_short = v_cap - margin / (grid.length / v_cap**2 + 1.0 / a_cap)
    if v_short <= 0.5 * v_cap:
        return full
    short = _jerk_plan(grid, speed, limits, extra_bounds, settings, v_short, a_cap)
    return short if short.duration < full.duration else full


def _raw_plan(grid, speed, extra_bounds, settings, tj: float, speed_cap: float, amax: float):
    """The acceleration-limited profile that a filter of length tj keeps within the limits.

    Speed limits eroded and curvature dilated by the filter's reach keep the
    averaged speed and centripetal term under their limits (see the module
    docstring of nurbscli.plan.profile); joint terms are checked on the samples.
    """
    s = grid.s
    capped = np.minimum(speed, speed_cap)
    eroded = variable_min_filter(capped, s, capped * tj)
    # the window at a node covers the arc its filtered speed travels in tj,
    # and that speed is at most the centripetal limit there: a node next to
    # a cusp (huge curvature, tiny speed) spreads its curvature over microns
    with np.errstate(divide="ignore"):
        reach = np.minimum(capped, np.sqrt(amax / grid.kappa)) * tj
    dilated = CirclePolygon(
        kappa=window_max(grid.kappa, s, reach), amax=amax, edges=settings.accel_polygon_edges
    )
    b = plan_speed(s, eroded, (dilated, *extra_bounds), rest_ends=True, settings=settings)
    return profile_from_speed(s, b)


def _jerk_plan(grid, speed, limits, extra_bounds, settings, speed_cap: float, amax: float):
    """Iterate the filter length until it covers the raw profile's largest acceleration jump."""
    # the moving-average length must cover the largest acceleration jump of
    # the raw profile within one window (see nurbscli.plan.profile's docstring)
    tj = amax / limits.jmax
    for _ in range(4):
        raw = _raw_plan(grid, speed, extra_bounds, settings, tj, speed_cap, amax)
        need = accel_jump(raw, tj) / limits.jmax
        if need <= tj * (1.0 + 1e-9):
            return Profile(tau=raw.tau, s=raw.s, v=raw.v, acc=raw.acc, tj=tj)
        tj = need
    # the jump of an acceleration bounded by amax never exceeds 2*amax
    tj = 2.0 * amax / limits.jmax
    raw = _raw_plan(grid, speed, extra_bounds, settings, tj, speed_cap, amax)
    return Profile(tau=raw.tau, s=raw.s, v=raw.v, acc=raw.acc, tj=tj)
