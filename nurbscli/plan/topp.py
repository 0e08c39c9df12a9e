"""Time-optimal feed planning (TOPP) in the phase plane (s, b = s'^2) on a geometric grid.

The constraints (nurbscli.plan.constraints) are speed limits and linear bounds in
(s'', s'^2) per node. The forward and backward passes are prefix scans over
the whole path: min-plus with ``np.minimum.accumulate`` for fixed bounds,
and an affine-min scan for speed-dependent ones, linearized and iterated to
the exact sequential recurrence; never a loop over nodes. The exact
variable-radius window minimum (variable_min_filter) serves the jerk-limited
planner's cruise detection (nurbscli.plan.jerk).
"""

from __future__ import annotations

import numpy as np

from nurbscli.plan.constraints import accel_interval
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings


def max_velocity_curve(bounds, b_lim: np.ndarray, iters: int = 50) -> np.ndarray:
    """Lower b where the acceleration bounds leave no feasible s'' (bisection on those nodes only)."""
    if not bounds:
        return b_lim
    lo, hi = accel_interval(bounds, b_lim)
    bad = np.flatnonzero(lo > hi)
    if bad.size == 0:
        return b_lim
    low = np.zeros(bad.size)
    high = b_lim[bad].copy()
    for _ in range(iters):
        mid = 0.5 * (low + high)
        lo_m, hi_m = accel_interval(bounds, mid, bad)
        ok = lo_m <= hi_m
        low = np.where(ok, mid, low)
        high = np.where(ok, high, mid)
    out = b_lim.copy()
    out[bad] = low
    return out


def min_plus_scan(limit: np.ndarray, inc: np.ndarray) -> np.ndarray:
    """b[0] = limit[0]; b[j+1] = min(limit[j+1], b[j] + inc[j]), as a min-plus prefix scan."""
    offset = np.concatenate([[0.0], np.cumsum(inc)])
    return offset + np.minimum.accumulate(limit - offset)


def _compose_scan(c: np.ndarray, a: np.ndarray, b: np.ndarray, axis: int = -1) -> None:
    """In place, inclusive Hillis-Steele scan of maps x -> min(c, a*x + b) along the last axis."""
    n = c.shape[-1]
    d = 1
    with np.errstate(over="ignore", invalid="ignore"):
        while d < n:
            c_new = np.minimum(c[..., d:], a[..., d:] * c[..., :-d] + b[..., d:])
            b_new = a[..., d:] * b[..., :-d] + b[..., d:]
            a_new = a[..., d:] * a[..., :-d]
            c[..., d:], b[..., d:], a[..., d:] = c_new, b_new, a_new
            d *= 2


