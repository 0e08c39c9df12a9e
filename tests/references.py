"""Optima computed independently of the planner, for the tests and `make bench`.

Nothing here calls the planner: the curve is evaluated directly, the chord
error of a step is the distance of dense points of its arc from its chord,
and the phase plane is integrated node by node (a deliberately different
method from the planner's prefix scans).
"""

from __future__ import annotations

import math

import numpy as np


def arc_table(curve, samples: int = 40_001):
    """(s, u) at many points: the curve's arc length, for mapping s to u by interpolation."""
    s = np.linspace(0.0, curve.length, samples)
    return s, curve.param_at_length(s)


def _step_error(curve, ua, ub, probes: int = 33) -> np.ndarray:
    """The largest distance of the arcs [ua, ub] from their chord segments, (K,) [m]:
    probes uniform in u, the top refined by the parabola through its neighbours."""
    t = np.linspace(0.0, 1.0, probes)
    uu = ua[:, None] + (ub - ua)[:, None] * t
    pts = curve(uu.ravel()).reshape(len(ua), probes, 3)
    a, d = pts[:, :1], pts[:, -1:] - pts[:, :1]
    dd = np.maximum(np.sum(d * d, axis=-1), 1e-300)
    w = np.clip(np.sum((pts - a) * d, axis=-1) / dd, 0.0, 1.0)
    dist = np.linalg.norm(pts - (a + w[..., None] * d), axis=-1)
    k = np.clip(np.argmax(dist, axis=1), 1, probes - 2)
    i = np.arange(len(ua))
    d0, d1, d2 = dist[i, k - 1], dist[i, k], dist[i, k + 1]
    curv = d0 - 2 * d1 + d2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(curv < 0, d1 - (d2 - d0) ** 2 / (8 * curv), d1)


def exact_chord_speed(curve, s_nodes, *, tol, period, vmax, table=None) -> np.ndarray:
    """The largest speed whose servo step from each s keeps the TRUE chord error <= tol.

    Bisection on the step length L in [0, vmax*T], vectorized over the nodes:
    the constraint itself, not a curvature formula.
    """
    table_s, table_u = arc_table(curve) if table is None else table
    ua = np.interp(s_nodes, table_s, table_u)

    def error(length):
        ub = np.interp(np.minimum(s_nodes + length, curve.length), table_s, table_u)
        return _step_error(curve, ua, ub)

    lo = np.zeros(len(s_nodes))
    hi = np.full(len(s_nodes), vmax * period)
    fits = error(hi) <= tol
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        ok = error(mid) <= tol
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return np.where(fits, vmax, np.maximum(lo, 1e-12) / period)


def optimum(curve, *, tol, period, vmax, amax=None, stops_s=(), nodes: int = 4000) -> float:
    """The time-optimal traversal under the TRUE chord limit, vmax and |a| <= amax
    (tangential and centripetal together, the exact circle), at rest at every
    stop (and at the ends with amax); without amax, the velocity-limited time.

    A node-by-node forward/backward integration in (s, v^2) on a uniform grid.
    """
    s = np.linspace(0.0, curve.length, nodes)
    v = exact_chord_speed(curve, s, tol=tol, period=period, vmax=vmax)
    if amax is None:
        return float(np.trapezoid(1.0 / v, s))
    u = curve.param_at_length(s)
    kappa = np.nan_to_num(curve.curvature(u), nan=0.0, posinf=1e300)
    blim = np.minimum(v**2, amax / np.maximum(kappa, 1e-300))
    for stop in stops_s:
        blim[int(np.argmin(np.abs(s - stop)))] = 0.0
    blim[0] = blim[-1] = 0.0
    b = _forward_backward(blim.tolist(), kappa.tolist(), float(s[1] - s[0]), amax)
    vel = np.sqrt(np.maximum(b, 0.0))
    h = s[1] - s[0]
    return float(np.sum(2 * h / np.maximum(vel[:-1] + vel[1:], 1e-300)))


def _forward_backward(blim, kap, h, amax):
    n = len(blim)
    fwd = [0.0] * n
    for i in range(n - 1):
        room = max(amax * amax - (kap[i] * fwd[i]) ** 2, 0.0)
        fwd[i + 1] = min(blim[i + 1], fwd[i] + 2 * h * math.sqrt(room))
    bwd = list(fwd)
    for i in range(n - 1, 0, -1):
        room = max(amax * amax - (kap[i] * bwd[i]) ** 2, 0.0)
        bwd[i - 1] = min(fwd[i - 1], bwd[i] + 2 * h * math.sqrt(room))
    return np.array(bwd)


