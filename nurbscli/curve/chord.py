"""The geometry of servo steps: the TRUE chord error of each step and its arc length."""

from __future__ import annotations

import numpy as np

from nurbscli.curve.hermite_offset import hermite_offset_max
from nurbscli.curve.lookup import interval_index
from nurbscli.curve.nurbs import NurbsCurve, gauss_arc_lengths, row_norms

# Newton steps on the curve stop once a step is below this share of the
# segment's parameter span (the distance's error is then ~ its square).
CHORD_NEWTON_CONVERGED = 1e-6
CHORD_NEWTON_STEPS = 8

# Gauss nodes for the arc of one servo step (split at knots, so |C'| is
# smooth on it): exact to degree 7; 1e-15 m on millimetre steps of a
# rational circle, where 3 nodes left 1e-14.
SEGMENT_GAUSS_NODES = 4


def chord_errors(
    curve: NurbsCurve, u: np.ndarray, points: np.ndarray | None = None, d1: np.ndarray | None = None
) -> np.ndarray:
    """TRUE chord error of each segment [u_{k-1}, u_k], (N,) [m]; 0 for the first row.

    The largest distance from the arc to the chord *segment* between the two
    setpoints (a point of the arc beyond an end of the segment counts by its
    distance to that end): what the straight servo move misses of the curve,
    maximized on the curve itself, not estimated from curvature.

    On a polynomial curve a segment inside one knot span IS the cubic
    Hermite of its end points and end derivatives, so its normal offset is
    n(t) = t(1-t)[(1-t)A - tB] with A, B the end derivatives' components
    normal to the chord, maximized in closed-form arithmetic
    (:func:`hermite_offset_max`). Rational curves and segments that cross a
    knot are maximized by Newton's method on the curve. Segments whose arc
    runs past an end of the chord (only next to a cusp or a turn-back) are
    maximized on the curve against the segment (:func:`_segment_distance_max`).
    """
    u = np.asarray(u, dtype=float)
    if points is None or d1 is None:
        points, d1 = curve.derivatives(u, 1)
    p0 = points[:-1]
    chord = points[1:] - p0
    length = row_norms(chord)
    e = chord / np.where(length > 0, length, 1.0)[:, None]
    ua, ub = u[:-1], u[1:]
    d1_end = _left_derivatives(curve, u, d1)
    # the offset is linear in the end derivatives, so du scales it afterwards
    best = hermite_offset_max(_perp(d1[:-1], e), _perp(d1_end, e)) * (ub - ua)
    if curve.is_rational or curve.degree > 3:
        general = np.arange(len(ua))
        past = np.arange(len(ua))
    else:
        # segment k lies in one span when u_{k-1}'s span (closed on the left)
        # is u_k's span (closed on the right)
        bp = curve.breakpoints
        span = interval_index(bp, u)
        on_knot = bp[np.minimum(span, len(bp)) - 1] == u
        general = np.flatnonzero(span[:-1] != span[1:] - on_knot[1:])
        along0 = np.einsum("ij,ij->i", d1[:-1], e)
        along1 = np.einsum("ij,ij->i", d1_end, e)
        du = ub - ua
        inside = _hermite_leaves(0.0, along0 * du, length, along1 * du, length)
        inside[general] = False
        across = _across_leaves(curve, general, ua, ub, p0, e, length, (along0, along1))
        past = np.union1d(np.flatnonzero(inside), across)
    if general.size:
        best[general] = _curve_newton_max(curve, ua[general], ub[general], p0[general], e[general])
    if past.size:
        ends = (p0[past], points[1:][past])
        best[past] = np.maximum(best[past], _segment_distance_max(curve, ua[past], ub[past], *ends))
    return np.concatenate([[0.0], best])


