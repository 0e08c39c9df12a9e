"""The task Jacobian at points, vectorized: its columns, its smallest
singular value and the least-squares multiplier.

Component-major throughout: jac is (n, m, N) (joint, task row, point), m = 3
position rows and 0 to 3 orientation rows (:mod:`~nurbscli.robot.ik.orientation`),
and every vector component one contiguous (N,) row.
"""

from __future__ import annotations

import math

import numpy as np

from nurbscli.robot.ik.symsolve import sym3_solve, sym_factor, sym_solve
from nurbscli.robot.model import Robot


def jacobian_array(
    robot: Robot, ch, n_pts: int, n_cols: int | None = None, rows: int = 3
) -> np.ndarray:
    """(n_cols, rows, N) Jacobian columns of the tool point, component-major:
    ``z_j x (tip - o_j)`` (revolute) or ``z_j`` (prismatic), for the first
    ``n_cols`` joints (default all), as :func:`nurbscli.robot.kinematics.jacobian_columns`,
    in rows 0-2 (rows beyond them are left for the orientation rows).
    """
    n_cols = robot.n if n_cols is None else n_cols
    jac = np.empty((n_cols, rows, n_pts))
    tip = ch.tip
    for j, jt in zip(range(n_cols), robot.joints, strict=False):
        z, col = ch.axes[j], jac[j]
        if not jt.revolute:
            for k in range(3):
                col[k] = z[k]
            continue
        o = ch.origins[j]
        d = [t if _is_zero(ok) else t - ok for t, ok in zip(tip, o, strict=True)]
        for k in range(3):
            a, b = (k + 1) % 3, (k + 2) % 3  # col_k = z_a d_b - z_b d_a
            _cross_term(z[a], d[b], z[b], d[a], col[k])
    return jac


def _is_zero(v) -> bool:
    return isinstance(v, float) and v == 0.0


def _cross_term(za, db, zb, da, out: np.ndarray) -> None:
    """out = za * db - zb * da, skipping the terms of a constant zero axis component."""
    if _is_zero(za):
        if _is_zero(zb):
            out[...] = 0.0
        else:
            np.multiply(zb, da, out=out)
            np.negative(out, out=out)
    elif _is_zero(zb):
        np.multiply(za, db, out=out)
    else:
        np.multiply(za, db, out=out)
        out -= zb * da


def lsq_multiplier(jac: np.ndarray, g: np.ndarray) -> np.ndarray:
    """lam minimising |g + J^T lam|: (J J^T) lam = -J g; jac (n, m, N) -> (m, N)."""

    def dot(a, b):
        return np.einsum("ij,ij->j", a, b)

    m = jac.shape[1]
    if m != 3:
        p = [[dot(jac[:, a], jac[:, b]) for b in range(a, m)] for a in range(m)]
        rhs = np.stack([-dot(jac[:, a], g) for a in range(m)])[:, None, :]
        mu, _ = sym_solve(p, rhs)
        lam = np.stack([v[0] for v in mu])
        return np.where(np.isfinite(lam), lam, 0.0)
    j0, j1, j2 = jac[:, 0], jac[:, 1], jac[:, 2]

    x0, x1, x2, _ = sym3_solve(
        dot(j0, j0),
        dot(j0, j1),
        dot(j0, j2),
        dot(j1, j1),
        dot(j1, j2),
        dot(j2, j2),
        -dot(j0, g),
        -dot(j1, g),
        -dot(j2, g),
    )
    lam = np.stack([x0, x1, x2])
    return np.where(np.isfinite(lam), lam, 0.0)


