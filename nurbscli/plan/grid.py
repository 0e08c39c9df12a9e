"""The geometric grid in arc length on which feed profiles are planned, and the s -> u map.

The grid depends only on the curve (not on the schedule): nodes are uniform
in u within each knot span of the planned stretch, dense enough in arc
length and relative to the local radius of curvature, with their arc
lengths integrated exactly. Next to a cusp (a piece ending where C'(u)
vanishes) u(s) is not smooth; the intervals there are inverted on the
curve's exact arc length instead of the Hermite map.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nurbscli.curve.hermite import horner5
from nurbscli.curve.lookup import interval_index
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives, gauss_arc_lengths
from nurbscli.errors import InfeasibleError
from nurbscli.plan.path_grid import PathGrid, param_derivatives
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings

__all__ = ["PathGrid", "build_grid", "param_derivatives", "refined"]

# An interval is singular (inverted exactly) when |C'| at one of its nodes is
# below this share of its mean parametric speed: the quintic Hermite of u(s)
# needs du/ds to vary little across it, and next to a cusp it grows without bound.
SINGULAR_SPEED_SHARE = 1e-3


def build_grid(
    curve: NurbsCurve,
    spacing: float,
    settings: PlannerSettings = DEFAULT_PLANNER,
    u_range: tuple[float, float] | None = None,
) -> PathGrid:
    """Build the planning grid.

    Parameters
    ----------
    curve : NurbsCurve
    spacing : float [m]
        Largest node spacing in arc length; it is also kept below
        1/(grid_per_radius*kappa) so that u(s) interpolates to round-off.
    settings : PlannerSettings (grid density and size guard)
    u_range : (u0, u1), the stretch of the curve (default its whole domain)
    """
    bp = _stretch_breakpoints(curve, u_range)
    u = _node_parameters(curve, bp, spacing, settings)  # refuses too many before allocating
    ds = gauss_arc_lengths(curve, u[:-1], u[1:], nodes=settings.grid_gauss_nodes)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    _, d1, d2 = curve.derivatives(u, 2)
    # the piece's last node takes the left-hand derivatives (at a stop the
    # curve goes on along another span)
    if u[-1] < curve.domain[1]:
        _, d1[-1], d2[-1] = (a[0] for a in curve.derivatives(np.nextafter(u[-1:], -np.inf), 2))
    u_s, u_ss = param_derivatives(d1, d2)
    left_u_s, left_u_ss = _left_limits(curve, u, u_s, u_ss)
    singular = _singular_intervals(curve, bp, u, d1)
    kappa = curvature_from_derivatives(d1, d2)
    if singular.any():
        kappa = _one_sided(kappa, singular)
    grid = PathGrid(
        s=s,
        u=u,
        d1=d1,
        d2=d2,
        kappa=kappa,
        u_s_left=left_u_s,
        u_ss_left=left_u_ss,
        singular=singular if singular.any() else None,
        curve=curve,
    )
    return _settle_map(grid, np.arange(len(s) - 1))


def refined(grid: PathGrid, s_new: np.ndarray) -> PathGrid:
    """The grid with nodes added at the arc lengths s_new, strictly inside its
    intervals (the planner refines where the chord binds).

    The old nodes keep their values exactly; a new node's parameter is the
    grid's own map u(s) there (accurate to round-off), its derivatives and
    curvature the curve's (a cusp is a node, never inside an interval). New
    nodes lie inside knot spans (every knot of the stretch is a node), so
    their left-hand limits are their values; the intervals they split keep
    their singular flag (inverted exactly), and intervals whose new
    quintic misses the exact arc are split further (:func:`_settle_map`).
    """
    fine = _split(grid, s_new)
    if fine is grid:
        return grid
    new = np.searchsorted(fine.s, np.setdiff1d(fine.s, grid.s))
    return _settle_map(fine, _next_to(new, len(fine.s)))


# Rounds of splitting the intervals whose quintic map misses the exact arc
# (halving an interval divides the quintic's error by ~64); what is left
# after them is inverted exactly.
MAP_SPLIT_ROUNDS = 3
# An interval is split only where the map check can see a truncation error:
# MAP_CHECK * h above this many times the arc's round-off from u's last bit
# (|C'| eps |u|). Below it (sub-micron intervals next to a near-cusp) a miss
# is round-off, halving cannot mend it, and the interval is inverted exactly.
MAP_ROUNDOFF_MARGIN = 64.0


def _settle_map(grid: PathGrid, check: np.ndarray) -> PathGrid:
    """The grid with the intervals ``check`` (indices) whose Hermite map
    misses the exact arc split at their midpoints, up to MAP_SPLIT_ROUNDS
    times, and those still missing it (or too short for a split to help)
    flagged singular (inverted exactly)."""
    exact = []  # left ends [m] of the intervals to invert exactly
    for round_ in range(MAP_SPLIT_ROUNDS + 1):
        if grid.singular is not None:
            check = check[~grid.singular[check]]
        bad = check[_inexact_intervals(grid, check)]
        split = _truncation_visible(grid, bad) if round_ < MAP_SPLIT_ROUNDS else bad < 0
        exact.append(grid.s[bad[~split]])
        bad = bad[split]
        if bad.size == 0:
            break
        mid = 0.5 * (grid.s[bad] + grid.s[bad + 1])
        grid = _split(grid, mid)
        check = _next_to(np.searchsorted(grid.s, mid), len(grid.s))
    at = np.searchsorted(grid.s, np.concatenate(exact))
    if at.size == 0:
        return grid
    flags = np.zeros(len(grid.s) - 1, dtype=bool) if grid.singular is None else grid.singular.copy()
    flags[at] = True
    return replace(grid, singular=flags)


def _truncation_visible(grid: PathGrid, at: np.ndarray) -> np.ndarray:
    """Whether the map check of each interval ``at`` resolves more than the
    arc's round-off (MAP_ROUNDOFF_MARGIN), (K,) bool."""
    h = grid.s[at + 1] - grid.s[at]
    u = np.maximum(np.abs(grid.u[at]), np.abs(grid.u[at + 1]))
    speed = np.linalg.norm(grid.d1[at], axis=1)
    return MAP_CHECK * h > MAP_ROUNDOFF_MARGIN * np.finfo(float).eps * speed * u


