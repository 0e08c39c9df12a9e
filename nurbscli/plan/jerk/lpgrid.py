"""Where the jerk-limited plan needs nodes: rest nodes, cruises, and the refined LP grid.

The planning grid (nurbscli.plan.grid) is geometric: up to 8 servo steps a
node, 16 ms at full speed, while a jerk phase lasts amax/jmax = 25 ms. Where
the jerk limit can bind the LP grid is refined so that an interval lasts at
most ``dt_fine`` and changes the speed by at most ``dv_rel`` (the jerk inside
an interval is k*v, bounded at the faster end). Near a rest node the speed
grows like d^(2/3) (full jerk) then d^(1/2) (full acceleration), so the
relative criterion grades the nodes geometrically there, from the end of a
constant-jerk rest piece. Cruises (the acceleration-only optimum on a
constant speed limit, far from any change) keep the planning nodes and are
held fixed at x = x_lim, a = 0.
"""

from __future__ import annotations

import numpy as np

from nurbscli.plan.jerk.scurve import first_switch_time
from nurbscli.plan.settings import JerkSettings
from nurbscli.plan.topp import variable_min_filter

# Relative flatness of a cruise: neighbouring squared speeds equal to this.
_FLAT = 1e-12
# Two rest nodes closer than this [m] are one (the piece between them would
# be shorter than any servo's resolution, and its rest pieces than an ulp of s).
MIN_PIECE = 1e-9
# Auxiliary points per e-fold of the distance from a rest node, and per
# planning interval elsewhere, on which the node density is integrated.
_AUX_PER_EFOLD = 40
_AUX_PER_INTERVAL = 8
# A planning node leaves the LP grid where the LP wants nodes this many times
# farther apart than the planning grid has them.
_DENSE = 3.0


def rest_nodes(s: np.ndarray, x_acc: np.ndarray, vmax: float, share: float) -> np.ndarray:
    """Indices of the rest nodes: both ends, and the slowest node of every interior
    run where the acceleration-only speed is below share*vmax, (R,) sorted."""
    slow = x_acc < (share * vmax) ** 2
    slow[0] = slow[-1] = False
    rests = [0, len(s) - 1]
    if slow.any():
        d = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
        starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
        seg = np.repeat(np.arange(starts.size), stops - starts)
        idx = np.flatnonzero(slow)
        order = np.lexsort((x_acc[idx], seg))
        first = np.concatenate([[True], seg[order][1:] != seg[order][:-1]])
        rests.extend(idx[order][first].tolist())
    return _apart(s, np.unique(np.array(rests)))


def _apart(s: np.ndarray, rests: np.ndarray) -> np.ndarray:
    """The rest nodes without those closer than MIN_PIECE (or one interval) to
    the previous one kept: the ends stay, an interior rest beside an end goes.
    A short loop over the rest nodes (few: the near-cusps), not the nodes."""
    kept = [int(rests[0])]
    for r in rests[1:].tolist():
        if r - kept[-1] >= 2 and s[r] - s[kept[-1]] >= MIN_PIECE:
            kept.append(r)
        elif r == rests[-1]:
            kept[-1] = r if len(kept) > 1 else kept[-1]
            if len(kept) == 1:
                kept.append(r)
    return np.array(kept)


def cruise_nodes(s, x_acc, amax: float, jmax: float, margin: float) -> np.ndarray:
    """Nodes held fixed at (x_acc, a = 0), (M,) bool: x_acc is constant at the node and
    at every node within R = v_top*(amax/jmax + margin) of it (v_top its top speed).

    On a line the jerk-limited plan leaves (joins) a cruise v*Tj/2 before
    (after) the acceleration-only one, Tj = amax/jmax; the plan checks that
    no cruise border pins it and widens the windows if one does.
    """
    flat = np.zeros(len(s), dtype=bool)
    same = np.abs(np.diff(x_acc)) <= _FLAT * np.maximum(x_acc[1:], x_acc[:-1])
    flat[1:-1] = same[:-1] & same[1:] & (x_acc[1:-1] > 0)
    reach = np.sqrt(float(np.max(x_acc))) * (amax / jmax + margin)
    # max over the window |s_i - s_j| <= reach of "node j is not flat"
    near_change = -variable_min_filter(-np.where(flat, 0.0, 1.0), s, np.full(len(s), reach))
    return flat & (near_change < 0.5)


def rest_piece_length(piece_length: float, amax: float, jmax: float, share: float) -> float:
    """Length [m] of the constant-jerk piece at a rest node: full jerk for
    share times the shortest possible first jerk phase."""
    t1 = share * first_switch_time(piece_length, amax, jmax)
    return jmax * t1**3 / 6.0


def rest_speed_bound(d, amax, jmax):
    """Upper bound [m/s] on the speed at distance d [m] from rest: full jerk until
    amax, then full acceleration."""
    tj = amax / jmax
    dj = jmax * tj**3 / 6.0
    vj = 0.5 * jmax * tj * tj
    jerk_phase = 0.5 * jmax * (6.0 * np.maximum(d, 0.0) / jmax) ** (2.0 / 3.0)
    accel_phase = np.sqrt(vj * vj + 2.0 * amax * np.maximum(d - dj, 0.0))
    return np.where(d <= dj, jerk_phase, accel_phase)


