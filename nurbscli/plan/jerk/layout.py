"""Where the jerk-limited plan has its nodes, and the limits it honours on them.

* rest nodes, cruises and the LP grid (lpgrid.py), from the
  acceleration-only optimum;
* the limits on the LP grid: interpolated from the planning grid, planning
  nodes left out of it folded into their neighbours, planning nodes inside
  rest pieces kept as rows of the pieces' moving ends (InnerNodes);
* the rest pieces' acceleration caps and the first iterate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from nurbscli.plan.constraints import CirclePolygon, LinearBounds
from nurbscli.plan.jerk.lpgrid import cruise_nodes, lp_grid, rest_nodes, rest_speed_bound
from nurbscli.plan.jerk.problem import InnerNodes, JerkProblem
from nurbscli.plan.jerk.scurve import rest_piece_accel_cap
from nurbscli.plan.jerk.timeprofile import NORMAL, REST_END, REST_START
from nurbscli.plan.settings import PlannerSettings
from nurbscli.plan.topp import plan_speed


def jerk_scale(prob: JerkProblem) -> float:
    """The tangential jerk [m/s^3] that the limits allow at least where the path is
    straight: jmax, or the least c/|k| of the jerk rows (a joint's jmax/|q_s|),
    for grids and reaches."""
    cands = [np.inf if prob.jmax is None else prob.jmax]
    m = len(prob.s)
    for rows in prob.jerks:
        k, _, _, c = rows.rows(m)
        with np.errstate(divide="ignore", invalid="ignore"):
            cands.append(float(np.min(c / np.max(np.abs(k), axis=0))))
    return float(min(cands))


def rest_jerk_cap(prob: JerkProblem, nodes: np.ndarray) -> np.ndarray:
    """Jerk cap [m/s^3] of the rest piece at given nodes: jmax and, to leading order
    in the (tiny) speed there, each jerk row's c/|k| (a joint's jmax/|q_s|)."""
    cap = np.full(nodes.size, np.inf if prob.jmax is None else prob.jmax)
    m = len(prob.s)
    for rows in prob.jerks:
        k, _, _, c = rows.rows(m)
        with np.errstate(divide="ignore"):
            cap = np.minimum(cap, np.min(c[nodes] / np.abs(k[nodes]), axis=1))
    return cap


def with_inner(prob: JerkProblem, lp: JerkProblem, rests: np.ndarray, d1: np.ndarray):
    """The LP-grid problem with the planning nodes strictly inside rest pieces as
    InnerNodes of the pieces' moving ends (rows scaled by the constant-jerk shape)."""
    s, s_lp = prob.s, lp.s
    ri = np.clip(np.searchsorted(s[rests], s), 1, len(rests) - 1)
    before, after = s - s[rests[ri - 1]], s[rests[ri]] - s
    d = np.minimum(before, after)
    piece = d1[ri - 1]
    idx = np.flatnonzero((d > 0) & (d < piece * (1 - 1e-9)))
    if idx.size == 0:
        return lp
    from_start = before[idx] <= after[idx]
    end_s = np.where(from_start, s[rests[ri[idx] - 1]] + piece[idx], s[rests[ri[idx]]] - piece[idx])
    host = np.clip(np.searchsorted(s_lp, end_s), 0, len(s_lp) - 1)
    inner = InnerNodes(host=host, ratio=d[idx] / piece[idx], problem=prob.take(idx))
    return replace(lp, inner=inner)


def fold(prob: JerkProblem, lp: JerkProblem, rests, d1) -> JerkProblem:
    """Fold the limits of planning nodes left out of the LP grid (outside rest
    pieces) into the two LP nodes around each: the least speed limit, the
    largest curvature, and a joint row where the left-out node's is stronger.

    An LP interval is short in time and in speed change, so (x, a) barely
    vary across it and the neighbourhood's worst limit at its ends stands
    for the limits inside; the samples are checked exactly afterwards.
    """
    s, s_lp = prob.s, lp.s
    pos = np.minimum(np.searchsorted(s_lp, s), len(s_lp) - 1)
    ri = np.clip(np.searchsorted(s[rests], s), 1, len(rests) - 1)
    d = np.minimum(s - s[rests[ri - 1]], s[rests[ri]] - s)
    out = np.flatnonzero((s_lp[pos] != s) & ~((d > 0) & (d < d1[ri - 1] * (1 - 1e-9))))
    if out.size == 0:
        return lp
    j = np.clip(np.searchsorted(s_lp, s[out]) - 1, 0, len(s_lp) - 2)
    nodes = np.concatenate([j, j + 1])
    src = np.concatenate([out, out])
    speed = lp.speed_limit.copy()
    np.minimum.at(speed, nodes, prob.speed_limit[src])
    bounds = []
    for b_lp, b in zip(lp.bounds, prob.bounds, strict=True):
        if isinstance(b, CirclePolygon):
            kappa = b_lp.kappa.copy()
            np.maximum.at(kappa, nodes, b.kappa[src])
            bounds.append(replace(b_lp, kappa=kappa))
        elif np.ndim(b.a) == 2 and np.shape(b.a)[0] > 1:
            a, bb, c = b_lp.a.copy(), b_lp.b.copy(), np.array(b_lp.c, dtype=float, copy=True)
            strength = np.abs(b.a[src]) + np.abs(b.b[src])
            stronger = strength > np.abs(a[nodes]) + np.abs(bb[nodes])
            nn, ss = np.nonzero(stronger)
            a[nodes[nn], ss] = b.a[src[nn], ss]
            bb[nodes[nn], ss] = b.b[src[nn], ss]
            bounds.append(LinearBounds(a=a, b=bb, c=c, name=b_lp.name))
        else:
            bounds.append(b_lp)
    return replace(lp, speed_limit=speed, bounds=tuple(bounds))