def _next_to(nodes: np.ndarray, m: int) -> np.ndarray:
    """The intervals on either side of the nodes (indices into an M-node grid)."""
    return np.unique(np.clip(np.concatenate([nodes - 1, nodes]), 0, m - 2))


def _split(grid: PathGrid, s_new: np.ndarray) -> PathGrid:
    """The grid with nodes added at s_new (strictly inside intervals), the
    new nodes exactly on the arc length: the map's u, then one Newton step on
    the exact arc from the interval's left node (the quintic is within
    MAP_CHECK of an interval, so the step leaves round-off)."""
    s_old = grid.s
    j = np.clip(interval_index(s_old, s_new) - 1, 0, len(s_old) - 2)
    s_new = np.unique(s_new[(s_new > s_old[j]) & (s_new < s_old[j + 1])])
    if s_new.size == 0:
        return grid
    j = np.clip(interval_index(s_old, s_new) - 1, 0, len(s_old) - 2)
    s = np.union1d(s_old, s_new)
    old = np.searchsorted(s, s_old)
    new = np.searchsorted(s, s_new)
    u_new = grid.param_at(s_new)
    miss = s_old[j] + gauss_arc_lengths(grid.curve, grid.u[j], u_new) - s_new
    with np.errstate(divide="ignore", invalid="ignore"):
        step = miss / grid.curve.speed(u_new)
    corrected = u_new - np.where(np.isfinite(step), step, 0.0)
    u_new = np.clip(corrected, grid.u[j], grid.u[j + 1])
    u = np.empty(len(s))
    u[old], u[new] = grid.u, u_new
    d1, d2 = np.empty((len(s), 3)), np.empty((len(s), 3))
    d1[old], d2[old] = grid.d1, grid.d2
    _, d1[new], d2[new] = grid.curve.derivatives(u[new], 2)
    kappa = np.empty(len(s))
    kappa[old], kappa[new] = grid.kappa, curvature_from_derivatives(d1[new], d2[new])
    u_s, u_ss = param_derivatives(d1, d2)
    left = [u_s.copy(), u_ss.copy()]
    for out, given in zip(left, (grid.u_s_left, grid.u_ss_left), strict=True):
        if given is not None:
            out[old] = given
    singular = None
    if grid.singular is not None:
        parent = np.clip(interval_index(s_old, s[:-1]) - 1, 0, len(s_old) - 2)
        singular = grid.singular[parent]
    fine = PathGrid(
        s=s,
        u=u,
        d1=d1,
        d2=d2,
        kappa=kappa,
        u_s_left=left[0],
        u_ss_left=left[1],
        singular=singular,
        curve=grid.curve,
    )
    return fine


