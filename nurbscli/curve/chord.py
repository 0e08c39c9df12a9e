"""The geometry of servo steps: the TRUE chord error of each step and its arc length."""

from __future__ import annotations

import numpy as np

from nurbscli.curve.lookup import interval_index
from nurbscli.curve.nurbs import NurbsCurve, gauss_arc_lengths, row_norms

# Newton steps on the curve stop once a step is below this share of the
# segment's parameter span (the distance's error is then ~ its square).
CHORD_NEWTON_CONVERGED = 1e-6
CHORD_NEWTON_STEPS = 8

# Newton steps on the cubic whose root maximizes the offset |t(1-t)(A - t(A+B))|:
# the start is exact on a planar segment and off by the torsion's tiny share
# on a twisted one. Newton squares the error in t, and the offset's value
# errs by the square of that, so after one step of size h the value is
# within ~h^4 (relative); segments with h > HERMITE_CONVERGED (value error
# ~1e-16 at the bound) are redone from probes.
HERMITE_NEWTON_STEPS = 1
HERMITE_CONVERGED = 1e-4

# Starting points probed for the cubic offset's maximum on the few segments
# where it may have two local maxima on [0, 1] (S-shaped) or the direct
# Newton did not converge; 7 probes put Newton in the right basin (15 gave
# the same maxima on the test corpus).
HERMITE_PROBES = 7

# Gauss nodes for the arc of one servo step (split at knots, so |C'| is
# smooth on it): exact to degree 7; 1e-15 m on millimetre steps of a
# rational circle, where 3 nodes left 1e-14.
SEGMENT_GAUSS_NODES = 4


def chord_errors(
    curve: NurbsCurve, u: np.ndarray, points: np.ndarray | None = None, d1: np.ndarray | None = None
) -> np.ndarray:
    """TRUE chord error of each segment [u_{k-1}, u_k], (N,) [m]; 0 for the first row.

    The largest distance between the arc and its chord's line, maximized on
    the curve itself, not estimated from curvature.

    On a polynomial curve a segment inside one knot span IS the cubic
    Hermite of its end points and end derivatives, so its normal offset is
    n(t) = t(1-t)[(1-t)A - tB] with A, B the end derivatives' components
    normal to the chord, maximized in closed-form arithmetic
    (:func:`hermite_offset_max`). Rational curves and segments that cross a
    knot are maximized by Newton's method on the curve.
    """
    u = np.asarray(u, dtype=float)
    if points is None or d1 is None:
        points, d1 = curve.derivatives(u, 1)
    p0 = points[:-1]
    chord = points[1:] - p0
    length = row_norms(chord)
    e = chord / np.where(length > 0, length, 1.0)[:, None]
    ua, ub = u[:-1], u[1:]
    # the offset is linear in the end derivatives, so du scales it afterwards
    best = hermite_offset_max(_perp(d1[:-1], e), _perp(d1[1:], e)) * (ub - ua)
    if curve.is_rational or curve.degree > 3:
        general = np.arange(len(ua))
    else:
        # segment k lies in one span when u_{k-1}'s span (closed on the left)
        # is u_k's span (closed on the right)
        bp = curve.breakpoints
        span = interval_index(bp, u)
        on_knot = bp[np.minimum(span, len(bp)) - 1] == u
        general = np.flatnonzero(span[:-1] != span[1:] - on_knot[1:])
    if general.size:
        best[general] = _curve_newton_max(curve, ua[general], ub[general], p0[general], e[general])
    return np.concatenate([[0.0], best])


def _perp(v: np.ndarray, e: np.ndarray) -> np.ndarray:
    return v - np.einsum("ij,ij->i", v, e)[:, None] * e


def _offset_squared(t, a2, ag, g2):
    """|n(t)|^2 = t^2 (1-t)^2 (|A|^2 - 2t A.G + t^2 |G|^2), G = A + B."""
    return np.square(t * (1.0 - t)) * np.maximum(a2 - t * (2.0 * ag - t * g2), 0.0)


def critical_cubic(a2, ag, g2):
    """Coefficients (c0, c1, c2, c3) of p(t) = c0 - c1 t + c2 t^2 - c3 t^3.

    p is t(1-t)|n|^2 times the derivative of log|n|^2, halved: its roots in
    (0, 1) are the critical points of |n|, and p(0) >= 0 >= p(1).
    """
    return a2, 3.0 * ag + 2.0 * a2, 2.0 * g2 + 5.0 * ag, 3.0 * g2


def _newton_on_cubic(t, coeffs, steps: int):
    """Newton's method on p, kept inside (0, 1); returns t and the last step
    (inf where p does not fall there, as it must at a maximum of |n|)."""
    c0, c1, c2, c3 = coeffs
    step = np.zeros_like(t)
    for _ in range(steps):
        p = c0 - t * (c1 - t * (c2 - t * c3))
        dp = -c1 + t * (2.0 * c2 - t * (3.0 * c3))
        falls = dp < 0
        step = np.where(falls, p / np.where(falls, dp, -1.0), np.inf)
        t = np.clip(t - np.where(falls, step, 0.0), 1e-6, 1.0 - 1e-6)
    return t, step