def _left_derivatives(curve: NurbsCurve, u: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """C'(u_k) from the left for the segments' ends, (N-1, 3): at a knot where
    the curve is only C0 (a stop, a blend's end) the segment ending there
    follows the span on its left."""
    out = d1[1:]
    inner = curve.breakpoints[1:-1]
    if inner.size == 0:
        return out
    at = np.flatnonzero(np.isin(u[1:], inner))
    if at.size == 0:
        return out
    out = out.copy()
    out[at] = curve.derivatives(np.nextafter(u[1:][at], -np.inf), 1)[1]
    return out


def _hermite_leaves(y0, m0, y1, m1, length: np.ndarray) -> np.ndarray:
    """Whether the cubic y(t) on [0, 1] with values y0, y1 and slopes m0, m1 at
    its ends leaves [0, L], (K,) bool (the along-chord coordinate of a
    polynomial piece of the arc).

    y(t) = y0 + m0 t + b t^2 + c t^3 with b = 3(y1 - y0) - 2 m0 - m1 and
    c = 2(y0 - y1) + m0 + m1; its extremes on (0, 1) are the roots of
    y'(t) = m0 + 2b t + 3c t^2.
    """
    y0, y1 = np.broadcast_to(y0, np.shape(length)), np.broadcast_to(y1, np.shape(length))
    b = 3.0 * (y1 - y0) - 2.0 * m0 - m1
    c = 2.0 * (y0 - y1) + m0 + m1
    c0, c1, c2 = m0, 2.0 * b, 3.0 * c
    disc = c1 * c1 - 4.0 * c2 * c0
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        lin = np.where(c2 == 0, -c0 / np.where(c1 == 0, 1.0, c1), np.nan)
        t1 = np.where(c2 == 0, lin, (-c1 - root) / (2.0 * c2))
        t2 = np.where(c2 == 0, lin, (-c1 + root) / (2.0 * c2))
    tol = 1e-12 * np.maximum(length, 1e-300)

    def outside(y):
        return (y < -tol) | (y > length + tol)

    out = outside(y0) | outside(y1)
    for t in (t1, t2):
        inside = (disc >= 0) & np.isfinite(t) & (t > 0) & (t < 1)
        tt = np.where(inside, t, 0.5)
        out |= inside & outside(y0 + tt * (m0 + tt * (b + tt * c)))
    return out


def _across_leaves(curve, at, ua, ub, p0, e, length, along) -> np.ndarray:
    """The segments ``at`` (they cross a knot) whose arc may run past an end of
    the chord, (J,) indices: those over more than one knot, and those over
    one knot whose polynomial piece on either side leaves [0, L] along the
    chord (:func:`_hermite_leaves`; each piece is the cubic Hermite of its
    ends)."""
    if at.size == 0:
        return at
    bp = curve.breakpoints
    first = np.searchsorted(bp, ua[at], side="right")
    one = np.searchsorted(bp, ub[at], side="left") - first == 1
    k = at[one]
    uk = bp[first[one]]
    pk, right = curve.derivatives(uk, 1)
    left = curve.derivatives(uk, 1, side="left")[1]
    ek, L = e[k], length[k]
    yk = np.einsum("ij,ij->i", pk - p0[k], ek)
    h0, h1 = uk - ua[k], ub[k] - uk
    a0, a1 = along[0][k], along[1][k]
    leaves = _hermite_leaves(0.0, a0 * h0, yk, np.einsum("ij,ij->i", left, ek) * h0, L)
    leaves |= _hermite_leaves(yk, np.einsum("ij,ij->i", right, ek) * h1, L, a1 * h1, L)
    return np.union1d(at[~one], k[leaves])


# Probes of the arc of a segment that runs past its chord's end, and golden
# steps refining the best: the distance function is smooth there, and 40
# steps shrink the bracket by 0.618^40 ~ 4e-9 of the segment's parameter span.
SEGMENT_PROBES = 65
SEGMENT_GOLDEN_STEPS = 40


def _segment_distance_max(curve, ua, ub, p0, p1) -> np.ndarray:
    """max over the arc [ua, ub] of its distance to the segment p0-p1, (K,) [m]."""

    def dist(uu):  # uu (K, P)
        pts = curve(uu.ravel()).reshape(uu.shape + (3,))
        return _distance_to_segment(pts, p0[:, None, :], p1[:, None, :])

    t = np.linspace(0.0, 1.0, SEGMENT_PROBES)
    du = (ub - ua)[:, None]
    values = dist(ua[:, None] + du * t)
    k = np.argmax(values, axis=1)
    lo = t[np.maximum(k - 1, 0)][:, None]
    hi = t[np.minimum(k + 1, SEGMENT_PROBES - 1)][:, None]
    best = values.max(axis=1)
    g = 0.5 * (np.sqrt(5.0) - 1.0)
    for _ in range(SEGMENT_GOLDEN_STEPS):
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        f = dist(ua[:, None] + du * np.hstack([m1, m2]))
        left = f[:, 0] >= f[:, 1]
        hi = np.where(left[:, None], m2, hi)
        lo = np.where(left[:, None], lo, m1)
        best = np.maximum(best, f.max(axis=1))
    return best


def _distance_to_segment(pts, p0, p1) -> np.ndarray:
    """Distance of points (..., 3) to the segments p0-p1 (broadcast), (...)."""
    d = p1 - p0
    dd = np.einsum("...i,...i->...", d, d)
    t = np.einsum("...i,...i->...", pts - p0, d) / np.where(dd > 0, dd, 1.0)
    foot = p0 + np.clip(t, 0.0, 1.0)[..., None] * d
    r = pts - foot
    return np.sqrt(np.einsum("...i,...i->...", r, r))


def _perp(v: np.ndarray, e: np.ndarray) -> np.ndarray:
    return v - np.einsum("ij,ij->i", v, e)[:, None] * e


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


def segment_arc_lengths(
    curve: NurbsCurve, u: np.ndarray, split: bool | None = None, window: bool = False
) -> np.ndarray:
    """Arc length of each segment [u_{k-1}, u_k], (N-1,) [m].

    ``split``: whether to split the segments at the knots (None: where u is
    sorted; a run read in chunks passes what its whole u decides). With
    ``window`` (rows of a longer run) only the knots inside u's range are
    merged (the last segment would sum the pieces of those beyond it).

    Segments are split at the knots inside them: |C'(u)| is only piecewise
    smooth (a kink at a knot of reduced continuity, e.g. the double knots of
    an exact circle, costs Gauss quadrature across it ~1e-4 of the step).
    """
    u = np.asarray(u, dtype=float)
    inner = curve.breakpoints[1:-1]
    if split is None:
        split = not np.any(np.diff(u) < 0)
    if window and len(u):
        inner = inner[(inner > u[0]) & (inner < u[-1])]
    if inner.size == 0 or not split:
        arcs = gauss_arc_lengths(curve, u[:-1], u[1:], nodes=SEGMENT_GAUSS_NODES)
    else:
        # merge the knots into the sorted parameters; each segment is then the
        # sum of its own pieces (no running sum: its rounding would grow with s)
        place = np.searchsorted(u, inner, side="left")
        cuts = np.insert(u, place, inner)
        index = np.arange(len(u))
        at = index + np.searchsorted(place, index, side="right")
        pieces = gauss_arc_lengths(curve, cuts[:-1], cuts[1:], nodes=SEGMENT_GAUSS_NODES)
        arcs = np.add.reduceat(pieces, at[:-1])
    return _refine_near_cusps(curve, u, arcs)


# |C'| may vary by this factor across a servo step before its arc is
# integrated on sub-steps: next to a cusp it falls by orders of magnitude
# within one step, where 4 Gauss nodes are no longer exact.
SPEED_RATIO_REFINE = 1.5
REFINE_SUBSTEPS = 64


def _refine_near_cusps(curve: NurbsCurve, u: np.ndarray, arcs: np.ndarray) -> np.ndarray:
    """The arcs of the few steps over which |C'| changes by more than SPEED_RATIO_REFINE,
    integrated on REFINE_SUBSTEPS sub-steps (split at knots: each is smooth on them)."""
    speed = row_norms(curve.derivatives(u, 1)[1])
    lo, hi = np.minimum(speed[:-1], speed[1:]), np.maximum(speed[:-1], speed[1:])
    bad = np.flatnonzero((hi > SPEED_RATIO_REFINE * lo) & (np.diff(u) > 0))
    if bad.size == 0:
        return arcs
    frac = np.linspace(0.0, 1.0, REFINE_SUBSTEPS + 1)
    sub = u[bad, None] + (u[bad + 1] - u[bad])[:, None] * frac
    out = arcs.copy()
    out[bad] = segment_arc_lengths_exact(curve, sub)
    return out


def segment_arc_lengths_exact(curve: NurbsCurve, sub: np.ndarray) -> np.ndarray:
    """Arcs over rows of sorted parameters (K, P+1), each row's pieces split at knots."""
    inner = curve.breakpoints[1:-1]
    a, b = sub[:, :-1].ravel(), sub[:, 1:].ravel()
    pieces = gauss_arc_lengths(curve, a, b, nodes=SEGMENT_GAUSS_NODES)
    if inner.size:
        # a sub-step that straddles a knot is integrated on its two sides
        k = np.searchsorted(inner, a, side="right")
        knot = inner[np.minimum(k, len(inner) - 1)]
        across = (k < len(inner)) & (knot > a) & (knot < b)
        if across.any():
            pieces[across] = gauss_arc_lengths(
                curve, a[across], knot[across], nodes=SEGMENT_GAUSS_NODES
            ) + gauss_arc_lengths(curve, knot[across], b[across], nodes=SEGMENT_GAUSS_NODES)
    return pieces.reshape(sub.shape[0], -1).sum(axis=1)
