"""How far the curve leaves the taught polyline (spec section 2 ``polyline_deviation``
and section 9's straying spans).

For each waypoint span [u_i, u_{i+1}] with segment P_i P_{i+1}: the largest
distance of C([u_i, u_{i+1}]) from the *segment* (beyond an end, the distance
to that end), maximized on the curve itself. Each span is split at the
knots inside it into polynomial pieces; on each piece the squared distance
to the segment is a scalar sextic in the local parameter (plus, beyond an
end, the square of a cubic; :func:`_local_polynomials`), sampled at
DEVIATION_SAMPLES points by one matrix product and its best sample polished
by Newton's method (D is C1 where the foot of the perpendicular crosses a
segment end, so Newton needs no special case there), all pieces at once in
chunks.
"""

from __future__ import annotations

import numpy as np

from nurbscli.curve.nurbs import NurbsCurve

DEVIATION_SAMPLES = 12
"""Starting samples per cubic piece for the deviation maximization: the squared
distance of a cubic from a line is a sextic, at most three maxima on a piece,
well separated at 12 samples; Newton's method then polishes the best one."""

DEVIATION_NEWTON_STEPS = 12
"""Newton steps on each deviation maximum: quadratic convergence from the best
sample reaches round-off in 4 or 5; the rest cover slow starts."""

DEVIATION_CONVERGED = 1e-13
"""A deviation maximum is polished until its Newton step in the piece's local
parameter t in [0, 1] is below this: the distance's error is then ~1e-26 of
the piece's scale, far below the 1e-9 relative asked for."""

DEVIATION_CHUNK = 200_000
"""Cubic pieces maximized at once: bounds the work arrays (chunk x 16 floats
for the Gram products, chunk x samples) to ~30 MB."""


def taylor_coefficients(curve: NurbsCurve) -> np.ndarray:
    """Taylor coefficients of each polynomial piece at its left end, (4, K, 3):
    C(u) = sum_k c[k, j] (u - b_j)^k on [b_j, b_{j+1}] (a polynomial curve of
    degree <= 3: unit weights)."""
    if curve.is_rational or curve.degree > 3:
        raise ValueError("the deviation is computed for polynomial curves of degree <= 3")
    c = curve.pieces.c  # highest power first
    out = np.zeros((4, c.shape[1], 3))
    out[: curve.degree + 1] = c[::-1]
    return out


def piece_index(curve: NurbsCurve, u) -> np.ndarray:
    """Polynomial piece of each parameter, (N,) int (the right one at a breakpoint)."""
    bp = curve.breakpoints
    j = np.searchsorted(bp, np.asarray(u, dtype=float), side="right") - 1
    return np.clip(j, 0, len(bp) - 2)


def split_spans(curve: NurbsCurve, u0: np.ndarray, u1: np.ndarray):
    """Cut spans [u0_k, u1_k] at the breakpoints inside them.

    Returns
    -------
    span : (M,) int array
        The span each sub-interval belongs to.
    s0, s1 : (M,) arrays
        Sub-interval ends, each within one polynomial piece.
    starts : (K,) int array
        Index of each span's first sub-interval.
    """
    bp = curve.breakpoints
    lo = np.searchsorted(bp, u0, side="right")
    hi = np.searchsorted(bp, u1, side="left")
    count = np.maximum(hi - lo, 0) + 1
    span = np.repeat(np.arange(len(u0)), count)
    pos = np.arange(len(span)) - np.repeat(np.cumsum(count) - count, count)
    inner_idx = lo[span] + pos  # breakpoint index ending sub-interval `pos` (before the last)
    is_last = pos == count[span] - 1
    s1 = np.where(is_last, u1[span], bp[np.minimum(inner_idx, len(bp) - 1)])
    s0 = np.where(pos == 0, u0[span], bp[np.minimum(inner_idx - 1, len(bp) - 1)])
    return span, s0, s1, np.cumsum(count) - count


def _local_polynomials(curve, taylor, s0, s1, a, b):
    """Scalar polynomials in t in [0, 1] (s = s0 + t (s1 - s0)) of each sub-interval.

    With d(t) = C(s) - a = sum d_k t^k and e the segment's unit direction,
    p(t) = d(t) . e (a cubic: the foot's position along the segment) and
    F(t) = |d(t) - p(t) e|^2 (a sextic: the squared distance to the line,
    from the perpendicular coefficients, free of cancellation), so that the
    squared distance to the segment is

        D(t) = F(t) + max(0, -p)^2 + max(0, p - L)^2,   L = |b - a|.

    Returns
    -------
    F : (M, 7) array, p : (M, 4) array, L : (M,) array
        Coefficients in increasing powers of t.
    """
    piece = piece_index(curve, 0.5 * (s0 + s1))
    c0, c1, c2, c3 = (taylor[k][piece] for k in range(4))
    x0 = (s0 - curve.breakpoints[piece])[:, None]
    h = (s1 - s0)[:, None]
    d = np.stack(
        [
            c0 + x0 * (c1 + x0 * (c2 + x0 * c3)) - a,
            h * (c1 + x0 * (2.0 * c2 + 3.0 * x0 * c3)),
            h * h * (c2 + 3.0 * x0 * c3),
            h * h * h * c3,
        ],
        axis=1,
    )  # (M, 4, 3)
    length = np.linalg.norm(b - a, axis=1)
    e = (b - a) / np.where(length > 0, length, 1.0)[:, None]
    p = np.einsum("mkj,mj->mk", d, e)
    n = d - p[:, :, None] * e[:, None, :]
    g = np.einsum("mjk,mlk->mjl", n, n)
    F = np.stack(
        [
            g[:, 0, 0],
            2 * g[:, 0, 1],
            2 * g[:, 0, 2] + g[:, 1, 1],
            2 * (g[:, 0, 3] + g[:, 1, 2]),
            2 * g[:, 1, 3] + g[:, 2, 2],
            2 * g[:, 2, 3],
            g[:, 3, 3],
        ],
        axis=1,
    )
    return F, p, length