def lp_grid(
    s: np.ndarray,
    x_acc: np.ndarray,
    rests: np.ndarray,
    fixed: np.ndarray,
    amax: float,
    jmax: float,
    settings: JerkSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """The LP grid: the planning nodes plus refinement of every run between fixed nodes.

    Returns
    -------
    s_new : (n,) [m] sorted: the planning nodes (but those strictly inside a
        rest piece, and those where the planning grid is much denser than the
        LP needs), the moving ends of the rest pieces, the refinement
    d1 : (pieces,) [m] the rest-piece length of each piece
    """
    pieces = np.diff(s[rests])
    d1 = np.array(
        [rest_piece_length(L, amax, jmax, settings.rest_share) for L in pieces]
    )  # per piece (a short loop over pieces, not nodes)
    # the ends of the constant-jerk rest pieces: d1 after each piece's start, before its end
    ends = np.concatenate([s[rests[:-1]] + d1, s[rests[1:]] - d1])
    # auxiliary points: planning nodes, sub-points of every interval, log-spaced from rests
    sub = (
        s[:-1, None] + np.diff(s)[:, None] * (np.arange(1, _AUX_PER_INTERVAL) / _AUX_PER_INTERVAL)
    ).ravel()
    logs = []
    for r0, r1, d in zip(s[rests[:-1]], s[rests[1:]], d1, strict=True):
        span = r1 - r0
        k = max(int(_AUX_PER_EFOLD * np.log(max(span / d, 1.0))), 2)
        dd = d * np.exp(np.linspace(0.0, np.log(max(span / d, 1.0)), k))
        logs.extend([r0 + dd, r1 - dd])
    aux = np.unique(np.concatenate([s, sub, ends] + logs))
    aux = aux[(aux >= s[0]) & (aux <= s[-1])]
    # the speed estimate: acceleration-only optimum, and the rest bound from the nearest rest
    ri = np.clip(np.searchsorted(s[rests], aux), 1, len(rests) - 1)
    dist = np.minimum(aux - s[rests[ri - 1]], s[rests[ri]] - aux)
    v_est = np.minimum(np.sqrt(np.interp(aux, s, x_acc)), rest_speed_bound(dist, amax, jmax))
    v_est = np.maximum(v_est, 1e-300)
    # nodes wanted on each auxiliary interval: its duration over dt_fine, its
    # relative speed change over dv_rel
    lnv = np.log(v_est)
    part = np.maximum(
        np.diff(aux) / (np.minimum(v_est[1:], v_est[:-1]) * settings.dt_fine),
        np.abs(np.diff(lnv)) / settings.dv_rel,
    )
    # none inside a rest piece, none between two cruise nodes
    inside_rest = dist < d1[ri - 1] * (1 - 1e-9)
    fixed_aux = np.interp(aux, s, fixed.astype(float)) > 0.999
    skip = inside_rest | fixed_aux
    part = np.where(skip[1:] | skip[:-1], 0.0, part)
    cum = np.concatenate([[0.0], np.cumsum(part)])
    count = int(np.floor(cum[-1]))
    new = np.interp(np.arange(1, count + 1), cum, aux) if count > 0 else np.zeros(0)
    planning = s[_sparse_planning_nodes(s, aux, part, rests, fixed)]
    merged = np.unique(np.concatenate([planning, ends, new]))
    # drop refinement nodes that nearly coincide with a kept node
    keep = np.ones(merged.size, dtype=bool)
    tiny = np.flatnonzero(np.diff(merged) < 1e-9 * max(s[-1], 1.0))
    keep[tiny + 1] = False
    keep[np.searchsorted(merged, planning)] = True
    keep[np.searchsorted(merged, ends)] = True
    # nodes strictly inside a rest piece leave the grid: the piece is one
    # interval of constant jerk, their limits become rows of its moving end
    mi = np.clip(np.searchsorted(s[rests], merged), 1, len(rests) - 1)
    mdist = np.minimum(merged - s[rests[mi - 1]], s[rests[mi]] - merged)
    keep &= ~((mdist > 0) & (mdist < d1[mi - 1] * (1 - 1e-9)))
    return merged[keep], d1


def _sparse_planning_nodes(s, aux, part, rests, fixed) -> np.ndarray:
    """Planning nodes the LP grid keeps, (M,) bool.

    Where the planning grid is more than _DENSE times denser than the LP
    criteria ask (near a cusp |C'(u)| collapses and the grid follows it for
    the s -> u map, not for the feed), its nodes are left out of the LP and
    their limits folded into the neighbouring LP nodes (layout.fold). Rest
    nodes, cruise nodes and their neighbours always stay.
    """
    wanted = part / np.maximum(np.diff(aux), 1e-300)  # LP nodes per metre
    at = np.clip(np.searchsorted(aux, s, side="right") - 1, 0, len(part) - 1)
    h = np.diff(s)
    spacing = np.maximum(np.concatenate([[h[0]], h]), np.concatenate([h, [h[-1]]]))
    keep = spacing * wanted[at] * _DENSE >= 1.0
    keep[rests] = True
    near_fixed = fixed.copy()
    near_fixed[1:] |= fixed[:-1]
    near_fixed[:-1] |= fixed[1:]
    keep |= near_fixed
    keep[0] = keep[-1] = True
    return keep