# An interval's quintic map is trusted when it misses the exact arc length at
# its midpoint by less than this share of the interval (the feed fluctuation
# it would cause is below 1e-7 even on an interval of 8 servo steps).
MAP_CHECK = 1e-8


def _inexact_intervals(grid: PathGrid, at: np.ndarray) -> np.ndarray:
    """Whether each interval ``at`` (indices) has a Hermite map that misses
    the exact arc at its midpoint, (K,) bool.

    Next to a narrow curvature peak (a tight turn at a stop) the equidistributed
    nodes may still be too sparse for the quintic; those few intervals are
    split (or, at last, inverted on the exact arc length).
    """
    h = grid.s[at + 1] - grid.s[at]
    u0, u1 = grid.u[at], grid.u[at + 1]
    u_mid = horner5(tuple(c[at] for c in grid.hermite_coefficients), np.full(len(at), 0.5))
    arc = gauss_arc_lengths(grid.curve, u0, np.clip(u_mid, u0, u1))
    return np.abs(arc - 0.5 * h) > MAP_CHECK * h


def _stretch_breakpoints(curve: NurbsCurve, u_range) -> np.ndarray:
    bp = curve.breakpoints
    if u_range is None:
        return bp
    u0, u1 = u_range
    return np.concatenate([[u0], bp[(bp > u0) & (bp < u1)], [u1]])


# Probes per knot span of the grid's node density.
DENSITY_PROBES = 33


def _node_parameters(curve, bp: np.ndarray, spacing: float, settings: PlannerSettings):
    """The nodes' parameters, (M,): the spans' ends, and between them nodes
    that equidistribute the density of :func:`_node_density` (each interval
    holds one unit of it), at least ``grid_per_span`` intervals a span."""
    frac = np.linspace(0.0, 1.0, DENSITY_PROBES)
    u_probe = (bp[:-1, None] + np.diff(bp)[:, None] * frac).reshape(-1)
    density = _node_density(curve, bp, u_probe, spacing, settings)
    du = np.diff(u_probe.reshape(len(bp) - 1, -1), axis=1)
    cells = 0.5 * (density[:, 1:] + density[:, :-1]) * du  # trapezoids, (spans, probes-1)
    need = np.maximum(np.ceil(cells.sum(axis=1)), settings.grid_per_span)
    count = need.sum() + 1
    if count > settings.grid_max_nodes:  # before the nodes are allocated
        raise InfeasibleError(
            f"the path needs {count:.0f} planning nodes"
            if np.isfinite(count)
            else "the path needs more planning nodes than can be counted",
            expected=f"at most {settings.grid_max_nodes}: a shorter path, a larger period or fewer sharp corners",
        )
    per_span = need.astype(np.int64)
    # cumulative density on each span's probes, scaled so the span holds per_span units
    cum = np.concatenate([np.zeros((len(bp) - 1, 1)), np.cumsum(cells, axis=1)], axis=1)
    total = np.maximum(cum[:, -1:], 1e-300)
    # the levels of each span's nodes in [0, 1) of its cumulative density
    span_of = np.repeat(np.arange(len(per_span)), per_span)
    first = np.concatenate([[0], np.cumsum(per_span)[:-1]])
    level = (np.arange(int(per_span.sum())) - np.repeat(first, per_span)) / per_span[span_of]
    share = cum / total  # (spans, probes), 0..1 in each span
    # a span of no density (a straight stretch at its minimum count) is uniform in u
    share = np.where(total > 1e-300, share, frac[None, :])
    offset = np.arange(len(per_span))[:, None] * 2.0
    u = np.interp(level + offset[span_of, 0], (share + offset).ravel(), u_probe)
    return np.append(u, bp[-1])


