"""Least-squares approximation to a tolerance (``--fit-tol``), piece by piece.

The NURBS Book sec. 9.4.1: for n+1 control points on the data parameters
u_0..u_m (chord length), the knots by the averaging technique (eqs.
9.68-9.69)

    d = (m + 1) / (n - p + 1),  i = int(j d),  alpha = j d - i,
    u_{p+j} = (1 - alpha) u_{i-1} + alpha u_i,   j = 1..n-p,

the end points interpolated (P_0 = Q_0, P_n = Q_m) and the other control
points the least-squares solution of the normal equations (N^T N) P = R.
N^T N is banded (bandwidth p = 3), assembled from the four basis values of
each point and solved by Cholesky (``scipy.linalg.solveh_banded``): O(m) per
trial, never an m x n matrix. Pieces that meet a blend also fix the two
control points after (before) the end, which makes C' along the segment
and C'' = 0 there (the G2 joint); the program's tangent ends fix one.

The number of control points is searched by doubling, then bisection,
for the fewest that keep |Q_k - C(u_k)| <= fit_tol at every point; a piece
that cannot meet the tolerance with as many control points as points is
interpolated instead (which meets it exactly).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np
from scipy.linalg import LinAlgError, solveh_banded

from nurbscli.curve.banded_fit import cubic_curve, interpolate_layout, joint_index
from nurbscli.curve.bspline_basis import DEGREE, cubic_basis
from nurbscli.curve.corner_blend import BLEND_KNOTS
from nurbscli.curve.fit_layout import (
    BLEND_PIECE,
    FIT,
    G2_END,
    LINE,
    NATURAL_END,
    TANGENT_END,
    Layout,
)
from nurbscli.curve.nurbs import NurbsCurve

_FIXED = {NATURAL_END: 1, TANGENT_END: 2, G2_END: 3}  # control points an end condition fixes


def approximation_knots(u: np.ndarray, n_ctrl: int) -> np.ndarray:
    """Clamped knots for ``n_ctrl`` control points on parameters ``u`` (m+1,)
    by NURBS Book eqs. (9.68)-(9.69), (n_ctrl + 4,)."""
    m = len(u) - 1
    n = n_ctrl - 1
    d = (m + 1) / (n - DEGREE + 1)
    j = np.arange(1, n - DEGREE + 1)
    i = (j * d).astype(int)
    alpha = j * d - i
    inner = (1.0 - alpha) * u[i - 1] + alpha * u[i]
    return np.concatenate([np.full(4, u[0]), inner, np.full(4, u[-1])])


def fixed_control_points(q, knots, n_ctrl, start, end, start_vec, end_vec):
    """The control points the end conditions fix: (values (n_ctrl, 3), n_start, n_end).

    C' = 3 (P1 - P0) / h1 and C'' = 0 give P1 = P0 + C' h1 / 3 and
    P2 = P1 + (P1 - P0) h2 / h1 (the end-derivative formulas of
    :func:`~nurbscli.curve.bspline_basis.derivative_rows`), mirrored at the end.
    """
    fixed = np.zeros((n_ctrl, 3))
    fixed[0], fixed[-1] = q[0], q[-1]
    h1, h2 = knots[4] - knots[3], knots[5] - knots[3]
    g1, g2 = knots[-4] - knots[-5], knots[-4] - knots[-6]
    if start in (TANGENT_END, G2_END):
        fixed[1] = q[0] + start_vec * h1 / 3.0
    if start == G2_END:
        fixed[2] = fixed[1] + (fixed[1] - fixed[0]) * (h2 / h1)
    if end in (TANGENT_END, G2_END):
        fixed[-2] = q[-1] - end_vec * g1 / 3.0
    if end == G2_END:
        fixed[-3] = fixed[-2] - (fixed[-1] - fixed[-2]) * (g2 / g1)
    return fixed, _FIXED[start], _FIXED[end]


@dataclass(frozen=True, kw_only=True, eq=False)
class PieceFit:
    """One piece's least-squares fit: knots (n+4,), control points (n, 3) [m],
    and the largest |Q_k - C(u_k)| [m]."""

    knots: np.ndarray
    control_points: np.ndarray
    deviation: float


def _normal_equations(first, cols, resid, lo, hi):
    """Banded N^T N (upper form, 4 rows) and N^T R over the free columns [lo, hi).

    ``cols`` (4, M) holds the basis values by basis function. The rows' first
    columns are non-decreasing (sorted parameters), so each run of rows on the
    same four columns is summed at once (``reduceat``) and only the per-run
    sums are scattered into the band.
    """
    runs = np.flatnonzero(np.diff(first, prepend=first[0] - 1))
    col0 = first[runs]
    pairs = [(a, b) for a in range(DEGREE + 1) for b in range(a, DEGREE + 1)]
    prod = np.empty((len(pairs), len(first)))
    for k, (a, b) in enumerate(pairs):
        np.multiply(cols[a], cols[b], out=prod[k])
    gram = np.add.reduceat(prod, runs, axis=1)  # (10, R)
    rt = np.ascontiguousarray(resid.T)
    proj = np.add.reduceat((cols[:, None, :] * rt[None]).reshape(-1, len(first)), runs, axis=1)
    proj = proj.reshape(DEGREE + 1, 3, -1)  # (4, 3, R)
    nf = hi - lo
    band = np.zeros((DEGREE + 1, nf))
    rhs = np.zeros((nf, 3))
    for a in range(DEGREE + 1):
        col = col0 + a
        ok = (col >= lo) & (col < hi)
        np.add.at(rhs, col[ok] - lo, proj[a][:, ok].T)
    for k, (a, b) in enumerate(pairs):
        col, other = col0 + a, col0 + b
        ok = (col >= lo) & (other < hi)
        np.add.at(band[DEGREE - (b - a)], other[ok] - lo, gram[k, ok])
    return band, rhs


def _evaluate_rows(first, cols, ctrl):
    """sum_a cols[a] ctrl[first + a], (M, 3), coordinate by coordinate."""
    out = np.empty((len(first), 3))
    for k in range(3):
        c = np.ascontiguousarray(ctrl[:, k])
        acc = cols[0] * np.take(c, first)
        for a in range(1, DEGREE + 1):
            acc += cols[a] * np.take(c, first + a)
        out[:, k] = acc
    return out


def least_squares_piece(
    q, u, n_ctrl, start=NATURAL_END, end=NATURAL_END, start_vec=None, end_vec=None
) -> PieceFit | None:
    """Least-squares cubic with ``n_ctrl`` control points (NURBS Book sec. 9.4.1).

    Parameters
    ----------
    q : (m+1, 3) array [m]
        The piece's points; the first and last are interpolated.
    u : (m+1,) array
        Their parameters (the piece's sub-interval of [0, 1]).
    n_ctrl : int
        Control points, at least 4 and at least those the ends fix.
    start, end : NATURAL_END, TANGENT_END or G2_END
        NATURAL_END fixes only the end point (free end, as sec. 9.4.1); TANGENT_END
        also P1 from C'; G2_END also P2 from C'' = 0.
    start_vec, end_vec : (3,) arrays [m per unit u]
        C' at TANGENT_END / G2_END ends.

    Returns
    -------
    PieceFit or None
        None when the normal equations are singular (no Cholesky factor).
    """
    knots = approximation_knots(u, n_ctrl)
    fixed, n_start, n_end = fixed_control_points(q, knots, n_ctrl, start, end, start_vec, end_vec)
    first, values = cubic_basis(knots, u)
    cols = values.T  # (4, m+1), contiguous
    lo, hi = n_start, n_ctrl - n_end
    ctrl = fixed
    if hi > lo:
        inner = slice(1, len(u) - 1)  # the interpolated ends carry no residual
        resid = q[inner].copy()
        touch = np.flatnonzero((first[inner] < n_start) | (first[inner] + DEGREE >= n_ctrl - n_end))
        resid[touch] -= _evaluate_rows(first[inner][touch], cols[:, inner][:, touch], fixed)
        band, rhs = _normal_equations(first[inner], cols[:, inner], resid, lo, hi)
        try:
            ctrl = fixed.copy()
            ctrl[lo:hi] = solveh_banded(band, rhs, check_finite=False)
        except LinAlgError:
            return None
    off = q - _evaluate_rows(first, cols, ctrl)
    dev = float(np.sqrt(np.max(np.einsum("ij,ij->i", off, off))))
    return PieceFit(knots=knots, control_points=ctrl, deviation=dev)


def search_piece(
    q,
    u,
    fit_tol,
    start=NATURAL_END,
    end=NATURAL_END,
    start_vec=None,
    end_vec=None,
    after_trial=None,
    first_count=None,
):
    """The fewest control points the doubling/bisection search finds within ``fit_tol``.

    The search doubles the count from ``first_count`` (default: the least the
    ends allow) until the tolerance is met (or halves it while it is met),
    then bisects between the last count that failed and the first that
    passed. ``after_trial()``, when given, is called after each solve.

    Returns
    -------
    fit : PieceFit or None
        None when even as many control points as points miss the tolerance.
    trials : int
        Least-squares solves made.
    """
    n_min = max(DEGREE + 1, _FIXED[start] + _FIXED[end])
    n_max = len(q)
    trials = 0

    def trial(n):
        nonlocal trials
        trials += 1
        fit = least_squares_piece(q, u, n, start, end, start_vec, end_vec)
        if after_trial is not None:
            after_trial()
        return fit if fit is not None and fit.deviation <= fit_tol else None

    if n_min > n_max:
        return None, trials
    n = int(np.clip(first_count or n_min, n_min, n_max))
    best = trial(n)
    lo = n_min - 1  # the largest count known to fail (or below the least)
    while best is not None and n > n_min:  # a first count that passes: halve it
        lower = max(n // 2, n_min)
        fit = trial(lower)
        if fit is None:
            lo = lower
            break
        n, best = lower, fit
    while best is None and n < n_max:
        lo, n = n, min(2 * n, n_max)
        best = trial(n)
    if best is None:
        return None, trials
    hi = n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        fit = trial(mid)
        if fit is None:
            lo = mid
        else:
            hi, best = mid, fit
    return best, trials


FIRST_COUNT_SHARE = 1 / 16
"""A piece's search starts at this share of its Douglas-Peucker vertices: a polyline
within a tolerance needs a vertex every sqrt(8 tol / kappa), a cubic a knot far more
seldom (its error goes as h^4), so the answer is above this in practice only for
short pieces, where doubling from here costs a trial or two."""


def first_counts(layout: Layout, vertices) -> np.ndarray:
    """The count each piece's search starts from, (P,) int (0: the least)."""
    if vertices is None:
        return np.zeros(len(layout.first), dtype=int)
    lo = np.searchsorted(vertices, layout.owner[layout.first], side="left")
    hi = np.searchsorted(vertices, layout.owner[layout.last], side="right")
    return ((hi - lo) * FIRST_COUNT_SHARE).astype(int)


def _fixed_piece(layout, p: int, blend_no: int):
    """Interior knots and control points of a LINE or BLEND piece."""
    f, l_ = layout.first[p], layout.last[p]
    a, b = layout.points[f], layout.points[l_]
    if layout.kind[p] == LINE:
        return np.empty(0), np.stack([a, a + (b - a) / 3.0, a + (b - a) * (2.0 / 3.0), b])
    uf, width = layout.u[f], layout.u[l_] - layout.u[f]
    cps = layout.blends.control_points[blend_no].copy()
    cps[0], cps[-1] = a, b
    return uf + width * np.array(BLEND_KNOTS[4:6]), cps


def _from_curve(curve, u_first: float, u_last: float):
    """Interior knots and control points of the piece [u_first, u_last] of ``curve``."""
    j0, j1 = joint_index(curve.knots, np.array([u_first, u_last]))
    return curve.knots[j0 + 4 : j1 + 1], curve.control_points[j0 : j1 + 1]


def approximate_layout(
    layout: Layout, fit_tol: float, progress=None, vertices=None
) -> tuple[NurbsCurve, int, np.ndarray]:
    """The approximating cubic of a whole program: each FIT piece by
    :func:`search_piece`, LINE and BLEND pieces as in the interpolating fit,
    joined at knots of multiplicity 3.

    ``progress(done, total)``, when given, is called after every least-squares
    trial with the points of the pieces searched so far and of all FIT pieces.
    ``vertices``, the Douglas-Peucker polyline's vertices (kept-waypoint
    indices) at ``fit_tol``, start each piece's search near its answer: a
    cubic within the tolerance needs far fewer control points than the
    polyline has vertices (FIRST_COUNT_SHARE of them to start with).

    Returns
    -------
    curve : NurbsCurve
    trials : int
        Least-squares solves over all pieces.
    interpolated : (P,) bool array
        Pieces that fell back to interpolation.
    """
    u, pts = layout.u, layout.points
    knots, cps = [u[:1]], []
    trials, fallback = 0, None
    interpolated = np.zeros(len(layout.first), dtype=bool)
    blend_no = np.cumsum(layout.kind == BLEND_PIECE) - 1
    sizes = np.where(layout.kind == FIT, layout.last - layout.first, 0)
    total, done = int(sizes.sum()), 0
    firsts = first_counts(layout, vertices)
    for p in range(len(layout.first)):
        f, l_ = layout.first[p], layout.last[p]
        if layout.kind[p] != FIT:
            inner, ctrl = _fixed_piece(layout, p, blend_no[p])
        else:
            fit, count = search_piece(
                pts[f : l_ + 1],
                u[f : l_ + 1],
                fit_tol,
                layout.start[p],
                layout.end[p],
                layout.start_vec[p],
                layout.end_vec[p],
                after_trial=None if progress is None else partial(progress, done, total),
                first_count=firsts[p],
            )
            done += int(sizes[p])
            trials += count
            if fit is None:
                fallback = fallback if fallback is not None else interpolate_layout(layout)
                inner, ctrl = _from_curve(fallback, u[f], u[l_])
                interpolated[p] = True
            else:
                inner, ctrl = fit.knots[4:-4], fit.control_points
        knots += [np.full(3, u[f]), inner]
        cps.append(ctrl if p == 0 else ctrl[1:])
    knots.append(np.full(4, u[-1]))
    curve = cubic_curve(np.concatenate(knots), np.concatenate(cps))
    return curve, trials, interpolated