def affine_min_scan(
    cap: np.ndarray, alpha: np.ndarray, beta: np.ndarray, x0: float, block: int = 32
) -> np.ndarray:
    """x[0] = x0; x[j+1] = min(cap[j], alpha[j]*x[j] + beta[j]) for alpha >= 0.

    Maps x -> min(c, a*x + b) are closed under composition,
    (c2, a2, b2) o (c1, a1, b1) = (min(c2, a2*c1 + b2), a2*a1, a2*b1 + b2),
    so the recurrence is a parallel-prefix scan: blocks of ``block`` steps
    are scanned side by side (log2 of the block size whole-array steps),
    then the block totals, then each block is started from its entry value.
    """
    n = len(cap)
    blk = block
    nb = -(-n // blk)
    pad = nb * blk - n
    # identity maps (min(inf, 1*x + 0)) pad the last block
    c = np.concatenate([cap, np.full(pad, np.inf)]).reshape(nb, blk)
    a = np.concatenate([alpha, np.ones(pad)]).reshape(nb, blk)
    b = np.concatenate([beta, np.zeros(pad)]).reshape(nb, blk)
    _compose_scan(c, a, b)
    tc, ta, tb = c[:, -1].copy(), a[:, -1].copy(), b[:, -1].copy()
    _compose_scan(tc, ta, tb)
    with np.errstate(over="ignore", invalid="ignore"):
        entry = np.concatenate([[x0], np.minimum(tc[:-1], ta[:-1] * x0 + tb[:-1])])
        out = np.minimum(c, a * entry[:, None] + b).ravel()[:n]
    out = np.where(np.isnan(out), cap, out)
    return np.concatenate([[x0], out])


def _node_room(bounds, b: np.ndarray, forward: bool) -> tuple[np.ndarray, np.ndarray]:
    """Room for b to grow at each node (hi forward, -lo backward) and its slope in b, (M,) each."""
    lo, hi = accel_interval(bounds, b)
    delta = 1e-7 * max(float(np.max(b)), 1e-12)
    lo2, hi2 = accel_interval(bounds, b + delta)
    room, room2 = (hi, hi2) if forward else (-lo, -lo2)
    with np.errstate(invalid="ignore"):
        slope = (room2 - room) / delta
    return np.where(np.isnan(room), -np.inf, room), np.where(np.isfinite(slope), slope, 0.0)


def _pass(
    limit: np.ndarray, h: np.ndarray, bounds, forward: bool, settings: PlannerSettings
) -> np.ndarray:
    """One direction of TOPP.

    Forward: b[j+1] = min(limit[j+1], b[j] + 2h*room), with the room (the
    acceleration bound) honoured at both ends of the interval, each at its
    own speed; backward the same from the end with the braking room. The
    bound is linearized about the current estimate (explicitly at the known
    end, implicitly at the unknown one) and the affine-min recurrence solved
    exactly by a prefix scan; these Newton rounds converge to the exact
    sequential recurrence.
    """
    if not bounds:
        return limit
    est = limit.copy()
    two_h = 2.0 * h
    for _ in range(settings.scan_rounds):
        room, slope = _node_room(bounds, est, forward)
        if forward:
            known, unknown = slice(None, -1), slice(1, None)
        else:
            known, unknown = slice(1, None), slice(None, -1)
        e_k, f_k, g_k = est[known], room[known], slope[known]
        e_u, f_u, g_u = est[unknown], room[unknown], slope[unknown]
        # known end: b' = x + 2h*(f + g*(x - e))
        alpha_k = 1.0 + two_h * g_k
        with np.errstate(invalid="ignore", over="ignore"):
            beta_k = two_h * (f_k - g_k * e_k)
            # unknown end: b' = x + 2h*(f + g*(b' - e)), solved for b'
            denom = np.maximum(1.0 - two_h * g_u, 1e-12)
            alpha_u = 1.0 / denom
            beta_u = two_h * (f_u - g_u * e_u) / denom
        use_u = f_u < f_k
        alpha = np.clip(np.where(use_u, alpha_u, alpha_k), 0.0, 1e6)
        beta = np.where(use_u, beta_u, beta_k)
        beta = np.where(np.isnan(beta), -np.inf, beta)
        if forward:
            new = affine_min_scan(limit[1:], alpha, beta, float(limit[0]), settings.scan_block)
        else:
            new = affine_min_scan(
                limit[:-1][::-1], alpha[::-1], beta[::-1], float(limit[-1]), settings.scan_block
            )[::-1]
        new = np.maximum(np.where(np.isnan(new), 0.0, new), 0.0)
        done = np.max(np.abs(new - est)) <= settings.scan_converged * max(
            float(limit.max()), 1e-300
        )
        est = new
        if done:
            break
    return est


def plan_speed(
    grid_s: np.ndarray,
    speed_limit: np.ndarray,
    bounds=(),
    *,
    rest_ends: bool | tuple[bool, bool],
    settings: PlannerSettings = DEFAULT_PLANNER,
) -> np.ndarray:
    """Time-optimal squared speed b = s'^2 at the nodes, (M,) [m^2/s^2].

    The forward and backward scans are linearized where the bounds depend on
    the speed; every interval of their result is then checked exactly
    (:func:`interval_violations`) and, where the constant acceleration of an
    interval leaves the bounds at either of its ends, the limit is lowered
    there and the scans re-run. The limit only decreases, and the scans of a
    lower limit give a lower (pointwise) profile, so the repairs descend
    monotonically to a profile that meets every bound; each round lowers the
    limit by the exact excess of the interval at the current speeds, and it
    stops when no interval is over by more than round-off (a test runs it on
    the cases where the linearization oscillates).

    Parameters
    ----------
    grid_s : (M,) [m]
    speed_limit : (M,) [m/s] upper bound on s' at each node
    bounds : sequence of AccelConstraint, the s'' bounds per node
    rest_ends : bool, or (start, end)
        Start and end at rest (when accelerations are bounded; at stops).
    settings : PlannerSettings (the scans' rounds, tolerance and block size)
    """
    start_rest, end_rest = (rest_ends, rest_ends) if isinstance(rest_ends, bool) else rest_ends
    b_lim = max_velocity_curve(bounds, np.square(speed_limit))
    b_lim = b_lim.copy()
    if start_rest:
        b_lim[0] = 0.0
    if end_rest:
        b_lim[-1] = 0.0
    h = np.diff(grid_s)
    b = _scans(b_lim, h, bounds, settings)
    for _ in range(settings.repair_rounds if bounds else 0):
        lowered = interval_violations(b, h, bounds)
        if lowered is None:
            break
        idx, value = lowered
        b_lim[idx] = np.minimum(b_lim[idx], np.maximum(value, 0.0))
        b = _scans(b_lim, h, bounds, settings)
    return b


def _scans(b_lim, h, bounds, settings) -> np.ndarray:
    fwd = np.maximum(_pass(b_lim, h, bounds, True, settings), 0.0)
    return np.maximum(_pass(fwd, h, bounds, False, settings), 0.0)


# An interval is over its bounds when its acceleration exceeds them by more
# than this share of the bound's size (round-off of the scans' arithmetic).
INTERVAL_TOLERANCE = 1e-9


def interval_violations(b: np.ndarray, h: np.ndarray, bounds):
    """Nodes where the constant acceleration of an interval leaves its bounds.

    Interval j runs from node j to j+1 with a_j = (b_{j+1} - b_j)/(2 h_j); it
    must lie in the s'' interval of both ends at their own speeds. Returns
    None when every interval does, else (nodes, lowered squared speeds): an
    interval accelerating too hard lowers its far end to what the bound
    allows from its near end, one braking too hard its near end (below the
    near end's speed where the bound asks for braking: a node whose range
    excludes 0 cannot cruise).
    """
    lo, hi = accel_interval(bounds, b)
    a = np.diff(b) / (2.0 * h)
    top = np.minimum(hi[:-1], hi[1:])
    bottom = np.maximum(lo[:-1], lo[1:])
    scale = INTERVAL_TOLERANCE * (np.abs(a) + np.where(np.isfinite(top), np.abs(top), 0.0))
    with np.errstate(invalid="ignore"):
        fast = np.flatnonzero(a > top + scale + 1e-300)
        hard = np.flatnonzero(a < bottom - scale - 1e-300)
    if fast.size == 0 and hard.size == 0:
        return None
    shrink = 1.0 - 4.0 * INTERVAL_TOLERANCE
    up = (b[fast] + 2.0 * h[fast] * top[fast]) * shrink
    down = (b[hard + 1] - 2.0 * h[hard] * bottom[hard]) * shrink
    return np.concatenate([fast + 1, hard]), np.concatenate([up, down])


def variable_min_filter(values: np.ndarray, s: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """out[i] = min{values[j] : |s[i] - s[j]| <= radius[j]}, exactly, vectorized.

    Each node j covers the index range [lo_j, hi_j] of nodes within its own
    radius (``searchsorted`` on the nonuniform grid). A range is the union of
    two power-of-two blocks (one from each end, as in a sparse table); the
    blocks are scattered with ``np.minimum.at`` per level and pushed down
    level by level, so every range is covered exactly, with no index-space
    widening on a grid whose spacing varies.
    """
    m = len(values)
    if m < 2:
        return values.copy()
    r = np.maximum(radius, 0.0)
    lo = np.searchsorted(s, s - r, side="left")
    hi = np.searchsorted(s, s + r, side="right") - 1
    length = hi - lo + 1
    level = np.floor(np.log2(length)).astype(np.int64)
    top = int(level.max())
    table = np.full((top + 1, m), np.inf)
    np.minimum.at(table, (level, lo), values)
    np.minimum.at(table, (level, hi - (1 << level) + 1), values)
    for k in range(top, 0, -1):  # a loop over levels (~log2 M), not nodes
        half = 1 << (k - 1)
        np.minimum(table[k - 1], table[k], out=table[k - 1])
        np.minimum(table[k - 1, half:], table[k, : m - half], out=table[k - 1, half:])
    return table[0]