def two_maxima(coeffs) -> np.ndarray:
    """Whether |n| has two local maxima on (0, 1), (K,) bool: p has three roots
    in [0, 1], i.e. both its turning points inside, the first below zero
    and the second above."""
    c0, c1, c2, c3 = coeffs
    disc = c2 * c2 - 3.0 * c1 * c3
    root = np.sqrt(np.maximum(disc, 0.0))
    # turning points: 3 c3 t^2 - 2 c2 t + c1 = 0, in the stable form
    qq = c2 + np.where(c2 >= 0, root, -root)
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = qq / (3.0 * c3)
        tb = c1 / qq
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        p_lo = c0 - lo * (c1 - lo * (c2 - lo * c3))
        p_hi = c0 - hi * (c1 - hi * (c2 - hi * c3))
        return (disc > 0) & (lo > 0) & (hi < 1) & (p_lo < 0) & (p_hi > 0)


def hermite_offset_max(a_vec: np.ndarray, b_vec: np.ndarray) -> np.ndarray:
    """max over t in [0, 1] of |n(t)|, n(t) = t(1-t)[(1-t)A - tB], (K,).

    * If A.B <= 0 (every segment that bends one way), log|n| is strictly
      concave on (0, 1): with r(t) = (1-t)A - tB, t|r'| <= |r| for t <= 1/2
      (and (1-t)|r'| <= |r| beyond), so (log|r|)'' <= |r'|^2/|r|^2 is below
      1/t^2 + 1/(1-t)^2. The one maximum is the root of the cubic p of
      :func:`critical_cubic` in (0, 1).
    * Newton's method on p starts from the extremum of n's component along
      its principal direction w (the longer of A - B and A + B), the cubic
      f(t) = t(1-t)[(1-t)a - tb] with a = A.w, b = B.w, extremal at
      t = a / (2a + b +- sqrt(a^2 + ab + b^2)): exact on a planar segment and
      off by the torsion's tiny share on a twisted one.
    * Segments where p has three roots (S-shaped, only possible when A.B > 0),
      or where Newton has not converged, are maximized from HERMITE_PROBES
      starting points instead.
    """
    a2r = np.einsum("ij,ij->i", a_vec, a_vec)
    b2r = np.einsum("ij,ij->i", b_vec, b_vec)
    abr = np.einsum("ij,ij->i", a_vec, b_vec)
    # normalize per segment: the offsets are tiny and their squares underflow
    scale2 = np.maximum(a2r, b2r)
    flat = scale2 <= 0
    inv2 = 1.0 / np.where(flat, 1.0, scale2)
    a2, ab, b2 = a2r * inv2, abr * inv2, b2r * inv2
    ag, g2 = a2 + ab, a2 + 2.0 * ab + b2  # with G = A + B
    # projections on w, up to its length, which the extremum does not depend on
    along_diff = a2 - 2.0 * ab + b2 >= g2
    pa = np.where(along_diff, a2 - ab, ag)
    pb = np.where(along_diff, ab - b2, ab + b2)
    lin = 2.0 * pa + pb
    root = np.sqrt(np.maximum(pa * (pa + pb) + pb * pb, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = pa / (lin + np.where(lin >= 0, root, -root))
    t = np.where((t > 1e-6) & (t < 1.0 - 1e-6), t, 0.5)
    coeffs = critical_cubic(a2, ag, g2)
    t, step = _newton_on_cubic(t, coeffs, HERMITE_NEWTON_STEPS)
    best = np.maximum(_offset_squared(t, a2, ag, g2), _offset_squared(0.5, a2, ag, g2))
    bends_back = np.flatnonzero(ab > 0)
    two = bends_back[two_maxima([c[bends_back] for c in coeffs])]
    hard = np.union1d(two, np.flatnonzero(~flat & (np.abs(step) > HERMITE_CONVERGED)))
    if hard.size:
        a2h, agh, g2h = a2[hard], ag[hard], g2[hard]
        probe = np.arange(1, HERMITE_PROBES + 1) / (HERMITE_PROBES + 1.0)
        f_probe = _offset_squared(probe, a2h[:, None], agh[:, None], g2h[:, None])
        th = probe[np.argmax(f_probe, axis=1)]
        th, _ = _newton_on_cubic(th, [c[hard] for c in coeffs], HERMITE_NEWTON_STEPS + 5)
        best[hard] = np.maximum(best[hard], _offset_squared(th, a2h, agh, g2h))
    return np.where(flat, 0.0, np.sqrt(best * scale2))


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
    # Newton towards the maximum: u - g'/g'', where g'' < 0
    step = np.where(g2 < 0, -g1 / np.where(g2 < 0, g2, -1.0), 0.0)
    return np.linalg.norm(n, axis=1), np.clip(uu + step, ua, ub), step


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
    # merge the knots into the sorted parameters; each segment is then the
    # sum of its own pieces (no running sum: its rounding would grow with s)
    place = np.searchsorted(u, inner, side="left")
    cuts = np.insert(u, place, inner)
    index = np.arange(len(u))
    at = index + np.searchsorted(place, index, side="right")
    pieces = gauss_arc_lengths(curve, cuts[:-1], cuts[1:], nodes=SEGMENT_GAUSS_NODES)
    return np.add.reduceat(pieces, at[:-1])
