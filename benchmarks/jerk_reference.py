"""The bench's independent jerk-limited reference: a fine-grid sequential LP, fully converged.

Written apart from the planner (it imports nothing of nurbscli.plan.jerk) and discretized
differently, so that agreeing with it means something:

* variables x_i = s'^2 only, on a FINE grid: the project's planning grid,
  uniform nodes every ``spacing`` and a geometric grading towards both rest
  ends (ratio ``grading``);
* s'' and x'' by the three-point finite differences of the non-uniform
  grid; the jerk bound |x''| sqrt(x)/2 <= jmax at every interior node, with
  x^(-1/2) replaced by its tangent at the iterate (conservative);
* |a| <= amax as the inscribed 64-gon (0.03 % inside the circle), the speed
  limit min(vmax, planning chord rule) where the planner uses it;
* rest at both ends: no node row sees the acceleration jump at a rest node
  (a linear x from rest has x'' = 0 at every interior node), so x is bounded
  by the fastest start from rest, full jerk then full acceleration,
  x <= x_R(d) with d the distance to the nearer end (a true upper bound of
  any jerk-limited motion, so it cuts nothing off);
* the time sum 2h/(v_i + v_{i+1}), 3h/v on the first and last interval
  (x ~ d^(4/3) from rest);
* ONE LP over the whole path per iteration (no windows), a line search on the
  time, iterated until the time changes by less than 1e-8.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

EDGES = 64


def fine_nodes(s_plan: np.ndarray, spacing: float, first: float, grading: float) -> np.ndarray:
    """Planning nodes, uniform nodes, and geometric nodes from both ends, sorted."""
    length = float(s_plan[-1])
    uni = np.linspace(0.0, length, max(int(np.ceil(length / spacing)), 2) + 1)
    k = int(np.ceil(np.log(max(spacing / first, 1.0)) / np.log(grading))) + 1
    geo = first * grading ** np.arange(k)
    geo = geo[geo < min(spacing, 0.5 * length)]
    nodes = np.unique(np.concatenate([s_plan, uni, geo, length - geo]))
    # merge nodes that coincide up to round-off (planning and uniform nodes)
    keep = np.concatenate([[True], np.diff(nodes) > 1e-11])
    keep[-1] = True
    keep[-2] &= nodes[-1] - nodes[-2] > 1e-11
    return nodes[keep]


def _rows(s, X, kappa, amax, jmax):
    """Inequality rows A x <= b of the linearization at X (interior nodes 1..n-2)."""
    n = len(s)
    h = np.diff(s)
    i = np.arange(1, n - 1)
    hl, hr = h[:-1], h[1:]
    # x''_i = c_l x_{i-1} + c_0 x_i + c_r x_{i+1}
    c_l = 2.0 / (hl * (hl + hr))
    c_r = 2.0 / (hr * (hl + hr))
    c_0 = -(c_l + c_r)
    # x'_i (three-point) = d_l x_{i-1} + d_0 x_i + d_r x_{i+1}
    d_l = -hr / (hl * (hl + hr))
    d_r = hl / (hr * (hl + hr))
    d_0 = -(d_l + d_r)
    Xi = X[i]
    rows, cols, vals, rhs = [], [], [], []
    r = 0
    # jerk: sg*x''_i * sqrt(Xi)/(2 jmax) + 0.5 x_i/Xi <= 1.5
    w = np.sqrt(Xi) / (2.0 * jmax)
    for sg in (1.0, -1.0):
        idx = r + np.arange(i.size)
        rows += [idx, idx, idx]
        cols += [i - 1, i, i + 1]
        vals += [sg * w * c_l, sg * w * c_0 + 0.5 / Xi, sg * w * c_r]
        rhs.append(np.full(i.size, 1.5))
        r += i.size
    # |a| polygon: cos(phi) a + sin(phi) kappa x <= amax cos(pi/E), a = x'/2
    reach = amax * np.cos(0.5 * np.pi / EDGES)
    for e in range(EDGES):
        phi = (e + 0.5) * np.pi / EDGES
        ca, sa = np.cos(phi), np.sin(phi)
        # only rows that can bind below the iterate's trust bound
        keep = np.flatnonzero(
            amax * np.sin(min(e, EDGES - 1 - e) * np.pi / EDGES) <= kappa[i] * 1.5 * Xi
        )
        ii = i[keep]
        idx = r + np.arange(ii.size)
        rows += [idx, idx, idx]
        cols += [ii - 1, ii, ii + 1]
        vals += [0.5 * ca * d_l[keep], 0.5 * ca * d_0[keep] + sa * kappa[ii], 0.5 * ca * d_r[keep]]
        rhs.append(np.full(ii.size, reach))
        r += ii.size
    A = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(r, n)
    )
    return A, np.concatenate(rhs)


def path_time(s, x) -> float:
    v = np.sqrt(np.maximum(x, 0.0))
    h = np.diff(s)
    mid = 2.0 * h[1:-1] / np.maximum(v[1:-2] + v[2:-1], 1e-300)
    return float(3.0 * h[0] / max(v[1], 1e-300) + mid.sum() + 3.0 * h[-1] / max(v[-2], 1e-300))


def time_grad(s, x) -> np.ndarray:
    v = np.sqrt(np.maximum(x, 1e-300))
    h = np.diff(s)
    g = np.zeros(len(s))
    w = -h[1:-1] / (v[1:-2] + v[2:-1]) ** 2
    g[1:-2] += w / v[1:-2]
    g[2:-1] += w / v[2:-1]
    g[1] += -1.5 * h[0] / v[1] ** 3
    g[-2] += -1.5 * h[-1] / v[-2] ** 3
    return g


def rest_envelope(d, amax, jmax) -> np.ndarray:
    """Largest x = v^2 at distance d from rest under |jerk| <= jmax, |a| <= amax."""
    tj = amax / jmax
    dj, vj = jmax * tj**3 / 6.0, 0.5 * jmax * tj * tj
    t = np.cbrt(6.0 * np.maximum(d, 0.0) / jmax)
    v = np.where(
        d <= dj, 0.5 * jmax * t * t, np.sqrt(vj * vj + 2.0 * amax * np.maximum(d - dj, 0.0))
    )
    return v * v


def reference_slp(s, speed_limit, kappa, amax, jmax, x_start, *, trust=0.5, tol=1e-8, max_iter=200):
    """Fully converged SLP on the fine grid; returns (x, time, iterations)."""
    n = len(s)
    cap = np.minimum(np.square(speed_limit), rest_envelope(np.minimum(s, s[-1] - s), amax, jmax))
    cap[0] = cap[-1] = 0.0
    x = np.minimum(x_start, cap)
    t_old = np.inf
    feasible = False
    for it in range(1, max_iter + 1):
        X = np.maximum(x, 1e-300)
        X[0] = X[-1] = 1.0  # unused: rest nodes have no rows
        A, b = _rows(s, X, kappa, amax, jmax)
        c = time_grad(s, X) * X  # columns scaled by X below
        c /= np.max(np.abs(c))
        hi = np.minimum(cap, (1.0 + trust) * X)
        hi[0] = hi[-1] = 0.0
        res = linprog(
            c,
            A_ub=A @ sp.diags(X),
            b_ub=b,
            bounds=np.column_stack([np.zeros(n), hi / X]),
            method="highs-ds",
            options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
        )
        if res.status != 0:
            raise RuntimeError(f"reference LP: {res.message}")
        xn = res.x * X
        if feasible:
            theta, best = 1.0, None
            for _ in range(8):
                xt = x + theta * (xn - x)
                tt = path_time(s, xt)
                if tt < t_old:
                    best = (xt, tt)
                    break
                theta *= 0.5
            if best is None:
                return x, t_old, it
            x, t_new = best
        else:
            x, t_new = xn, path_time(s, xn)
        feasible = True
        if t_old - t_new <= tol * t_new:
            return x, t_new, it
        t_old = t_new
    return x, t_old, max_iter


def acceleration_only(s, speed_limit, kappa, amax) -> np.ndarray:
    """A plain per-node forward/backward pass in (s, x) with the exact circle, the
    starting point of the reference (x_acc is an upper bound of its result)."""
    lim = np.minimum(np.square(speed_limit), amax / np.maximum(kappa, 1e-300)).tolist()
    kap = kappa.tolist()
    h = np.diff(s).tolist()
    n = len(s)
    fwd = [0.0] * n
    for i in range(n - 1):
        room = max(amax * amax - (kap[i] * fwd[i]) ** 2, 0.0)
        fwd[i + 1] = min(lim[i + 1], fwd[i] + 2 * h[i] * np.sqrt(room))
    bwd = [0.0] * n
    for i in range(n - 1, 0, -1):
        room = max(amax * amax - (kap[i] * bwd[i]) ** 2, 0.0)
        bwd[i - 1] = min(fwd[i - 1], bwd[i] + 2 * h[i - 1] * np.sqrt(room))
    return np.array(bwd)