def _node_density(curve, bp, u_probe, spacing: float, settings: PlannerSettings) -> np.ndarray:
    """Nodes per unit parameter at the probes, (spans, probes): one per ``spacing``
    of arc, grid_per_radius per radian of turning, grid_per_speed_fold per
    e-fold of |C'| (next to a near-cusp the map s -> u bends sharply even
    where the curvature alone would not say so).

    Probes where |C'| is below SINGULAR_SPEED_SHARE of the span's mean speed
    (next to a cusp that ends a piece) count with that floor: those
    intervals are inverted exactly, and the curvature there (which grows
    without bound at a cusp) is the stop's business, not the grid's.
    """
    shape = (len(bp) - 1, DENSITY_PROBES)
    _, p1, p2 = curve.derivatives(u_probe, 2)
    span_len = gauss_arc_lengths(curve, bp[:-1], bp[1:])
    speed = np.linalg.norm(p1, axis=1).reshape(shape)
    floor = SINGULAR_SPEED_SHARE * (span_len / np.diff(bp))[:, None]
    regular = speed >= floor
    with np.errstate(over="ignore", invalid="ignore"):
        kappa = curvature_from_derivatives(p1, p2).reshape(shape)
    kappa = np.where(regular & np.isfinite(kappa), kappa, 0.0)
    log_speed = np.log(np.maximum(speed, np.maximum(floor, 1e-300)))
    du = np.diff(u_probe.reshape(shape), axis=1)
    folds = np.abs(np.diff(log_speed, axis=1)) / du  # e-folds per unit u, per probe interval
    fold_rate = np.concatenate(
        [folds[:, :1], np.maximum(folds[:, 1:], folds[:, :-1]), folds[:, -1:]], axis=1
    )
    return np.maximum.reduce(
        [
            speed / spacing,
            settings.grid_per_radius * kappa * speed,
            settings.grid_per_speed_fold * fold_rate,
        ]
    )


def _left_limits(curve: NurbsCurve, u: np.ndarray, u_s: np.ndarray, u_ss: np.ndarray):
    """du/ds and d2u/ds2 with their left-hand limits at interior knots, (M,) each.

    Where the curve is only C1 (a double knot of a quadratic, as in a NURBS
    circle) d2u/ds2 jumps at the knot, and the interval that ends there must
    use the value from its own side.
    """
    left_u_s, left_u_ss = u_s.copy(), u_ss.copy()
    at_knot = np.flatnonzero(np.isin(u, curve.breakpoints[1:-1]))
    if at_knot.size:
        _, l1, l2 = curve.derivatives(np.nextafter(u[at_knot], -np.inf), 2)
        left_u_s[at_knot], left_u_ss[at_knot] = param_derivatives(l1, l2)
    return left_u_s, left_u_ss


def _singular_intervals(curve, bp, u: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """Intervals with a node where |C'| is below SINGULAR_SPEED_SHARE of its
    knot span's mean parametric speed, (M-1,): next to a cusp."""
    speed = np.linalg.norm(d1, axis=1)
    mean = gauss_arc_lengths(curve, bp[:-1], bp[1:]) / np.diff(bp)
    span = np.clip(np.searchsorted(bp, u[:-1], side="right") - 1, 0, len(mean) - 1)
    floor = SINGULAR_SPEED_SHARE * mean[span]
    return (speed[:-1] < floor) | (speed[1:] < floor)


def _one_sided(kappa: np.ndarray, singular: np.ndarray) -> np.ndarray:
    """The curvature with the nodes where C' vanishes taking their inner neighbour's value."""
    out = kappa.copy()
    bad = np.flatnonzero(~np.isfinite(out))
    if singular[0]:
        bad = np.union1d(bad, [0])
    if singular[-1]:
        bad = np.union1d(bad, [len(out) - 1])
    for k in bad:  # the two ends at most, and nodes where |C'| is exactly 0
        out[k] = out[k + 1] if k == 0 else out[k - 1]
    return np.where(np.isfinite(out), out, 0.0)