def jerk_optimum(curve, *, tol, period, vmax, amax, jmax, nodes: int = 4000) -> float:
    """The jerk-limited time-optimal traversal, rest to rest: the bench's
    fine-grid sequential LP (benchmarks/jerk_reference.py, x = s'^2 by finite
    differences, |a| as a 64-gon) on a uniform grid of ``nodes`` (graded
    towards the ends), under the TRUE chord limit and vmax. Independent of
    the planner: its speed limit and curvature come from the curve here.
    """
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    import jerk_reference

    s = jerk_reference.fine_nodes(np.array([0.0, curve.length]), curve.length / nodes, 1e-9, 1.03)
    v = exact_chord_speed(curve, s, tol=tol, period=period, vmax=vmax)
    kappa = np.nan_to_num(curve.curvature(curve.param_at_length(s)), nan=0.0, posinf=1e300)
    x_acc = jerk_reference.acceleration_only(s, v, kappa, amax)
    _, t_ref, _ = jerk_reference.reference_slp(
        s, v, kappa, amax, jmax, x_acc, tol=1e-6, max_iter=60
    )
    return float(t_ref)


def joint_limited_optimum(
    s: np.ndarray,
    q: np.ndarray,
    kappa: np.ndarray,
    speed_limit: np.ndarray,
    *,
    amax: float,
    joint_vmax: np.ndarray,
    joint_amax: np.ndarray,
) -> float:
    """Rest-to-rest time-optimal traversal of one piece under the Cartesian
    and the joints' speed and acceleration limits, node by node.

    Parameters
    ----------
    s : (N,) [m] uniform nodes along the piece
    q : (N, n) the joint path at the nodes (its derivatives are taken here by
        central differences, not from the planner's Jacobians)
    kappa : (N,) [1/m] the path's curvature
    speed_limit : (N,) [m/s] vmax and the chord limit
    amax : bound on |a| (tangential and centripetal, the exact circle)
    joint_vmax, joint_amax : (n,) per-joint limits

    With x = s'^2 and a = s'': q' = q_s s', q'' = q_s a + q_ss x. Each node's
    a-interval is the intersection of the circle's and every joint's; the
    largest x with a non-empty interval is found by bisection; then x is
    integrated forward with the largest a and backward with the smallest.
    """
    h = float(s[1] - s[0])
    q_s = np.gradient(q, h, axis=0)
    q_ss = np.gradient(q_s, h, axis=0)
    with np.errstate(divide="ignore"):
        xv = np.min((joint_vmax[None, :] / np.abs(q_s)) ** 2, axis=1)
    xmax = np.minimum(speed_limit**2, xv)
    xmax = np.minimum(xmax, amax / np.maximum(kappa, 1e-300))

    def interval(i: int, x: float) -> tuple[float, float]:
        room = max(amax * amax - (kappa[i] * x) ** 2, 0.0)
        lo, hi = -math.sqrt(room), math.sqrt(room)
        for qs, qss, am in zip(q_s[i], q_ss[i], joint_amax, strict=True):
            if abs(qs) < 1e-12:
                continue
            a1, a2 = (-am - qss * x) / qs, (am - qss * x) / qs
            lo, hi = max(lo, min(a1, a2)), min(hi, max(a1, a2))
        return lo, hi

    for i in range(len(s)):  # the largest x whose a-interval is not empty
        if interval(i, xmax[i])[0] > interval(i, xmax[i])[1]:
            lo, hi = 0.0, xmax[i]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if interval(i, mid)[0] <= interval(i, mid)[1] else (lo, mid)
            xmax[i] = lo
    x = xmax.copy()
    x[0] = x[-1] = 0.0
    for i in range(len(s) - 1):
        x[i + 1] = min(x[i + 1], x[i] + 2 * h * max(interval(i, x[i])[1], 0.0))
    for i in range(len(s) - 1, 0, -1):
        x[i - 1] = min(x[i - 1], x[i] - 2 * h * min(interval(i, x[i])[0], 0.0))
    v = np.sqrt(np.maximum(x, 0.0))
    return float(np.sum(2 * h / np.maximum(v[:-1] + v[1:], 1e-300)))
