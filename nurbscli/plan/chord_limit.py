"""The chord speed limit: how fast a servo step may be and keep its TRUE chord error within tol.

The speed at a point is bounded by the step the bound itself allows: at
points p of the grid (its nodes, and SUB_POINTS per interval where the
chord can bind) the speed V(p) = L(p)/T whose step of length L, centred at
p, has a true chord error (:func:`nurbscli.curve.chord_errors`, the arc's
largest distance from its chord segment, maximized on the curve) of exactly
tol' = tol*(1 - chord_tol_margin). A servo step is T times its mean feed,
the feed at its middle to second order, so bounding the feed at p by the
step centred at p is the constraint itself, not a curvature estimate (the
circle relation at the smallest radius within a step, which this replaces,
is conservative where the curvature varies within a step: 3 % of the
velocity-limited time on a noisy taught path).

1. V(p) by regula falsi in (log L, log err) within a bracket
   (:func:`longest_steps`);
2. the node values, lowered until the planner's linear interpolation of the
   limit between nodes is below V(p) at every sub-point;
3. the fixed point proper: the servo step from every sub-point, taken along
   the velocity-limited profile of these limits, must meet tol; a step that
   does not lowers the nodes it touches by sqrt(tol/err)
   (:func:`step_fixed_point`). A slower (acceleration- or jerk-limited)
   profile's steps are shorter still.

The samples are still checked exactly (the look-ahead's chord check).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.chord import chord_errors
from nurbscli.curve.hermite_offset import hermite_offset_max
from nurbscli.curve.nurbs import row_norms
from nurbscli.plan.grid import refined
from nurbscli.plan.limits import Limits
from nurbscli.plan.path_grid import PathGrid
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings
from nurbscli.plan.topp import variable_min_filter

# Sub-points per grid interval where the chord can bind: a chord-bound step
# is ~1/3 of an interval or more (8 nodes per radius of curvature against a
# step of 2*sqrt(2*rho*tol)), so 4 points put one in every step.
SUB_POINTS = 4
# Secant steps on the step length at most, and how far below tol a step's
# error may end (as log(err/tol)): 2e-4 of the error is 1e-4 of the step,
# far inside the planning margin.
SEARCH_STEPS = 12
STEP_PRECISION_LOG = -2e-4
# Rounds of lowering node values under the sub-points' bounds, and of the
# servo-step fixed point (a lowered node can only lower its other
# interval's need, so a few rounds settle it).
FIXED_POINT_ROUNDS = 12
# Nodes whose circle-relation limit (smallest radius within a step) is above
# this share of vmax are not chord-bound (on a smooth arc the relation is
# within a few per cent of the truth): they keep vmax.
ACTIVE_SHARE = 1.5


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


def window_max(values: np.ndarray, s: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """out[i] = max{values[j] : |s[i] - s[j]| <= radius[j]}, (M,)."""
    return -variable_min_filter(-values, s, radius)


def circle_window_limit(grid: PathGrid, limits: Limits, tol: float) -> np.ndarray:
    """The circle relation at the smallest radius of curvature within one step
    of each node (the step at the node's own chord speed), (M,) [m/s]: where
    the chord can bind, and the first guess of the true limit."""
    step = np.minimum(limits.vmax, chord_speed_limit(grid.kappa, tol, limits.period))
    kappa_win = window_max(peak_curvature(grid.kappa), grid.s, step * limits.period)
    return chord_speed_limit(kappa_win, tol, limits.period)


def arc_errors(grid: PathGrid, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """True chord error [m] of each arc [s0, s1] of the grid's stretch (clipped to it), (K,)."""
    s0 = np.clip(s0, 0.0, grid.length)
    s1 = np.maximum(np.clip(s1, 0.0, grid.length), s0)
    # chord_errors measures consecutive segments: laid out as a0 b0 a1 b1 ...
    # the arcs are every other segment. Arcs that overlap would make the
    # segments between them run backwards (the costly overshoot case), so
    # the arcs go in K interleaved sets, each of disjoint arcs in order
    order = np.argsort(s0, kind="stable")
    a, b = s0[order], s1[order]
    k = int(np.max(np.searchsorted(a, b, side="left") - np.arange(a.size), initial=0)) + 1
    order = np.concatenate([order[r::k] for r in range(min(k, a.size))])
    u = grid.param_at(np.column_stack([s0[order], s1[order]]).ravel())
    err = np.empty(s0.size)
    err[order] = chord_errors(grid.curve, u)[1::2]
    # an arc of zero length (at the stretch's end) has no chord error
    return np.where(np.isfinite(err), err, 0.0)


# Arcs estimated at once at most: their temporaries (some 40 arrays of K
# values) stay a few tens of MB however long the path.
ARC_BLOCK = 2**16


def arc_estimates(grid: PathGrid, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """:func:`arc_block_estimates` in blocks of ARC_BLOCK arcs, (K,) [m]."""
    if s0.size <= ARC_BLOCK:
        return arc_block_estimates(grid, s0, s1)
    return np.concatenate(
        [
            arc_block_estimates(grid, s0[i : i + ARC_BLOCK], s1[i : i + ARC_BLOCK])
            for i in range(0, s0.size, ARC_BLOCK)
        ]
    )


def arc_block_estimates(grid: PathGrid, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """The chord error [m] of each arc [s0, s1], (K,): on a polynomial curve's
    arc inside one knot span the cubic Hermite of its end points and
    derivatives, which is the arc itself (what chord_errors computes there,
    without its checks for an arc that runs past its chord's end, which only
    happens next to a cusp or a turn-back, where the samples' check catches
    it); :func:`arc_errors` for arcs across a knot and on rational curves."""
    s0 = np.clip(s0, 0.0, grid.length)
    s1 = np.maximum(np.clip(s1, 0.0, grid.length), s0)
    curve = grid.curve
    u0, u1 = grid.param_at(s0), grid.param_at(s1)
    if curve.is_rational or curve.degree > 3:
        return arc_errors(grid, s0, s1)
    p0, d0 = curve.derivatives(u0, 1)
    p1, d1 = curve.derivatives(u1, 1)
    chord = p1 - p0
    length = row_norms(chord)
    e = chord / np.where(length > 0, length, 1.0)[:, None]

    def perp(d):
        return d - np.einsum("ij,ij->i", d, e)[:, None] * e

    out = hermite_offset_max(perp(d0), perp(d1)) * (u1 - u0)
    bp = curve.breakpoints
    across = np.flatnonzero(np.searchsorted(bp, u0, side="right") != np.searchsorted(bp, u1))
    if across.size:
        out[across] = arc_errors(grid, s0[across], s1[across])
    return out


def longest_steps(grid: PathGrid, p: np.ndarray, tol: float, l_max: float, guess: np.ndarray):
    """The longest step L in (0, l_max] centred at each point p (shifted to
    lie inside the stretch near its ends) whose chord error
    (:func:`arc_estimates`) is <= tol, (K,) [m]."""

    def error(at, length):
        # a step near an end of the stretch lies inside it: shifted, not cut short
        s0 = np.clip(p[at] - 0.5 * length, 0.0, np.maximum(grid.length - length, 0.0))
        return arc_estimates(grid, s0, s0 + length)

    return step_search(error, p.size, tol, l_max, guess)


def step_search(error, n: int, tol: float, l_max: float, guess: np.ndarray) -> np.ndarray:
    """The longest L in (0, l_max] with error(idx, L) <= tol for each of n
    points, (n,) [m]; error(idx, L) gives the errors of points idx at L.

    f(L) = log(err(L)/tol) is close to linear in log L, with slope 2 on an
    arc (err ~ L^2) and steeper across a curvature peak: from the guess,
    secant steps in (log L, f) (the first one with slope 2, slopes kept
    within [1, 8]) inside the bracket [lo, hi] with f(lo) <= 0 < f(hi),
    bisected in log L when a step leaves it. Only the points not yet done are
    evaluated again. Returns lo (it meets tol).
    """

    def f_of(at, length):
        return np.log(np.maximum(error(at, length), 1e-300) / tol)

    lo, hi = np.zeros(n), np.full(n, l_max)
    L = np.minimum(guess, l_max)
    f = f_of(np.arange(n), L)
    slope = np.full(n, 2.0)
    at = np.arange(n)
    for _ in range(SEARCH_STEPS):
        fa, La = f[at], L[at]
        ok = fa <= 0.0
        lo[at] = np.where(ok, np.maximum(lo[at], La), lo[at])
        hi[at] = np.where(ok, hi[at], np.minimum(hi[at], La))
        done = (ok & ((fa >= STEP_PRECISION_LOG) | (La >= l_max))) | (
            hi[at] - lo[at] <= 1e-9 * hi[at]
        )
        at, fa, La = at[~done], fa[~done], La[~done]
        if at.size == 0:
            break
        # aim just inside tol: the secant root of f = STEP_PRECISION_LOG / 2
        nxt = np.minimum(La * np.exp((0.5 * STEP_PRECISION_LOG - fa) / slope[at]), l_max)
        low, high = lo[at], hi[at]
        # l_max itself is a candidate until it has been tried
        inside = (nxt > low) & ((nxt < high) | (high >= l_max))
        mid = np.where(low > 0, np.sqrt(np.maximum(low, 1e-300) * high), 0.5 * high)
        nxt = np.where(inside, nxt, mid)
        f_new = f_of(at, nxt)
        with np.errstate(divide="ignore", invalid="ignore"):
            est = (f_new - fa) / np.log(nxt / La)
        slope[at] = np.where(np.isfinite(est), np.clip(est, 1.0, 8.0), slope[at])
        L[at], f[at] = nxt, f_new
    return lo


@dataclass(frozen=True, kw_only=True, eq=False)
class ChordPoints:
    """Where the chord can bind: the sub-points to add to the grid, (J,) [m],
    the grid's nodes, (M,) [m], and whether the chord can bind at each, (M,) bool."""

    s_new: np.ndarray
    s_grid: np.ndarray
    active: np.ndarray


def chord_points(
    grid: PathGrid, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> ChordPoints | None:
    """Where the circle relation says the chord can bind (None: nowhere).

    Each interval next to such a node gets SUB_POINTS - 1 more nodes (the
    planner's speed limit is linear between nodes, and the true bound
    varies on the scale of a step, finer than the grid on a noisy path).
    """
    tol = limits.tol * (1.0 - settings.chord_tol_margin)
    active = circle_window_limit(grid, limits, tol) < ACTIVE_SHARE * limits.vmax
    if not active.any():
        return None
    s, h = grid.s, np.diff(grid.s)
    j = np.flatnonzero(active[:-1] | active[1:])
    frac = np.arange(1, SUB_POINTS) / SUB_POINTS
    return ChordPoints(s_new=(s[j, None] + h[j, None] * frac).ravel(), s_grid=s, active=active)


def chord_speeds(
    fine: PathGrid,
    points: ChordPoints | None,
    limits: Limits,
    settings: PlannerSettings = DEFAULT_PLANNER,
) -> np.ndarray:
    """The chord speed limit from TRUE chord errors at the nodes of the grid
    refined at ``points.s_new``, (M,) [m/s].

    The limit is the fixed point of the module docstring, with
    tol' = tol*(1 - chord_tol_margin), at the nodes where the chord can bind
    and every node added; inf elsewhere and where a step of vmax*T meets the
    tolerance (the chord does not bind there).
    """
    if points is None:
        return np.full(len(fine.s), np.inf)
    T, vmax = limits.period, limits.vmax
    tol = limits.tol * (1.0 - settings.chord_tol_margin)
    # the nodes where the chord can bind, and every node added
    at = ~np.isin(fine.s, points.s_grid)
    at[np.searchsorted(fine.s, points.s_grid[points.active])] = True
    p = fine.s[at]
    guess = np.minimum(vmax, chord_speed_limit(fine.kappa[at], tol, T)) * T
    v = np.full(len(fine.s), vmax)
    v[at] = longest_steps(fine, p, tol, vmax * T, guess) / T
    # servo steps start anywhere: they are checked from the nodes and the
    # midpoints of the intervals between them
    idx = np.flatnonzero(at)
    both = idx[:-1][np.diff(idx) == 1]
    starts = np.union1d(p, 0.5 * (fine.s[both] + fine.s[both + 1]))
    v = step_fixed_point(fine, v, starts, tol, T)
    return np.where(v >= vmax, np.inf, v)


def chord_limit(
    grid: PathGrid, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> tuple[PathGrid, np.ndarray]:
    """The grid refined where the chord can bind and the chord speed limit at
    its nodes, (M,) [m/s] (:func:`chord_points`, then :func:`chord_speeds`)."""
    points = chord_points(grid, limits, settings)
    fine = grid if points is None else refined(grid, points.s_new)
    return fine, chord_speeds(fine, points, limits, settings)


def step_fixed_point(grid: PathGrid, v: np.ndarray, p: np.ndarray, tol: float, T: float):
    """Lower node speeds until the servo step from every point p, taken along the
    velocity-limited profile of these limits, meets tol: (M,) [m/s].

    The profile (constant acceleration per interval, v^2 linear in s) gives
    the step from p its end e with t(e) - t(p) = T exactly; a step whose
    true chord error exceeds tol lowers every node it touches by
    sqrt(tol/err) (the error goes with the square of the step). Limits only
    come down, so the rounds end; a round checks again only the steps over
    a node the last one lowered (the others did not move). The rounds run on
    :func:`arc_estimates`.
    """
    s = grid.s
    check = np.ones(p.size, dtype=bool)
    for _ in range(FIXED_POINT_ROUNDS):
        dt = 2.0 * np.diff(s) / np.maximum(v[1:] + v[:-1], 1e-300)
        tau = np.concatenate([[0.0], np.cumsum(dt)])
        at = np.flatnonzero(check)
        end = np.interp(np.interp(p[at], s, tau) + T, tau, s)
        err = arc_estimates(grid, p[at], end)
        bad = np.flatnonzero(err > tol)
        if bad.size == 0:
            break
        factor = np.sqrt(tol / err[bad]) * (1.0 - 1e-4)
        first = np.clip(np.searchsorted(s, p[at][bad], side="right") - 1, 0, len(s) - 1)
        last = np.clip(np.searchsorted(s, end[bad], side="left"), 0, len(s) - 1)
        f = np.ones(len(s))
        np.minimum.at(f, spans(first, last), np.repeat(factor, last - first + 1))
        v = v * f
        # the steps whose nodes include a lowered one
        lowered = np.concatenate([[0], np.cumsum(f < 1.0)])
        first_all = np.clip(np.searchsorted(s, p, side="right") - 1, 0, len(s) - 1)
        reach = np.clip(np.searchsorted(s, p + 1.5 * T * v.max(), side="left"), 0, len(s) - 1)
        check = lowered[reach + 1] > lowered[first_all]
    return v


def spans(first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """The indices first_k..last_k of every range, concatenated."""
    count = last - first + 1
    return np.repeat(first, count) + (
        np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    )