def rest_caps(lp: JerkProblem, kind: np.ndarray, h: np.ndarray) -> np.ndarray:
    """|a| bound at the moving end of every rest piece (inf elsewhere), (n,):
    rest_piece_accel_cap of the piece's length and its jerk cap, the least of
    jmax and, to leading order, each joint's jmax_m/|q_s| at both ends and
    at the inner nodes of the piece."""
    starts, ends = np.flatnonzero(kind == REST_START), np.flatnonzero(kind == REST_END)
    moving = np.concatenate([starts + 1, ends])
    resting = np.concatenate([starts, ends + 1])
    jcap = np.full(len(lp.s), np.inf)
    jcap[moving] = np.minimum(rest_jerk_cap(lp, moving), rest_jerk_cap(lp, resting))
    if lp.inner is not None and lp.inner.problem.jerks:
        inner = lp.inner.problem
        np.minimum.at(jcap, lp.inner.host, rest_jerk_cap(inner, np.arange(len(inner.s))))
    length = np.full(len(lp.s), np.inf)
    length[moving] = np.concatenate([h[starts], h[ends]])
    cap = np.full(len(lp.s), np.inf)
    cap[moving] = rest_piece_accel_cap(length[moving], jcap[moving])
    return cap


def kinds(rest: np.ndarray) -> np.ndarray:
    kind = np.full(len(rest) - 1, NORMAL, dtype=np.int8)
    kind[rest[:-1]] = REST_START
    kind[rest[1:]] = REST_END
    if np.any(rest[:-1] & rest[1:]):
        raise ValueError("two adjacent rest nodes: a piece needs at least two intervals")
    return kind


@dataclass(frozen=True, kw_only=True, eq=False)
class Layout:
    """Where the plan has its nodes (kept by a plan so a repair re-uses them).

    rests : (R,) int       planning-grid indices of the rest nodes
    d1 : (R-1,) [m]        rest-piece length of each piece
    s : (n,) [m]           the LP grid
    rest, fixed : (n,)     rest nodes, cruise nodes on the LP grid
    cruise : (n,)          x of the cruise nodes [m^2/s^2]
    """

    rests: np.ndarray
    d1: np.ndarray
    s: np.ndarray
    rest: np.ndarray
    fixed: np.ndarray
    cruise: np.ndarray


def layout(prob: JerkProblem, settings: PlannerSettings, margin: float) -> Layout:
    """Rest nodes, cruises and the LP grid, from the acceleration-only optimum."""
    amax = prob.amax if prob.amax is not None else np.inf
    jscale = jerk_scale(prob)
    x_acc = plan_speed(prob.s, prob.speed_limit, prob.bounds, rest_ends=True, settings=settings)
    vtop = float(np.max(np.where(np.isfinite(prob.speed_limit), prob.speed_limit, 0.0)))
    rests = rest_nodes(prob.s, x_acc, vtop, settings.jerk.rest_speed_share)
    fixed = cruise_nodes(prob.s, x_acc, amax, jscale, margin)
    fixed[rests] = False
    s_lp, d1 = lp_grid(prob.s, x_acc, rests, fixed, amax, jscale, settings.jerk)
    old = np.minimum(np.searchsorted(s_lp, prob.s), len(s_lp) - 1)
    rest = np.zeros(s_lp.size, dtype=bool)
    rest[old[rests]] = True
    fixed_lp = np.zeros(s_lp.size, dtype=bool)
    fixed_lp[old[fixed]] = True
    cruise = np.zeros(s_lp.size)
    cruise[old[fixed]] = x_acc[fixed]
    return Layout(rests=rests, d1=d1, s=s_lp, rest=rest, fixed=fixed_lp, cruise=cruise)


def limits_on_grid(prob: JerkProblem, lay: Layout):
    """The problem on the LP grid, interval kinds, rest caps and the bound on x."""
    lp = with_inner(prob, fold(prob, prob.at(lay.s), lay.rests, lay.d1), lay.rests, lay.d1)
    kind = kinds(lay.rest)
    rest_cap = rest_caps(lp, kind, np.diff(lay.s))
    x_cap = np.square(np.where(lay.rest, 0.0, lp.speed_limit))
    if lp.inner is not None:  # the inner nodes' speed limits, at the moving ends
        inn = lp.inner
        np.minimum.at(x_cap, inn.host, np.square(inn.problem.speed_limit) * inn.ratio ** (-4 / 3))
    return lp, kind, rest_cap, x_cap


def first_iterate(lp: JerkProblem, lay: Layout, x_cap: np.ndarray, settings: PlannerSettings):
    """The first tangent point: the acceleration-only optimum on the LP grid,
    and near a rest node no faster than full jerk then full acceleration from
    rest allow (x_acc grows like d there, the jerk-limited plan like d^(4/3):
    a tangent point far above the result makes the first step needlessly
    conservative); cruise nodes hold their cruise."""
    amax = lp.amax if lp.amax is not None else np.inf
    r_s = lay.s[lay.rest]
    ri = np.clip(np.searchsorted(r_s, lay.s), 1, len(r_s) - 1)
    dist = np.minimum(lay.s - r_s[ri - 1], r_s[ri] - lay.s)
    bound = rest_speed_bound(dist, amax, jerk_scale(lp))
    x0 = plan_speed(
        lay.s, np.minimum(np.sqrt(x_cap), bound), lp.bounds, rest_ends=True, settings=settings
    )
    x0[lay.fixed] = lay.cruise[lay.fixed]
    a0 = np.where(lay.fixed | lay.rest, 0.0, 0.5 * np.gradient(x0, lay.s))
    return x0, a0
