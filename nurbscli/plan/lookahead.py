"""The look-ahead interpolator: plan on the grid, sample at the servo period, verify.

Data flow: curve -> grid -> constraints -> time-optimal (jerk-filtered)
profile -> period-locked samples -> u(s) -> true chord check -> re-plan the
few places that need it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from nurbscli.constants import (
    BOUND_GRID_REFINE,
    CARTESIAN_CHECK_MARGIN,
    CHORD_TOL_MARGIN,
    GRID_STEPS_PER_NODE,
    REPLAN_ROUNDS,
    SHORT_MOVE_CRUISE_INTERVALS,
)
from nurbscli.plan.constraints import CirclePolygon, Limits, LinearBounds, PathConstraints
from nurbscli.errors import InfeasibleError
from nurbscli.plan.topp import plan_speed, variable_min_filter
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives, row_norms
from nurbscli.plan.grid import PathGrid, build_grid
from nurbscli.plan.profile import Profile, accel_jump, profile_from_speed, rest_to_rest_caps
from nurbscli.curve.chord import chord_errors, param_from_length
from nurbscli.plan.setpoints import Setpoints

# A hook that adds constraints for a grid: returns (speed limit (M,), bounds).
ExtraConstraints = Callable[[PathGrid], tuple[np.ndarray, list[LinearBounds]]]


@dataclass(frozen=True, kw_only=True, eq=False)
class Plan:
    """Everything the look-ahead produced, for the summary and for IK."""

    setpoints: Setpoints
    grid: PathGrid
    profile: Profile
    time_scale: float
    chord_speed: np.ndarray
    speed_limit: np.ndarray
    rounds: int
    extra: dict = field(default_factory=dict)


def chord_speed_limit(kappa_window: np.ndarray, tol: float, period: float) -> np.ndarray:
    """Speed with chord error exactly tol on a circle of curvature kappa, (M,) [m/s].

    v = 2*rho*acos(1 - tol/rho)/T, written 4*rho*asin(sqrt(tol/(2*rho)))/T
    to keep its precision on large radii; unbounded where 2*rho <= tol.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = 1.0 / kappa_window
        x = np.clip(tol / (2.0 * rho), 0.0, 1.0)
        v = 4.0 * rho * np.arcsin(np.sqrt(x)) / period
    return np.where((kappa_window > 0) & (x < 1.0), v, np.inf)


