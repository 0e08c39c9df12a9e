"""Cubic B-spline basis functions and their derivatives, vectorized over parameters.

De Boor's recursion (the form of scipy's ``_deBoor_D``, which
``BSpline.design_matrix`` and ``BSpline.__call__`` run per parameter), on
whole arrays of parameters at once: every parameter's four non-zero basis
values, or their derivatives, in a few dozen array operations and without
any matrix. The operations are scipy's, in scipy's order, so the values are
bitwise the same as its design matrix and its basis derivatives: the banded
fit built on them reproduces a dense solve of the same rows to the last bit.
"""

from __future__ import annotations

import numpy as np

DEGREE = 3
"""Cubic curves throughout: the lowest degree that is C2 across simple knots."""


def find_spans(knots: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Knot span index of each parameter, (N,) int (The NURBS Book, A2.1).

    Parameters
    ----------
    knots : (K,) array
        Clamped, non-decreasing knot vector of a cubic.
    u : (N,) array
        Parameters in [knots[3], knots[-4]].

    Returns
    -------
    (N,) int array
        i with knots[i] <= u < knots[i+1]; the last non-empty span for the
        domain's right end.
    """
    n_ctrl = len(knots) - DEGREE - 1
    span = np.searchsorted(knots, u, side="right") - 1
    return np.clip(span, DEGREE, n_ctrl - 1)


def basis_values(knots: np.ndarray, u, span: np.ndarray | None = None, nu: int = 0) -> np.ndarray:
    """The ``nu``-th derivatives of the four cubic basis functions non-zero on each span.

    Parameters
    ----------
    knots : (K,) array
        Knot vector.
    u : (N,) array
        Parameters.
    span : (N,) int array, optional
        Each parameter's span (:func:`find_spans` when None). A span ending at
        u gives the left-sided derivatives there.
    nu : int, 0..3
        Derivative order.

    Returns
    -------
    (N, 4) array
        d^nu N_{span-3+j}/du^nu (u) for j = 0..3; a transposed view of a
        C-contiguous (4, N) array (``.T`` is contiguous).
    """
    u = np.asarray(u, dtype=float)
    if span is None:
        span = find_spans(knots, u)
    h = np.zeros((DEGREE + 1, len(u)))
    h[0] = 1.0
    for j in range(1, DEGREE + 1):
        old = h[:j].copy()
        h[0] = 0.0
        derivative = j > DEGREE - nu
        for n in range(1, j + 1):
            xb = np.take(knots, span + n)
            xa = np.take(knots, span + n - j)
            width = xb - xa
            same = width == 0.0
            if same.any():  # a repeated knot: that term is skipped (h[n] = 0)
                width[same] = 1.0
            if derivative:
                w = j * old[n - 1] / width
                update, new = h[n - 1] - w, w
            else:
                w = old[n - 1] / width
                update, new = h[n - 1] + w * (xb - u), w * (u - xa)
            if same.any():
                update[same], new[same] = h[n - 1][same], 0.0
            h[n - 1], h[n] = update, new
    return h.T


def cubic_basis(knots: np.ndarray, u, span: np.ndarray | None = None):
    """The four non-zero cubic basis values at each parameter.

    Returns
    -------
    first : (N,) int array
        Index of the first control point each row touches (span - 3).
    values : (N, 4) array
        N_{first+j,3}(u) for j = 0..3 (see :func:`basis_values`); each row sums to 1.
    """
    u = np.asarray(u, dtype=float)
    if span is None:
        span = find_spans(knots, u)
    return span - DEGREE, basis_values(knots, u, span)


def derivative_rows(knots: np.ndarray, joint: np.ndarray, at_start: bool):
    """C' and C'' at clamped joints as rows on the three control points next to each.

    At a knot of multiplicity >= 3 whose control point is P_j, the
    right-sided derivatives of a cubic (a piece's start) depend on P_j,
    P_{j+1}, P_{j+2} only, and the left-sided ones (a piece's end) on
    P_{j-2}, P_{j-1}, P_j (The NURBS Book, sec. 3.3):

        C'(u+)  = 3 (P_{j+1} - P_j) / h1,
        C''(u+) = 6 / h1 [(P_{j+2} - P_{j+1}) / h2 - (P_{j+1} - P_j) / h1],

    h1 = t[j+4] - u, h2 = t[j+5] - u, mirrored at an end. The values come
    from :func:`basis_values` on the span beside the joint.

    Parameters
    ----------
    knots : (K,) array
    joint : (J,) int array
        Control-point index of each joint.
    at_start : bool
        Right-sided (a piece starting at the joint) or left-sided (ending).

    Returns
    -------
    d1, d2 : (J, 3) arrays
        Coefficients of P_j, P_{j+1}, P_{j+2} (start) or P_{j-2}, P_{j-1}, P_j (end).
    """
    joint = np.asarray(joint, dtype=int)
    span = joint + DEGREE if at_start else joint
    at = knots[joint + DEGREE] if at_start else knots[joint + 1]
    cols = slice(0, 3) if at_start else slice(1, 4)
    d1 = basis_values(knots, at, span, nu=1)[:, cols]
    d2 = basis_values(knots, at, span, nu=2)[:, cols]
    return d1, d2