def sigma_min(jac: np.ndarray, floor: float = 0.0) -> np.ndarray:
    """Smallest singular value of the (m, n) task Jacobians.

    Parameters
    ----------
    jac : (n, m, N) component-major Jacobian columns [m/rad] (the orientation
        rows scaled to lengths, as the IK keeps them); m = 3: the closed form
        below, otherwise :func:`_sigma_min_rows`
    floor : float [m/rad]
        Where the cheap lower bound ``2 sqrt(det A) / tr A`` (A = J J^T; by
        AM-GM on the two larger eigenvalues) is already >= floor, that bound
        is returned instead of the exact value.

    Returns
    -------
    (N,) sigma_min [m/rad], from the eigenvalues of J J^T (closed form;
    absolute accuracy ~1e-8 |J|, far below IK_SINGULAR_SIGMA_REL), or the
    lower bound where it clears ``floor``.
    """
    if jac.shape[1] != 3:
        return _sigma_min_rows(jac, floor)

    def gram(c, d):
        return np.einsum("ij,ij->j", jac[:, c], jac[:, d])

    a00, a11, a22 = gram(0, 0), gram(1, 1), gram(2, 2)
    a01, a02, a12 = gram(0, 1), gram(0, 2), gram(1, 2)
    if floor > 0.0:
        tr = a00 + a11 + a22
        det = (
            a00 * (a11 * a22 - a12 * a12)
            - a01 * (a01 * a22 - a12 * a02)
            + a02 * (a01 * a12 - a11 * a02)
        )
        with np.errstate(invalid="ignore", divide="ignore"):
            bound = 2.0 * np.sqrt(np.maximum(det, 0.0)) / tr
        low = ~(bound >= floor)
        if not low.any():
            return bound
        bound[low] = sigma_min(jac[:, :, low])
        return bound
    qm = (a00 + a11 + a22) / 3.0
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    d0, d1, d2 = a00 - qm, a11 - qm, a22 - qm
    p = np.sqrt((d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1) / 6.0)
    inv = 1.0 / np.where(p > 0, p, 1.0)
    b00, b11, b22, b01, b02, b12 = d0 * inv, d1 * inv, d2 * inv, a01 * inv, a02 * inv, a12 * inv
    det = (
        b00 * (b11 * b22 - b12 * b12)
        - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02)
    )
    phi = np.arccos(np.clip(0.5 * det, -1.0, 1.0)) / 3.0
    lam_min = np.where(p > 0, qm + 2.0 * p * np.cos(phi + 2.0 * math.pi / 3.0), qm)
    return np.sqrt(np.maximum(lam_min, 0.0))


def _sigma_min_rows(jac: np.ndarray, floor: float) -> np.ndarray:
    """sigma_min of (m, n) Jacobians, m != 3: where the lower bound
    sqrt(det A ((m - 1) / tr A)^(m - 1)) (A = J J^T; the other m - 1
    eigenvalues are at most tr A / (m - 1) on average, so by AM-GM their
    product at most that power) clears ``floor`` the bound, elsewhere the
    exact value from LAPACK's eigvalsh (few points)."""
    n, m, npts = jac.shape
    out = np.zeros(npts)
    if npts == 0 or n == 0 or m > n:  # m > n: rank-deficient by construction
        return out
    p = [[np.einsum("ij,ij->j", jac[:, a], jac[:, c]) for c in range(a, m)] for a in range(m)]
    low = np.ones(npts, dtype=bool)
    if floor > 0.0:
        tr = p[0][0]
        for a in range(1, m):
            tr = tr + p[a][0]
        det = sym_factor(p)[2]
        with np.errstate(invalid="ignore", divide="ignore"):
            bound = np.sqrt(np.maximum(det, 0.0) * ((m - 1) / tr) ** (m - 1))
        low = ~(bound >= floor)
        out[~low] = bound[~low]
    if low.any():
        gram = np.empty((int(np.count_nonzero(low)), m, m))
        for a in range(m):
            for c in range(a, m):
                gram[:, a, c] = gram[:, c, a] = p[a][c - a][low]
        ev = np.linalg.eigvalsh(gram)
        out[low] = np.sqrt(np.maximum(ev[:, 0], 0.0))
    return out
