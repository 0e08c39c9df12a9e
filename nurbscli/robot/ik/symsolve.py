"""Small symmetric systems solved per point, vectorized over points.

Every matrix entry and right-hand side is an (N,) row (or (k, N) for k
right-hand sides): a 3x3 system by cofactors, an m x m one by Cholesky.
Used by the KKT step (:mod:`~nurbscli.robot.ik.kkt`) and the task
Jacobian's helpers (:mod:`~nurbscli.robot.ik.jacobian`).
"""

from __future__ import annotations

import numpy as np


def sym3_solve(s00, s01, s02, s11, s12, s22, b0, b1, b2):
    """Solve a symmetric 3x3 system per point by cofactors; returns x and det.

    The s are (N,) rows; b0, b1, b2 (N,) or (k, N) for k right-hand sides."""
    c00 = s11 * s22 - s12 * s12
    c01 = s02 * s12 - s01 * s22
    c02 = s01 * s12 - s02 * s11
    c11 = s00 * s22 - s02 * s02
    c12 = s01 * s02 - s00 * s12
    c22 = s00 * s11 - s01 * s01
    det = s00 * c00 + s01 * c01 + s02 * c02
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        x0 = (c00 * b0 + c01 * b1 + c02 * b2) * inv
        x1 = (c01 * b0 + c11 * b1 + c12 * b2) * inv
        x2 = (c02 * b0 + c12 * b1 + c22 * b2) * inv
    return x0, x1, x2, det


def sym_factor(p: list) -> tuple[list, list, np.ndarray]:
    """Cholesky factor of a symmetric m x m matrix per point: ``p[a][c - a]``
    (c >= a) its upper triangle as (N,) rows. Returns the lower factor
    ``low[i][j]`` (i > j), the reciprocal pivots 1 / L_jj and the
    determinant (N,) (NaN or inf rows where it is not positive definite)."""
    m = len(p)
    low = [[None] * m for _ in range(m)]
    inv = [None] * m
    det = None
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in range(m):
            d = p[j][0]
            for k in range(j):
                d = d - low[j][k] * low[j][k]
            det = d if det is None else det * d
            inv[j] = 1.0 / np.sqrt(d)
            for i in range(j + 1, m):
                v = p[j][i - j]
                for k in range(j):
                    v = v - low[i][k] * low[j][k]
                low[i][j] = v * inv[j]
    return low, inv, det


def sym_solve(p: list, b: np.ndarray) -> tuple[list, np.ndarray]:
    """Solve a symmetric positive definite m x m system per point by Cholesky.

    ``p[a][c - a]`` (c >= a) are the (N,) entries of the upper triangle, b
    (m, k, N) the right-hand sides. Returns the m solution rows (k, N) and
    the determinant (N,) (not finite or <= 0 where the matrix is not
    positive definite)."""
    m = len(p)
    low, inv, det = sym_factor(p)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        y = [None] * m
        for i in range(m):
            v = b[i]
            for k in range(i):
                v = v - low[i][k] * y[k]
            y[i] = v * inv[i]
        x = [None] * m
        for i in range(m - 1, -1, -1):
            v = y[i]
            for k in range(i + 1, m):
                v = v - low[k][i] * x[k]
            x[i] = v * inv[i]
    return x, det
