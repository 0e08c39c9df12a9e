"""From the planned s(t) to servo setpoints: the s -> u map and true chord errors."""

from __future__ import annotations

import numpy as np

from nurbscli.constants import (
    CHORD_NEWTON_CONVERGED,
    CHORD_NEWTON_STEPS,
    HERMITE_NEWTON_STEPS,
    HERMITE_PROBES,
    SEGMENT_GAUSS_NODES,
)
from nurbscli.nurbs import NurbsCurve, gauss_arc_lengths
from nurbscli.pathgrid import PathGrid


def param_from_length(grid: PathGrid, s) -> np.ndarray:
    """u(s) by quintic Hermite interpolation of (u, du/ds, d2u/ds2) on the grid, (N,).

    The grid is dense relative to the radius of curvature, so the map is
    accurate to round-off: no Taylor truncation, hence no feed fluctuation.
    """
    s = np.asarray(s, dtype=float)
    gs = grid.s
    j = np.clip(np.searchsorted(gs, s, side="right") - 1, 0, len(gs) - 2)
    h = gs[j + 1] - gs[j]
    t = (s - gs[j]) / h
    u, us, uss = grid.u, grid.u_s, grid.u_ss
    # the interval's right end takes the left-hand limits (they differ at knots)
    us_end = grid.u_s_left if grid.u_s_left is not None else us
    uss_end = grid.u_ss_left if grid.u_ss_left is not None else uss
    t2 = t * t
    t3 = t2 * t
    t4 = t3 * t
    t5 = t4 * t
    h00 = 1 - 10 * t3 + 15 * t4 - 6 * t5
    h10 = t - 6 * t3 + 8 * t4 - 3 * t5
    h20 = 0.5 * (t2 - 3 * t3 + 3 * t4 - t5)
    h21 = 0.5 * (t3 - 2 * t4 + t5)
    h11 = -4 * t3 + 7 * t4 - 3 * t5
    h01 = 10 * t3 - 15 * t4 + 6 * t5
    out = (
        h00 * u[j]
        + h10 * h * us[j]
        + h20 * h * h * uss[j]
        + h21 * h * h * uss_end[j + 1]
        + h11 * h * us_end[j + 1]
        + h01 * u[j + 1]
    )
    lo, hi = grid.u[0], grid.u[-1]
    return np.clip(out, lo, hi)


def chord_errors(
    curve: NurbsCurve, u: np.ndarray, points: np.ndarray | None = None, d1: np.ndarray | None = None
) -> np.ndarray:
    """TRUE chord error of each segment [u_{k-1}, u_k], (N,) [m]; 0 for the first row.

    The largest distance between the arc and its chord's line, maximized on
    the curve itself, not estimated from curvature.

    On a polynomial curve a segment inside one knot span IS the cubic
    Hermite of its end points and end derivatives, so its normal offset is
    n(t) = t(1-t)[(1-t)A - tB] with A, B the end derivatives' components
    normal to the chord; |n| is maximized by Newton's method on its
    logarithm, in closed-form arithmetic. Rational curves and segments that
    cross a knot are maximized by Newton's method on the curve.
    """
    u = np.asarray(u, dtype=float)
    if points is None or d1 is None:
        points, d1 = curve.derivatives(u, 1)
    p0 = points[:-1]
    chord = points[1:] - p0
    length = np.linalg.norm(chord, axis=1)
    e = chord / np.where(length > 0, length, 1.0)[:, None]
    ua, ub = u[:-1], u[1:]
    du = (ub - ua)[:, None]
    a_vec = _perp(d1[:-1] * du, e)
    b_vec = _perp(d1[1:] * du, e)
    best = _hermite_offset_max(a_vec, b_vec)
    bp = curve.breakpoints
    span_a = np.searchsorted(bp, ua, side="right")
    span_b = np.searchsorted(bp, ub, side="left")
    general = np.flatnonzero(span_a != span_b) if not curve.is_rational else np.arange(len(ua))
    if curve.degree > 3:
        general = np.arange(len(ua))
    if general.size:
        best[general] = _curve_newton_max(curve, ua[general], ub[general], p0[general], e[general])
    return np.concatenate([[0.0], best])


def _perp(v: np.ndarray, e: np.ndarray) -> np.ndarray:
    return v - np.einsum("ij,ij->i", v, e)[:, None] * e


