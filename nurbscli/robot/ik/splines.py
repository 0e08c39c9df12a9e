"""Splines on the grid: C2 cubic (clamped with 4-point end slopes) and cubic Hermite.

The ``_cm`` variants take and return component-major arrays (k, M), one
contiguous row per component, as the IK keeps them.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solveh_banded

from nurbscli.curve.hermite import horner5, quintic_coefficients


def _end_slope(s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Derivative at s[0] of the polynomial through the first <= 4 points."""
    k = min(4, s.size)
    ss = s[:k]
    w = np.empty(k)
    for i in range(k):
        if i == 0:
            w[i] = sum(1.0 / (ss[0] - ss[j]) for j in range(1, k))
        else:
            num = np.prod([ss[0] - ss[j] for j in range(k) if j not in (0, i)])
            den = np.prod([ss[i] - ss[j] for j in range(k) if j != i])
            w[i] = num / den
    return np.tensordot(w, y[:k], axes=(0, 0))


def spline_slopes(s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Node slopes of the C2 cubic spline through (s, y).

    Parameters
    ----------
    s : (M,) strictly increasing
    y : (M, k) values

    Returns
    -------
    (M, k) dy/ds at the nodes; end slopes from the cubic through the first
    (last) four nodes, so the spline is O(h^4) accurate up to the ends.
    """
    return slopes_cm(s, np.ascontiguousarray(np.asarray(y, dtype=float).T)).T


def slopes_cm(s: np.ndarray, yc: np.ndarray) -> np.ndarray:
    """:func:`spline_slopes` for component-major values yc (k, M) -> (k, M).

    The interior rows of the spline's tridiagonal system, divided by
    h_{i-1} h_i, form a symmetric positive definite system in the interior
    slopes (the end slopes known): ``w_{i-1} m_{i-1} + 2 (w_{i-1} + w_i) m_i
    + w_i m_{i+1} = 3 (w_{i-1}^2 dy_{i-1} + w_i^2 dy_i)`` with w = 1 / h,
    solved by LAPACK's ptsv (no pivoting needed).
    """
    k, m_pts = yc.shape
    if m_pts == 1:
        return np.zeros_like(yc)
    if m_pts == 2:
        return np.repeat((yc[:, 1] - yc[:, 0])[:, None] / (s[1] - s[0]), 2, axis=1)
    w = 1.0 / np.diff(s)
    out = np.empty((k, m_pts))
    m0 = out[:, 0] = _end_slope(s, yc[:, :4].T)
    m1 = out[:, -1] = _end_slope(-s[::-1], yc[:, ::-1][:, :4].T) * -1.0
    ab = np.zeros((2, m_pts - 2))  # lower form: diagonal, sub-diagonal
    ab[0] = 2.0 * (w[:-1] + w[1:])
    ab[1, :-1] = w[1:-1]
    w2 = w * w
    rhs = np.empty((k, m_pts - 2))  # rhs.T is the Fortran-ordered (M - 2, k) LAPACK wants
    for r in range(k):
        dy = np.diff(yc[r])
        dy *= w2
        row = rhs[r]
        np.add(dy[:-1], dy[1:], out=row)
        row *= 3.0
    rhs[:, 0] -= w[0] * m0
    rhs[:, -1] -= w[-1] * m1
    if m_pts == 3:  # one interior slope (ptsv wants a sub-diagonal)
        out[:, 1] = rhs[:, 0] / ab[0, 0]
        return out
    x = solveh_banded(
        ab, rhs.T, overwrite_ab=True, overwrite_b=True, lower=True, check_finite=False
    )
    out[:, 1:-1] = x.T
    return out


def spline_second(s: np.ndarray, y: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Node second derivatives of the cubic Hermite spline (s, y, slopes m), (M, k)."""
    if s.size < 2:
        return np.zeros_like(y)
    h = np.diff(s)[:, None]
    delta = np.diff(y, axis=0) / h
    out = np.empty_like(y)
    out[:-1] = (6.0 * delta - 4.0 * m[:-1] - 2.0 * m[1:]) / h
    out[-1] = (-6.0 * delta[-1] + 2.0 * m[-2] + 4.0 * m[-1]) / h[-1]
    return out


def hermite(s: np.ndarray, y: np.ndarray, m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Evaluate the cubic Hermite spline (s, y, slopes m) at t (N,) -> (N, k)."""
    i = np.clip(np.searchsorted(s, t, side="right") - 1, 0, max(s.size - 2, 0))
    if s.size == 1:
        return np.repeat(y[:1], t.size, axis=0)
    h = (s[i + 1] - s[i])[:, None]
    u = ((t - s[i])[:, None]) / h
    u2 = u * u
    u3 = u2 * u
    h00 = 2 * u3 - 3 * u2 + 1
    h10 = u3 - 2 * u2 + u
    h01 = -2 * u3 + 3 * u2
    h11 = u3 - u2
    return h00 * y[i] + h10 * h * m[i] + h01 * y[i + 1] + h11 * h * m[i + 1]


def hermite_cm(
    s: np.ndarray,
    yc: np.ndarray,
    mc: np.ndarray,
    t: np.ndarray,
    cc: np.ndarray | None = None,
    i: np.ndarray | None = None,
) -> np.ndarray:
    """:func:`hermite` for component-major yc, mc (k, M) -> (k, N).

    With ``cc`` (k, M), the second derivatives at the nodes, the quintic
    Hermite spline instead (error h^6 |y^(6)| / 46080 for exact data).
    ``i`` (N,) is the interval of each t when known (s[i] <= t <= s[i + 1]).
    """
    k = yc.shape[0]
    if s.size == 1:
        return np.repeat(yc[:, :1], t.size, axis=1)
    if i is None:
        i = np.searchsorted(s, t, side="right") - 1
        np.clip(i, 0, s.size - 2, out=i)
    i1 = i + 1
    s0 = s.take(i)
    h = s.take(i1) - s0
    u = (t - s0) / h
    out = np.empty((k, t.size))
    if cc is None:
        u2 = u * u
        u3 = u2 * u
        h00 = 2 * u3 - 3 * u2 + 1
        h10 = (u3 - 2 * u2 + u) * h
        h01 = -2 * u3 + 3 * u2
        h11 = (u3 - u2) * h
        for r in range(k):
            o = out[r]
            np.multiply(h00, yc[r].take(i), out=o)
            o += h10 * mc[r].take(i)
            o += h01 * yc[r].take(i1)
            o += h11 * mc[r].take(i1)
        return out
    return _quintic_rows(s, yc, mc, cc, i, u, out)


def _quintic_rows(s, yc, mc, cc, i, u, out) -> np.ndarray:
    """The quintic Hermite pieces of intervals i at their variables u (N,)
    into out (k, N), in power form (:mod:`nurbscli.curve.hermite`): the
    pieces' coefficients are formed once per interval touched when the
    intervals are a compact range (sorted setpoints), else once per point."""
    lo, hi = int(i.min()), int(i.max()) + 1
    if hi - lo <= 2 * i.size:
        j = i - lo  # intervals lo..hi-1, contiguous node slices
        h = s[lo + 1 : hi + 1] - s[lo:hi]
        for r in range(yc.shape[0]):
            coef = quintic_coefficients(
                yc[r, lo:hi], yc[r, lo + 1 : hi + 1], mc[r, lo:hi], mc[r, lo + 1 : hi + 1],
                cc[r, lo:hi], cc[r, lo + 1 : hi + 1], h,
            )  # fmt: skip
            out[r] = horner5(tuple(c.take(j) for c in coef), u)
        return out
    i1 = i + 1
    h = s.take(i1) - s.take(i)
    for r in range(yc.shape[0]):
        coef = quintic_coefficients(
            yc[r].take(i), yc[r].take(i1), mc[r].take(i), mc[r].take(i1),
            cc[r].take(i), cc[r].take(i1), h,
        )  # fmt: skip
        out[r] = horner5(coef, u)
    return out


def quintic_intervals(s, yc, mc, cc, k0: int, t: np.ndarray) -> np.ndarray:
    """The quintic Hermite spline (nodes s, component-major yc, mc, cc (k, M))
    at points t (c, nk) where column j lies in interval k0 + j: (k, c, nk).

    Same values as :func:`hermite_cm` with ``cc``, without gathers: each
    interval's node data is one contiguous slice broadcast over its points.
    """
    nk = t.shape[1]
    sl0, sl1 = slice(k0, k0 + nk), slice(k0 + 1, k0 + nk + 1)
    s0 = s[sl0]
    h = s[sl1] - s0
    u = (t - s0) / h
    out = np.empty((yc.shape[0],) + t.shape)
    for r in range(yc.shape[0]):
        coef = quintic_coefficients(
            yc[r, sl0], yc[r, sl1], mc[r, sl0], mc[r, sl1], cc[r, sl0], cc[r, sl1], h
        )
        out[r] = horner5(coef, u)
    return out