def peak_curvature(kappa: np.ndarray) -> np.ndarray:
    """Curvature with each local maximum raised to its parabola's vertex, (M,).

    A peak that falls between two nodes is higher than either; the vertex
    of the parabola through the three nodes around it estimates it.
    """
    k0, k1, k2 = kappa[:-2], kappa[1:-1], kappa[2:]
    curv = 2.0 * k1 - k0 - k2
    peak = (k1 >= k0) & (k1 >= k2) & (curv > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        top = k1 + (k2 - k0) ** 2 / (8.0 * curv)
    out = kappa.copy()
    out[1:-1] = np.where(peak, np.maximum(k1, top), k1)
    return out


def _window_max(values: np.ndarray, s: np.ndarray, radius: np.ndarray) -> np.ndarray:
    return -variable_min_filter(-values, s, radius)


def grid_spacing(curve_length: float, limits: Limits) -> float:
    """Grid spacing [m]: a couple of servo steps, and at least ~400 nodes a path."""
    return min(GRID_STEPS_PER_NODE * limits.vmax * limits.period, curve_length / 400.0)


def interpolate_lookahead(
    curve: NurbsCurve,
    limits: Limits,
    *,
    extra_constraints: ExtraConstraints | None = None,
    verify: Callable[[Setpoints], tuple[np.ndarray, np.ndarray]] | None = None,
    grid: PathGrid | None = None,
) -> Plan:
    """Servo setpoints along the curve, time-optimal under the limits.

    Parameters
    ----------
    curve : NurbsCurve
    limits : Limits
    extra_constraints : callable, optional
        Adds speed limits and (s'', s'^2) bounds on the grid (joint limits).
    verify : callable, optional
        Checks the samples (joint rates); returns setpoint indices and speed
        factors where the feed must come down, re-planned like the chord.

    Returns
    -------
    Plan
        The setpoints (t = k*T; first row u = u_start, last row exactly the
        curve's end) with the TRUE chord error of every segment <= tol.

    Raises
    ------
    InfeasibleError
        When the chord tolerance cannot be met after re-planning.
    """
    tol = limits.tol
    if grid is None:
        grid = build_grid(curve, grid_spacing(curve.length, limits))
    s = grid.s
    v_chord = chord_limit_on_grid(grid, limits)
    speed = np.minimum(limits.vmax, v_chord)
    sources = {"vmax": np.full(len(s), limits.vmax), "chord": v_chord}
    extra_bounds: list[LinearBounds] = []
    if extra_constraints is not None:
        extra_speed, extra_bounds = extra_constraints(grid)
        speed = np.minimum(speed, extra_speed)
        sources["joint_vmax"] = extra_speed

    cap = np.full(len(s), np.inf)  # re-planning caps on the speed limit [m/s]
    for rounds in range(1, REPLAN_ROUNDS + 1):  # noqa: B007 - reported after the loop
        limit = np.minimum(speed, cap)
        profile = _plan_profile(grid, limit, limits, extra_bounds)
        sp, lam = _sample(curve, grid, profile, limits)
        err = sp.chord_error
        over = np.flatnonzero(err > tol)
        # the margin grows with the rounds: re-planning moves the samples, and
        # tiny new excesses elsewhere must not exhaust the rounds
        margin = CHORD_TOL_MARGIN * 2.0 ** (rounds - 1)
        ratio = np.sqrt(tol * (1.0 - margin) / err[over])
        checks = [cartesian_violations] if limits.jmax is not None else []
        if verify is not None:
            checks.append(lambda sp_, _lim: verify(sp_))
        for check in checks:
            bad, factor = check(sp, limits)
            over = np.concatenate([over, bad])
            ratio = np.concatenate([ratio, factor * (1.0 - margin)])
        if over.size == 0:
            break
        _cap_segments(cap, s, sp, over, ratio)
    else:
        k = int(over[0])
        if err[k] > tol:
            raise InfeasibleError(
                f"chord error {err[k] * 1e6:.3f} um > tol {tol * 1e6:.3f} um at t = {sp.t[k]:.4f} s after {REPLAN_ROUNDS} re-plans",
                expected="a larger tolerance or a smoother path",
            )
        raise InfeasibleError(
            f"|a| or a joint's rate is still over its limit at t = {sp.t[k]:.4f} s after {REPLAN_ROUNDS} re-plans",
            expected="limits the path can meet",
        )
    return Plan(
        setpoints=sp,
        grid=grid,
        profile=profile,
        time_scale=lam,
        chord_speed=v_chord,
        speed_limit=np.minimum(speed, cap),
        rounds=rounds,
        extra={"sources": sources},
    )


def chord_limit_on_grid(grid: PathGrid, limits: Limits) -> np.ndarray:
    """The chord speed limit at each node, (M,) [m/s].

    The exact circle relation with tol' = tol*(1 - CHORD_TOL_MARGIN) and
    rho_min the smallest radius of curvature within one step of the node
    (the step at the node's own chord speed, an upper bound of the final one;
    curvature peaks between nodes raised to their parabola's vertex).
    """
    tol_plan = limits.tol * (1.0 - CHORD_TOL_MARGIN)
    step = (
        np.minimum(limits.vmax, chord_speed_limit(grid.kappa, tol_plan, limits.period))
        * limits.period
    )
    kappa_win = _window_max(peak_curvature(grid.kappa), grid.s, step)
    return chord_speed_limit(kappa_win, tol_plan, limits.period)


def _cap_segments(
    cap: np.ndarray, grid_s: np.ndarray, sp: Setpoints, over: np.ndarray, ratio: np.ndarray
) -> None:
    """Cap the speed limit, in place, on the nodes around each offending segment.

    Segment k runs from setpoint k-1 to k; its cap is ratio times the feed
    it had, so the re-plan slows it down even where it was not at the limit.
    """
    over = np.maximum(over, 1)
    value = ratio * np.maximum(sp.feed[over], sp.feed[over - 1])
    first = np.maximum(np.searchsorted(grid_s, sp.s[over - 1], side="right") - 1, 0)
    count = np.minimum(np.searchsorted(grid_s, sp.s[over], side="left") + 1, len(grid_s)) - first
    nodes = np.repeat(first, count) + (
        np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    )
    np.minimum.at(cap, nodes, np.repeat(value, count))


def _plan_profile(
    grid: PathGrid, speed: np.ndarray, limits: Limits, extra_bounds: list[LinearBounds]
) -> Profile:
    s = grid.s
    # any acceleration bound (Cartesian or a joint's) means starting and
    # stopping at rest: a standing robot cannot jump to speed
    rest = limits.amax is not None or bool(extra_bounds)
    if limits.jmax is None:
        bounds = (
            [CirclePolygon(kappa=grid.kappa, amax=limits.amax)] if limits.amax is not None else []
        )
        b = plan_speed(
            s,
            PathConstraints(speed_limit=speed, bounds=tuple(bounds + extra_bounds)),
            rest_ends=rest,
        )
        return profile_from_speed(s, b)

    def raw_plan(tj: float, speed_cap: float, amax: float) -> Profile:
        # speed limits eroded and curvature dilated by the filter's reach keep
        # the averaged speed and centripetal term under their limits (see the
        # module docstring of nurbscli.plan.profile); joint terms are checked on the samples
        capped = np.minimum(speed, speed_cap)
        eroded = variable_min_filter(capped, s, capped * tj)
        bounds = tuple(
            [CirclePolygon(kappa=_window_max(grid.kappa, s, capped * tj), amax=amax)] + extra_bounds
        )
        return profile_from_speed(
            s, plan_speed(s, PathConstraints(speed_limit=eroded, bounds=bounds), rest_ends=True)
        )

    def jerk_plan(speed_cap: float, amax: float) -> Profile:
        # the moving-average length must cover the largest acceleration jump
        # of the raw profile within one window (see nurbscli.plan.profile's docstring)
        tj = amax / limits.jmax
        for _ in range(4):
            raw = raw_plan(tj, speed_cap, amax)
            need = accel_jump(raw, tj) / limits.jmax
            if need <= tj * (1.0 + 1e-9):
                return Profile(tau=raw.tau, s=raw.s, v=raw.v, acc=raw.acc, tj=tj)
            tj = need
        # the jump of an acceleration bounded by amax never exceeds 2*amax
        tj = 2.0 * amax / limits.jmax
        raw = raw_plan(tj, speed_cap, amax)
        return Profile(tau=raw.tau, s=raw.s, v=raw.v, acc=raw.acc, tj=tj)

    full = jerk_plan(np.inf, limits.amax)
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
    margin = SHORT_MOVE_CRUISE_INTERVALS * float(np.max(np.diff(s))) / v_cap
    v_short = v_cap - margin / (grid.length / v_cap**2 + 1.0 / a_cap)
    if v_short <= 0.5 * v_cap:
        return full
    short = jerk_plan(v_short, a_cap)
    return short if short.duration < full.duration else full


def _difference_rate(values: np.ndarray, period: float) -> np.ndarray:
    """(v_k - v_{k-1})/T, 0 on the first row: without a jerk limit the planned
    acceleration steps, and this is the jerk the servo sees."""
    return np.concatenate([[0.0], np.diff(values) / period])


def cartesian_violations(sp: Setpoints, limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Setpoints where the servo's |second difference of x|/T^2 exceeds amax.

    Returns (indices, speed factors < 1); the factor sqrt(amax/|a|) is what a
    centripetal excess needs (it scales with the square of the speed).
    """
    if limits.amax is None:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    T = limits.period
    acc = row_norms(np.diff(sp.xyz, 2, axis=0)) / T**2
    ratio = limits.amax / np.maximum(acc, 1e-300)
    bad = np.flatnonzero(ratio * (1.0 + CARTESIAN_CHECK_MARGIN) < 1.0)
    return bad + 1, np.sqrt(ratio[bad])


def _sample(
    curve: NurbsCurve, grid: PathGrid, profile: Profile, limits: Limits
) -> tuple[Setpoints, float]:
    """Period-locked samples: stretch time by lam >= 1 so the end lands on k*T."""
    T = limits.period
    duration = profile.duration
    n = max(int(np.ceil(duration / T - 1e-9)), 1)
    lam = n * T / duration
    k = np.arange(n + 1)
    t = k * T
    # profile time; the last sample is the profile's end exactly (t/lam can
    # land an ulp past it, where the profile is at rest)
    tp = np.minimum(t / lam, duration)
    tp[-1] = duration
    pos, vel, acc, jerk = profile.evaluate(tp)
    length = grid.length
    pos = np.clip(pos, 0.0, length)
    pos[0], pos[-1] = 0.0, length
    pos = np.maximum.accumulate(pos)
    u = param_from_length(grid, pos)
    u[0], u[-1] = grid.u[0], grid.u[-1]
    xyz, d1, d2 = curve.derivatives(u, 2)
    kappa = curvature_from_derivatives(d1, d2)
    feed = vel / lam
    sp = Setpoints(
        t=t,
        u=u,
        s=pos,
        xyz=xyz,
        feed=feed,
        accel=acc / lam**2,
        accel_normal=feed**2 * kappa,
        jerk=jerk / lam**3 if profile.tj > 0 else _difference_rate(acc / lam**2, T),
        chord_error=chord_errors(curve, u, xyz, d1),
    )
    return sp, lam


def time_optimal_bound(
    curve: NurbsCurve, limits: Limits, *, extra_constraints: ExtraConstraints | None = None
) -> float:
    """The tool's own fine-grid lower bound on the traversal time [s].

    A relaxation of what the look-ahead plans: the chord limit from the
    curvature at each node (no window, full tol), |a| <= amax as a
    circumscribed polygon, no jerk limit, no period lock; on a grid
    BOUND_GRID_REFINE times finer.
    """
    grid = build_grid(curve, grid_spacing(curve.length, limits) / BOUND_GRID_REFINE)
    speed = np.minimum(limits.vmax, chord_speed_limit(grid.kappa, limits.tol, limits.period))
    bounds: list[LinearBounds] = []
    if extra_constraints is not None:
        extra_speed, bounds = extra_constraints(grid)
        speed = np.minimum(speed, extra_speed)
    rest = limits.amax is not None or bool(bounds)
    if limits.amax is not None:
        bounds = [CirclePolygon(kappa=grid.kappa, amax=limits.amax, inscribed=False)] + list(bounds)
    b = plan_speed(grid.s, PathConstraints(speed_limit=speed, bounds=tuple(bounds)), rest_ends=rest)
    return profile_from_speed(grid.s, b).duration
