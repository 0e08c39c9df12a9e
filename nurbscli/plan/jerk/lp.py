"""One step of the sequential LP: the jerk-limited plan linearized about an iterate.

Variables per node: x = s'^2 and a = s''. Rows (all vectorized over nodes):

* node equations (the plan's representation, nurbscli.plan.jerk.timeprofile):
  x_{j+1} - x_j = h_j (a_j + a_{j+1}) on a normal interval, x = 1.5 h a at
  the moving end of a rest piece (constant jerk from rest: x ~ s^(4/3));
* tangential jerk, |k_j| v <= jmax with k_j = (a_{j+1} - a_j)/h_j, at both ends
  e of the interval: |a_{j+1} - a_j| <= h_j jmax x_e^(-1/2);
* x >= 0 inside every interval, x_e >= (a_{j+1} - a_j) h/4 at both ends;
* the jerk rows (a joint's jerk), |c_k k + c_a a_e + c_x x_e| <= c x_e^(-1/2) at both ends;
* the acceleration rows of every node (|a| polygon, joint amax) and the
  speed limit as a bound on x.

The convex x^(-1/2) on the right is replaced by its tangent at the iterate
X, X^(-1/2) (1.5 - 0.5 x/X) <= x^(-1/2) for every x > 0 (an under-estimate),
so every solution of the step is feasible for the true rows, whatever X.
The objective is the traversal time linearized at X; x <= (1 + trust) X
keeps the step where the tangent is accurate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from nurbscli.plan.constraints import CirclePolygon
from nurbscli.plan.jerk.problem import JerkProblem
from nurbscli.plan.jerk.timeprofile import NORMAL, REST_END, REST_START
from nurbscli.plan.settings import PlannerSettings

# The tangent point never goes below this share of the largest squared
# speed: x = 0 only at rest nodes, which have no tangent rows.
_X_FLOOR = 1e-16
# Bound on |a| [m/s^2] where no row bounds it (keeps the LP bounded).
_A_BIG = 1e6


@dataclass(frozen=True, kw_only=True, eq=False)
class StepState:
    """The iterate and what is held fixed, on the LP grid (n nodes).

    x, a : (n,)       current squared speeds [m^2/s^2] and accelerations [m/s^2]
    free : (n,) bool  nodes whose (x, a) are variables of this step
    x_cap : (n,)      upper bound on x (speed limit, acceleration-only optimum)
    kind : (n-1,)     interval kinds (timeprofile.NORMAL / REST_START / REST_END)
    rest_cap : (n,)   |a| bound at the moving node of a rest piece (inf elsewhere)
    trust : float     x <= (1 + trust) x0 on the free nodes
    """

    x: np.ndarray
    a: np.ndarray
    free: np.ndarray
    x_cap: np.ndarray
    kind: np.ndarray
    rest_cap: np.ndarray
    trust: float = 0.5


class _Rows:
    """COO triplets of one constraint matrix, with their right-hand sides."""

    def __init__(self) -> None:
        self.r, self.c, self.v, self.rhs = [], [], [], []
        self.count = 0

    def add(self, cols: list, vals: list, rhs) -> None:
        """Add len(rhs) rows; cols/vals are lists of (K,) arrays, one per term."""
        rhs = np.asarray(rhs, dtype=float)
        k = rhs.size
        rows = self.count + np.arange(k)
        for col, val in zip(cols, vals, strict=True):
            self.r.append(rows)
            self.c.append(np.broadcast_to(col, (k,)))
            self.v.append(np.broadcast_to(np.asarray(val, dtype=float), (k,)))
        self.rhs.append(rhs)
        self.count += k

    def matrix(self, ncols: int):
        if self.count == 0:
            return None, None
        m = sp.csr_matrix(
            (np.concatenate(self.v), (np.concatenate(self.r), np.concatenate(self.c))),
            shape=(self.count, ncols),
        )
        return m, np.concatenate(self.rhs)


def interval_time(s, x, kind) -> np.ndarray:
    """Time of each interval in the trapezoid estimate, (n-1,) [s]: 2h/(v_j + v_{j+1}),
    3h/v at the moving end of a rest piece (the exact constant-jerk value)."""
    h = np.diff(s)
    v = np.sqrt(np.maximum(x, 0.0))
    move = np.where(kind == REST_START, v[1:], v[:-1])
    with np.errstate(divide="ignore"):
        return np.where(kind == NORMAL, 2.0 * h / (v[:-1] + v[1:]), 3.0 * h / move)


def time_gradient(s, x, kind) -> np.ndarray:
    """d(total time)/dx at the nodes, (n,) [s^3/m^2], of :func:`interval_time`."""
    h = np.diff(s)
    v = np.sqrt(np.maximum(x, _X_FLOOR))
    g = np.zeros(len(x))
    normal = kind == NORMAL
    w = np.where(normal, -h / (v[:-1] + v[1:]) ** 2, 0.0)
    np.add.at(g, np.arange(len(h)), w / v[:-1])
    np.add.at(g, np.arange(1, len(h) + 1), w / v[1:])
    rs = kind == REST_START
    re = kind == REST_END
    np.add.at(g, np.flatnonzero(rs) + 1, -1.5 * h[rs] / v[1:][rs] ** 3)
    np.add.at(g, np.flatnonzero(re), -1.5 * h[re] / v[:-1][re] ** 3)
    return g


def _node_equations(eq: _Rows, st: StepState, s, xs, pos, m, js) -> None:
    """x_{j+1} - x_j - h(a_j + a_{j+1}) = 0 (normal), x = 1.5 h a at a rest piece's moving end;
    each row divided by the local squared speed, so the LP tolerance is relative."""
    h = np.diff(s)
    kind = st.kind[js]
    nj = js[kind == NORMAL]
    sc = 1.0 / np.maximum(xs[nj], xs[nj + 1])
    hj = h[nj]
    eq.add(
        [pos[nj + 1], pos[nj], m + pos[nj], m + pos[nj + 1]],
        [sc, -sc, -hj * sc, -hj * sc],
        np.zeros(nj.size),
    )
    for kd, node, sign in ((REST_START, 1, -1.0), (REST_END, 0, 1.0)):
        jj = js[kind == kd]
        e = jj + node
        sc = 1.0 / xs[e]
        eq.add([pos[e], m + pos[e]], [sc, sign * 1.5 * h[jj] * sc], np.zeros(jj.size))


def _jerk_rows(ub: _Rows, prob: JerkProblem, st: StepState, xs, pos, m, js) -> None:
    """Tangential and joint jerk at both ends of every normal interval, tangent-linearized."""
    nj = js[st.kind[js] == NORMAL]
    h = np.diff(prob.s)[nj]
    lo, hi = pos[nj], pos[nj + 1]
    for e_off in (0, 1):
        e = nj + e_off
        xe = xs[e]
        ve = np.sqrt(xe)
        tangent = 0.5 / xe
        if prob.jmax is not None:
            # |k| v <= jmax with v^2 the largest x of the interval, at most
            # y = x_e + |a_{j+1} - a_j| h/4 (the larger end plus the vertex of a
            # concave x(s)); in the row of sign sg = sign(a_{j+1} - a_j) the bulge
            # is sg*(a_{j+1} - a_j)*h/4, so the two signs together bound it.
            # The tangent of y^(-1/2) is taken at the iterate's own y (Y), so
            # that a converged plan is a KKT point of the exact rows.
            da0 = st.a[nj + 1] - st.a[nj]
            for sg in (1.0, -1.0):
                yy = np.maximum(xe + sg * da0 * h / 4.0, 1e-3 * xe)
                c = np.sqrt(yy) / (h * prob.jmax) + 0.125 * h / yy
                ub.add([m + hi, m + lo, pos[e]], [sg * c, -sg * c, 0.5 / yy], np.full(nj.size, 1.5))
        if prob.jerks:
            _jerk_bound_rows(ub, prob, st, nj, e, e_off, h, ve, tangent, pos, m, lo, hi)
        # x(s) stays >= 0 inside the interval: x = L - k d (h - d) with L the
        # chord of x, so x >= min(x_e) - (a_{j+1} - a_j) h/4; per end, divided
        # by the iterate's x (a convex dip to rest is a rest node's business)
        sc = 1.0 / xe
        ub.add([m + hi, m + lo, pos[e]], [0.25 * h * sc, -0.25 * h * sc, -sc], np.zeros(nj.size))


def _jerk_bound_rows(ub, prob, st, nj, e, e_off, h, ve, tangent, pos, m, lo, hi) -> None:
    """|c_k k + c_a a_e + c_x x_e| sqrt(x_e) <= c at the end e of each interval,
    x_e^(-1/2) replaced by its tangent at the iterate; rows the tangential
    jerk and |a| bounds already imply (at the node's largest speed) are left out."""
    vh = np.sqrt(st.x_cap[e])
    for rows in prob.jerks:
        cols = [r[e] for r in rows.rows(len(prob.s))]
        for q in range(cols[0].shape[1]):
            kq, aq, xq, lim = (c[:, q] for c in cols)
            keep = np.isfinite(lim) & (lim > 0)
            if prob.jmax is not None and prob.amax is not None:
                worst = np.abs(kq) * prob.jmax + np.abs(aq) * prob.amax * vh + np.abs(xq) * vh**3
                keep &= worst > lim * (1.0 - 1e-9)
            k = np.flatnonzero(keep)
            if k.size == 0:
                continue
            c = ve[k] / lim[k]
            kk = kq[k] / h[k]
            ae = (lo if e_off == 0 else hi)[k]
            for sg in (1.0, -1.0):
                ub.add(
                    [m + hi[k], m + lo[k], m + ae, pos[e[k]]],
                    [sg * c * kk, -sg * c * kk, sg * c * aq[k], sg * c * xq[k] + tangent[k]],
                    np.full(k.size, 1.5),
                )


def _accel_rows(ub: _Rows, prob: JerkProblem, nodes, x_hi, pos, m) -> None:
    """The (s'', s'^2) rows of the free nodes, those that can bind below x_hi."""
    for b in prob.bounds:
        if isinstance(b, CirclePolygon):
            _circle_rows(ub, b, nodes, x_hi, pos, m)
            continue
        a = np.broadcast_to(b.a, (len(prob.s), np.shape(b.a)[-1]))
        bb = np.broadcast_to(b.b, a.shape)
        cc = np.broadcast_to(b.c, a.shape)
        a_lim = prob.amax if prob.amax is not None else np.inf
        for r in range(a.shape[1]):
            ar, br, cr = a[nodes, r], bb[nodes, r], cc[nodes, r]
            worst = np.abs(ar) * a_lim + np.maximum(br * x_hi, 0.0)
            k = np.flatnonzero(~(worst <= cr))
            if k.size:
                ub.add([m + pos[nodes[k]], pos[nodes[k]]], [ar[k], br[k]], cr[k])


def _inner_rows(ub: _Rows, prob: JerkProblem, free, x_cap, pos, m) -> None:
    """The rows of the nodes inside rest pieces, on their moving ends' variables:
    a = a_m r^(1/3), x = x_m r^(4/3) there (problem.InnerNodes)."""
    inn = prob.inner
    k = np.flatnonzero(free[inn.host])
    if k.size == 0:
        return
    host, r = inn.host[k], inn.ratio[k]
    ra, rx = np.cbrt(r), r ** (4.0 / 3.0)
    for b in inn.problem.bounds:
        if isinstance(b, CirclePolygon):
            edges = b.edges
            half = 0.5 * np.pi / edges
            radius = b.amax if b.inscribed else b.amax / np.cos(half)
            n_hi = b.kappa[k] * rx * x_cap[host]
            for e in range(edges // 2):
                sel = np.flatnonzero(radius * np.sin(e * np.pi / edges) <= n_hi * (1 + 1e-12))
                if sel.size == 0:
                    break
                phi = (e + 0.5) * np.pi / edges
                kap = b.kappa[k[sel]] * np.sin(phi) * rx[sel]
                reach = np.full(sel.size, radius * np.cos(half))
                for ca in (np.cos(phi), -np.cos(phi)):
                    ub.add([m + pos[host[sel]], pos[host[sel]]], [ca * ra[sel], kap], reach)
            continue
        a = np.broadcast_to(b.a, (len(inn.problem.s), np.shape(b.a)[-1]))[k]
        bb = np.broadcast_to(b.b, (len(inn.problem.s), a.shape[1]))[k]
        cc = np.broadcast_to(b.c, (len(inn.problem.s), a.shape[1]))[k]
        for col in range(a.shape[1]):
            ub.add([m + pos[host], pos[host]], [a[:, col] * ra, bb[:, col] * rx], cc[:, col])


def _circle_rows(ub: _Rows, b: CirclePolygon, nodes, x_hi, pos, m) -> None:
    """Edges of the |a| polygon over the centripetal range [0, kappa*x_hi] of each node."""
    edges = b.edges
    half_angle = 0.5 * np.pi / edges
    radius = b.amax if b.inscribed else b.amax / np.cos(half_angle)
    reach = radius * np.cos(half_angle)
    n_hi = b.kappa[nodes] * x_hi
    for k in range(edges // 2):
        k_nodes = np.flatnonzero(radius * np.sin(k * np.pi / edges) <= n_hi * (1 + 1e-12))
        if k_nodes.size == 0:
            break
        i = nodes[k_nodes]
        phi = (k + 0.5) * np.pi / edges
        kap = b.kappa[i] * np.sin(phi)
        for ca in (np.cos(phi), -np.cos(phi)):
            ub.add([m + pos[i], pos[i]], [np.full(i.size, ca), kap], np.full(i.size, reach))


def solve_step(
    prob: JerkProblem, st: StepState, settings: PlannerSettings, involved: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray] | None:
    """One LP step; returns the new (x, a) on all n nodes (fixed ones unchanged), or None
    when HiGHS finds no solution.

    ``involved`` (n,) bool: the nodes in the LP (free ones and the held
    neighbours whose intervals couple to them); default: the free nodes and
    both neighbours of each.
    """
    n = len(prob.s)
    free = st.free
    if involved is None:
        involved = free.copy()
        involved[1:] |= free[:-1]
        involved[:-1] |= free[1:]
    cols = np.flatnonzero(involved)
    m = cols.size
    pos = np.full(n, -1)
    pos[cols] = np.arange(m)
    js = np.flatnonzero((free[:-1] | free[1:]) & involved[:-1] & involved[1:])
    xs = np.maximum(st.x, _X_FLOOR * max(float(np.max(st.x)), 1e-300))
    eq, ub = _Rows(), _Rows()
    _node_equations(eq, st, prob.s, xs, pos, m, js)
    _jerk_rows(ub, prob, st, xs, pos, m, js)
    fn = np.flatnonzero(free)
    x_hi = np.minimum(st.x_cap[fn], (1.0 + st.trust) * xs[fn])
    _accel_rows(ub, prob, fn, x_hi, pos, m)
    if prob.inner is not None:
        _inner_rows(ub, prob, free, st.x_cap, pos, m)
    lo = np.concatenate([st.x[cols], st.a[cols]])
    hi = lo.copy()
    fc = pos[fn]
    lo[fc], hi[fc] = 0.0, x_hi
    cap = st.rest_cap[fn]
    lo[m + fc] = np.maximum(-_A_BIG, -cap)
    hi[m + fc] = np.minimum(_A_BIG, cap)
    # the moving node of a rest piece accelerates away from (towards) rest
    after_rest = np.concatenate([[False], st.kind == REST_START])[fn]
    before_rest = np.concatenate([st.kind == REST_END, [False]])[fn]
    lo[m + fc[after_rest]] = 0.0
    hi[m + fc[before_rest]] = 0.0
    # columns of x scaled by the tangent point: xi = x/X, so the time's
    # gradient (~h/v^3 near rest, ~h/v elsewhere) becomes ~h/v, the
    # interval times, and HiGHS' tolerances are relative in x
    scale = np.ones(2 * m)
    scale[:m] = xs[cols]
    c = np.zeros(2 * m)
    c[fc] = time_gradient(prob.s, xs, st.kind)[fn] * xs[fn]
    c /= max(float(np.max(np.abs(c))), 1e-300)
    a_eq, b_eq = eq.matrix(2 * m)
    a_ub, b_ub = ub.matrix(2 * m)
    diag = sp.diags(scale)
    a_eq = a_eq @ diag if a_eq is not None else None
    a_ub = a_ub @ diag if a_ub is not None else None
    tol = settings.jerk.lp_tolerance
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=b_eq,
        bounds=np.column_stack([lo / scale, hi / scale]),
        method="highs-ds",
        options={
            "primal_feasibility_tolerance": tol,
            "dual_feasibility_tolerance": tol,
            "simplex_dual_edge_weight_strategy": "devex",
        },
    )
    if res.status != 0:
        return None
    sol = res.x * scale
    x, a = st.x.copy(), st.a.copy()
    x[fn] = np.maximum(sol[fc], 0.0)
    a[fn] = sol[m + fc]
    return x, a