def _hermite_offset_max(a_vec: np.ndarray, b_vec: np.ndarray) -> np.ndarray:
    """max over t in [0, 1] of |t(1-t)(A - t(A+B))|, (K,)."""
    # normalize per segment: the offsets are tiny and their squares underflow
    scale = np.maximum(np.linalg.norm(a_vec, axis=1), np.linalg.norm(b_vec, axis=1))
    flat = scale <= 0
    scale = np.where(flat, 1.0, scale)
    a_vec = a_vec / scale[:, None]
    b_vec = b_vec / scale[:, None]
    g = a_vec + b_vec
    a2 = np.einsum("ij,ij->i", a_vec, a_vec)
    ag = np.einsum("ij,ij->i", a_vec, g)
    g2 = np.einsum("ij,ij->i", g, g)
    # start from the best of a coarse sample, not t = 1/2: on a strongly
    # asymmetric or S-shaped segment log|n| is not concave at 1/2 and Newton
    # would stay there (12 % under the true maximum seen)
    probe = np.arange(1, HERMITE_PROBES + 1) / (HERMITE_PROBES + 1.0)
    q_probe = np.maximum(a2[:, None] - 2 * probe * ag[:, None] + probe * probe * g2[:, None], 0.0)
    t = probe[np.argmax(probe * (1 - probe) * np.sqrt(q_probe), axis=1)]
    for _ in range(HERMITE_NEWTON_STEPS):
        q = np.maximum(a2 - 2 * t * ag + t * t * g2, 1e-30)
        w = t * g2 - ag
        d1 = 1 / t - 1 / (1 - t) + w / q
        d2 = -1 / t**2 - 1 / (1 - t) ** 2 + (g2 * q - 2 * w * w) / q**2
        step = np.where(d2 < 0, d1 / np.where(d2 < 0, d2, -1.0), 0.0)
        t = np.clip(t - step, 1e-6, 1 - 1e-6)
    q = np.maximum(a2 - 2 * t * ag + t * t * g2, 0.0)
    at_t = t * (1 - t) * np.sqrt(q)
    at_mid = 0.25 * np.sqrt(np.maximum(a2 - ag + 0.25 * g2, 0.0))
    return np.where(flat, 0.0, np.maximum(at_t, at_mid) * scale)


def _curve_newton_max(curve, ua, ub, p0, e) -> np.ndarray:
    """Newton's method on g(u) = |n(u)|^2/2 along the curve, from the midpoint."""
    uu = 0.5 * (ua + ub)
    best = np.zeros(len(ua))
    active = np.arange(len(ua))
    for _ in range(CHORD_NEWTON_STEPS):
        d, new_u, step = _chord_newton(
            curve, uu[active], p0[active], e[active], ua[active], ub[active]
        )
        best[active] = np.maximum(best[active], d)
        uu[active] = new_u
        active = active[np.abs(step) > CHORD_NEWTON_CONVERGED * (ub[active] - ua[active])]
        if active.size == 0:
            break
    return np.maximum(best, _normal_distance(curve(uu), p0, e))


def _normal_distance(pts, p0, e):
    r = pts - p0
    n = r - np.einsum("ij,ij->i", r, e)[:, None] * e
    return np.linalg.norm(n, axis=1)


def _chord_newton(curve, uu, p0, e, ua, ub):
    """Distance at uu and one Newton step towards the distance's maximum."""
    pts, d1, d2 = curve.derivatives(uu, 2)
    r = pts - p0
    n = r - np.einsum("ij,ij->i", r, e)[:, None] * e
    d1_perp = d1 - np.einsum("ij,ij->i", d1, e)[:, None] * e
    g1 = np.einsum("ij,ij->i", n, d1)
    g2 = np.einsum("ij,ij->i", d1_perp, d1_perp) + np.einsum("ij,ij->i", n, d2)
    step = np.where(g2 < 0, -g1 / np.where(g2 < 0, g2, -1.0), 0.0)
    return np.linalg.norm(n, axis=1), np.clip(uu - step, ua, ub), step


def segment_arc_lengths(curve: NurbsCurve, u: np.ndarray) -> np.ndarray:
    """Arc length of each segment [u_{k-1}, u_k], (N-1,) [m].

    Segments are split at the knots inside them: |C'(u)| is only piecewise
    smooth (a kink at a knot of reduced continuity, e.g. the double knots of
    an exact circle, costs Gauss quadrature across it ~1e-4 of the step).
    """
    u = np.asarray(u, dtype=float)
    inner = curve.breakpoints[1:-1]
    if inner.size == 0 or np.any(np.diff(u) < 0):
        return gauss_arc_lengths(curve, u[:-1], u[1:], nodes=SEGMENT_GAUSS_NODES)
    cuts = np.union1d(u, inner)
    at = np.searchsorted(cuts, u)
    total = np.concatenate(
        [[0.0], np.cumsum(gauss_arc_lengths(curve, cuts[:-1], cuts[1:], nodes=SEGMENT_GAUSS_NODES))]
    )
    return total[at[1:]] - total[at[:-1]]


def feed_fluctuation(arc: np.ndarray, ds: np.ndarray, reference: float) -> float:
    """max_k |arc_k - ds_k| / max(ds_k, reference): how far the servo's real
    advance departs from the scheduled one (reference = vmax*T)."""
    return float(np.max(np.abs(arc - ds) / np.maximum(ds, reference))) if len(ds) else 0.0