def _horner(coef, t):
    """Value, first and second derivative of sum coef[:, k] t^k at t (M,)."""
    v = np.zeros_like(t)
    d1 = np.zeros_like(t)
    d2 = np.zeros_like(t)
    for k in range(coef.shape[1] - 1, -1, -1):
        d2 = d2 * t + 2.0 * d1
        d1 = d1 * t + v
        v = v * t + coef[:, k]
    return v, d1, d2


def _chunk_max(curve, taylor, s0, s1, a, b) -> np.ndarray:
    """Largest distance from segment [a, b] of C on each [s0, s1] (one piece each)."""
    F, p, length = _local_polynomials(curve, taylor, s0, s1, a, b)
    t = np.linspace(0.0, 1.0, DEVIATION_SAMPLES)
    powers = t[None, :] ** np.arange(7)[:, None]  # (7, S)
    fs, ps = F @ powers, p @ powers[:4]
    over = np.maximum(ps - length[:, None], 0.0)
    under = np.maximum(-ps, 0.0)
    samples = fs + under * under + over * over
    pick = np.argmax(samples, axis=1)
    best = samples[np.arange(len(pick)), pick]
    tt = t[pick]
    idx, Fa, pa, La, ta = np.arange(len(tt)), F, p, length, tt
    for _ in range(DEVIATION_NEWTON_STEPS):
        val, step = _newton_step(Fa, pa, La, ta)
        best[idx] = np.maximum(best[idx], val)
        ta = np.clip(ta + step, 0.0, 1.0)
        tt[idx] = ta
        go = np.abs(step) > DEVIATION_CONVERGED  # carry on with the unconverged only
        if not go.any():
            break
        idx, Fa, pa, La, ta = idx[go], Fa[go], pa[go], La[go], ta[go]
    val, _ = _newton_step(F, p, length, tt)
    return np.sqrt(np.maximum(np.maximum(best, val), 0.0))


def _newton_step(F, p, length, t):
    """D(t) and the Newton step towards its maximum (0 where D'' >= 0)."""
    f, f1, f2 = _horner(F, t)
    q, q1, q2 = _horner(p, t)
    r = np.where(q < 0, q, np.where(q > length, q - length, 0.0))  # beyond an end: to that end
    g1 = f1 + 2.0 * r * q1
    g2 = f2 + 2.0 * np.where(r != 0, q1 * q1 + r * q2, 0.0)
    step = np.where(g2 < 0, -g1 / np.where(g2 < 0, g2, -1.0), 0.0)
    return f + r * r, step


def span_deviations(curve, u0, u1, a, b, skip=None) -> tuple[np.ndarray, np.ndarray]:
    """Largest distance of C on [u0_k, u1_k] from segment [a_k, b_k], (K,) [m].

    Parameters
    ----------
    curve : NurbsCurve
        Polynomial, degree <= 3.
    u0, u1 : (K,) arrays
        Span parameters, u0 <= u1.
    a, b : (K, 3) arrays [m]
        The spans' segments.
    skip : (B, 2) array, optional
        Parameter intervals (blends) left out of the second result.

    Returns
    -------
    all, outside : (K,) arrays [m]
        Over the whole span, and over its parts outside ``skip``.
    """
    span, s0, s1, starts = split_spans(curve, np.asarray(u0, float), np.asarray(u1, float))
    dev = np.empty(len(span))
    taylor = taylor_coefficients(curve)
    for lo in range(0, len(span), DEVIATION_CHUNK):
        sl = slice(lo, lo + DEVIATION_CHUNK)
        dev[sl] = _chunk_max(curve, taylor, s0[sl], s1[sl], a[span[sl]], b[span[sl]])
    out = np.maximum.reduceat(dev, starts)
    if skip is None or len(skip) == 0:
        return out, out
    mid = 0.5 * (s0 + s1)
    k = np.searchsorted(skip[:, 0], mid, side="right") - 1
    inside = (k >= 0) & (mid < skip[np.maximum(k, 0), 1])
    return out, np.maximum.reduceat(np.where(inside, 0.0, dev), starts)
