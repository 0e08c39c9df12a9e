"""Linear algebra of the IK's Newton step, vectorized over points: the KKT
step (augmented block, Cholesky, Schur complement), its pseudo-inverse
fallback and the Lagrangian Hessian.

Component-major throughout: jac is (n, m, N) (joint, task row, point), m = 3
position rows and 0 to 3 orientation rows (:mod:`~nurbscli.robot.ik.orientation`),
and every vector component one contiguous (N,) row. The task Jacobian itself
is :mod:`~nurbscli.robot.ik.jacobian`'s, the small per-point solves
:mod:`~nurbscli.robot.ik.symsolve`'s.
"""

from __future__ import annotations

import numpy as np

from nurbscli.robot.ik.symsolve import sym3_solve, sym_solve
from nurbscli.robot.model import Robot


def kkt_pinv_step(h, jac, g, r):
    """The KKT step by a pseudo-inverse of the full (n+m) system (fallback).

    h (n, n, N), jac (n, m, N), g (n, N), r (m, N) -> dq (n, N), lam (m, N).
    """
    n, npts = g.shape
    m = jac.shape[1]
    k = np.zeros((npts, n + m, n + m))
    k[:, :n, :n] = h.transpose(2, 0, 1)
    k[:, :n, n:] = jac.transpose(2, 0, 1)
    k[:, n:, :n] = jac.transpose(2, 1, 0)
    rhs = np.concatenate([-g, -r]).T[:, :, None]
    sol = np.full((n + m, npts), np.nan)
    fine = np.all(np.isfinite(k), axis=(1, 2)) & np.all(np.isfinite(rhs), axis=(1, 2))
    if fine.any():
        try:
            sol[:, fine] = (np.linalg.pinv(k[fine]) @ rhs[fine])[:, :, 0].T
        except np.linalg.LinAlgError:  # pragma: no cover - SVD failure on finite input
            pass
    return sol[:n], sol[n:]


# The augmentation weight: rho = RHO_FACTOR * (the block's scale) / |J|^2, so
# rho J^T J outweighs the Lagrangian Hessian's indefinite part tenfold.
_RHO_FACTOR = 10.0

# A Cholesky pivot below this share of its diagonal entry means the augmented
# block is not positive definite to working precision (a saddle of the
# criterion, or a singular J): the point goes to the pseudo-inverse fallback.
_PIVOT_REL = 1e-13

# The Schur complement is singular when its determinant is below this share
# of the product of its diagonal (a condition number ~1e12 in the multipliers).
_SCHUR_DET_REL = 1e-24


def kkt_step(
    robot: Robot,
    axes: list,
    jac: np.ndarray,
    hd: np.ndarray,
    g: np.ndarray,
    lam: np.ndarray,
    res: np.ndarray,
    tangent: np.ndarray | None = None,
    step: bool = True,
    curv: tuple | None = None,
):
    """One Newton step on the KKT system, vectorized over points.

    Solves ``[H J^T; J 0] [dq; lam_new] = -[g; res]`` with the Lagrangian
    Hessian ``H = diag(hd) + sum_k lam_k d2p_k/dq2`` and the exact chain
    curvature ``d2p/dq_a dq_b = z_a x J_b`` (a <= b, a revolute; 0 for a
    prismatic a). The (n, n) block is augmented, ``H + rho J^T J``, with the
    first row block shifted by ``-rho J^T res``: same solution, and the
    augmented block is positive definite and well conditioned wherever the
    KKT system is (a nearly singular H alone would ruin a range-space solve).
    Its Cholesky factor and a 3x3 Schur complement give the step; entry
    (a, b) of the augmented block is ``(lam x z_a + rho J_a) . J_b``.

    With ``tangent`` (3, N) = dx/ds it also solves the sensitivity system
    ``[H J^T; J 0] [q_s; lam_s] = [0; tangent]`` with the same factors: the
    exact derivative of the optimum along the path; with ``step`` False
    only that (dq and lam_new are None).

    With orientation rows (m > 3: jac (n, m, N), lam, res and tangent (m, N))
    ``curv`` = (W, Z) gives their curvature, sum_k lam_k d2r_k/dq_a dq_b =
    z_b . W z_a for revolute a <= b (W 3x3 rows of (N,), Z (n, 3, N) the
    joint axes, 0 for prismatic joints; :mod:`~nurbscli.robot.ik.orientation`),
    and the Schur complement is m x m (Cholesky; the cofactors for m = 3).

    Arguments are component-major: axes n 3-tuples, jac (n, m, N), hd and g
    (n, N), lam and res (m, N). The Cholesky factor is kept entry by entry,
    (N,) rows; the substitutions work on one joint's right-hand sides at a
    time, (m + 1 or m + 2, N) blocks: [J^T | -(g + rho J^T res) | rho J^T tangent].

    Returns
    -------
    dq (n, N) and lam_new (m, N) or None, bad (N,) bool: rows where the augmented block
    was not positive definite or the Schur complement singular (recomputed
    by :func:`kkt_pinv_step` by the caller); and q_s (n, N) or None.
    """
    rho = _augmentation(jac, hd, lam)
    hl = _augmented_block(robot, axes, jac, hd, lam, rho, curv)
    y = _right_hand_sides(jac, g, res, tangent, rho, step)
    inv, bad = _cholesky(hl)
    _forward(hl, inv, y)
    m = jac.shape[1]
    mu, singular = _schur_solve(y, m, res, tangent, step)
    bad |= singular
    u = _back(hl, inv, y, mu)
    q_s = u[:, int(step)] if tangent is not None else None
    if not step:
        bad |= ~np.all(np.isfinite(q_s), axis=0)
        return None, None, bad, q_s
    dq = u[:, 0]
    lam_new = np.stack([mu[k][0] for k in range(m)])
    bad |= ~(np.all(np.isfinite(dq), axis=0) & np.all(np.isfinite(lam_new), axis=0))
    return dq, lam_new, bad, q_s


def _augmentation(jac: np.ndarray, hd: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """rho (N,): the weight of J^T J in the augmented block, from the larger
    of the criterion's curvature and the constraint curvature's scale."""
    m = jac.shape[1]
    jsq = jac[:, 0] * jac[:, 0]
    for k in range(1, m):
        jsq += jac[:, k] * jac[:, k]
    jn = np.maximum(np.maximum.reduce(jsq), 1e-300)
    lsq = lam[0] * lam[0]
    for k in range(1, m):
        lsq = lsq + lam[k] * lam[k]
    scale = np.maximum.reduce(hd) + np.sqrt(lsq * jn)
    return _RHO_FACTOR * scale / jn


def _augmented_block(robot, axes, jac, hd, lam, rho, curv=None) -> list:
    """The lower triangle of ``diag(hd) + sum_k lam_k d2r_k/dq2 + rho J^T J``,
    entry by entry: ``hl[b][a]`` (b >= a) is an (N,) row."""
    n, m = hd.shape[0], jac.shape[1]
    j0, j1, j2 = jac[:, 0], jac[:, 1], jac[:, 2]  # (n, N) views
    l0, l1, l2 = lam[0], lam[1], lam[2]
    hl = [[None] * n for _ in range(n)]
    for a_, jt in zip(range(n), robot.joints, strict=False):
        ja = jac[a_]
        if jt.revolute:
            z = axes[a_]
            w0 = l1 * z[2] - l2 * z[1] + rho * ja[0]
            w1 = l2 * z[0] - l0 * z[2] + rho * ja[1]
            w2 = l0 * z[1] - l1 * z[0] + rho * ja[2]
        else:
            w0, w1, w2 = rho * ja[0], rho * ja[1], rho * ja[2]
        c = j0[a_:] * w0
        c += j1[a_:] * w1
        c += j2[a_:] * w2
        if m > 3:
            _orientation_terms(c, a_, jt.revolute, axes, jac, rho, curv)
        c[0] += hd[a_]
        for b_ in range(a_, n):
            hl[b_][a_] = c[b_ - a_]
    return hl


def _orientation_terms(c, a_: int, revolute: bool, axes, jac, rho, curv) -> None:
    """Add the orientation rows' part of column a_ of the augmented block to
    c (n - a_, N): rho sum_k J_ka J_kb and, for a revolute a_, z_b . W z_a."""
    for k in range(3, jac.shape[1]):
        c += jac[a_:, k] * (rho * jac[a_, k])
    if not revolute or curv is None:
        return
    w, zs = curv
    z = axes[a_]
    for r in range(3):
        wz = w[r][0] * z[0] + w[r][1] * z[1] + w[r][2] * z[2]
        c += zs[a_:, r] * wz


def _right_hand_sides(jac, g, res, tangent, rho, step: bool) -> np.ndarray:
    """Per joint row: [J^T | -(g + rho J^T res) | rho J^T tangent], (n, m + k, N)
    (the step's column with ``step``, the sensitivity's with ``tangent``)."""
    n, m, npts = jac.shape
    k_rhs = int(step) + int(tangent is not None)
    rhs = np.empty((n, m + k_rhs, npts))
    rhs[:, :m] = jac
    if step:
        jr = jac[:, 0] * res[0]
        for k in range(1, m):
            jr += jac[:, k] * res[k]
        jr *= rho
        jr += g
        np.negative(jr, out=rhs[:, m])
    if tangent is not None:
        jt_ = rhs[:, m + int(step)]
        np.multiply(jac[:, 0], tangent[0], out=jt_)
        for k in range(1, m):
            jt_ += jac[:, k] * tangent[k]
        jt_ *= rho
    return rhs


def _cholesky(hl: list) -> tuple[list, np.ndarray]:
    """Cholesky factor L of the block in place (lower, ``hl[i][j]``, i >= j,
    the diagonal holding L_jj); returns 1 / L_jj per row and the points
    where the block is not positive definite (their pivots are set to 1)."""
    n = len(hl)
    bad = np.zeros(hl[0][0].shape, dtype=bool)
    h_diag = [hl[k][k] for k in range(n)]
    inv = [None] * n
    for j in range(n):
        sjj = hl[j][j]
        for k in range(j):
            sjj = sjj - hl[j][k] * hl[j][k]
        badj = ~(sjj > _PIVOT_REL * h_diag[j])
        bad |= badj
        d = np.sqrt(np.where(badj, 1.0, sjj))
        hl[j][j] = d
        inv[j] = 1.0 / d
        for i in range(j + 1, n):
            sij = hl[i][j]
            for k in range(j):
                sij = sij - hl[i][k] * hl[j][k]
            hl[i][j] = sij * inv[j]
    return inv, bad


def _forward(hl: list, inv: list, y: np.ndarray) -> None:
    """Y = L^-1 Y in place, one (m + k, N) row block per joint."""
    for i in range(y.shape[0]):
        yi = y[i]
        for k in range(i):
            yi -= hl[i][k] * y[k]
        yi *= inv[i]


def _schur_solve(y: np.ndarray, m: int, res, tangent, step: bool):
    """The multipliers from the Schur complement S = Y_J^T Y_J (Y_J the
    first m columns of L^-1 [J^T | ...]) and its right-hand sides: the step's
    ``Y_J^T Y_step + res`` and the sensitivity's ``Y_J^T Y_sens - tangent``.

    Returns mu (m rows of (k, N)) and where S is singular: its determinant
    below _SCHUR_DET_REL times the product of its diagonal."""
    n, width, _ = y.shape
    p = [y[0, k] * y[0, k:] for k in range(m)]  # p[k][c - k] = S_kc, c >= k
    for i in range(1, n):
        yi = y[i]
        for k in range(m):
            p[k] += yi[k] * yi[k:]
    b = np.empty((m, width - m) + y.shape[2:])
    if step:
        for k in range(m):
            np.add(p[k][m - k], res[k], out=b[k, 0])
    if tangent is not None:
        c = m + int(step)
        for k in range(m):
            np.subtract(p[k][c - k], tangent[k], out=b[k, c - m])
    if m != 3:
        mu, det = sym_solve(p, b)
    else:
        s00, s01, s02 = p[0][0], p[0][1], p[0][2]
        s11, s12, s22 = p[1][0], p[1][1], p[2][0]
        mu0, mu1, mu2, det = sym3_solve(s00, s01, s02, s11, s12, s22, b[0], b[1], b[2])
        mu = [mu0, mu1, mu2]
    with np.errstate(invalid="ignore"):
        thresh = _SCHUR_DET_REL * p[0][0]
        for k in range(1, m):
            thresh = thresh * p[k][0]
        return mu, ~(det > thresh)


def _back(hl: list, inv: list, y: np.ndarray, mu: list) -> np.ndarray:
    """X from L^T X = Y_rhs - Y_J mu, in (k, N) blocks per joint."""
    m = len(mu)
    u = y[:, m:] - y[:, 0, None] * mu[0]
    for k in range(1, m):
        u -= y[:, k, None] * mu[k]
    n = y.shape[0]
    for kk in range(n - 1, -1, -1):
        xk = u[kk]
        for j in range(kk + 1, n):
            xk -= hl[j][kk] * u[j]
        xk *= inv[kk]
    return u


def chain_hessian(
    robot: Robot,
    axes: list,
    jac: np.ndarray,
    hd: np.ndarray,
    lam: np.ndarray,
    curv: tuple | None = None,
) -> np.ndarray:
    """Lagrangian Hessian ``diag(hd) + sum_k lam_k d2r_k/dq2`` as an (n, n, N)
    array (for the fallback and the tests).

    Parameters
    ----------
    robot : Robot
    axes : n joint axes (3-tuples of (N,) rows or floats), :class:`~nurbscli.robot.kinematics.Chain` ``axes``
    jac : (n, m, N) task Jacobian columns (rows 0-2 the position's)
    hd : (n, N) the criterion's (diagonal) Hessian
    lam : (m, N) multipliers
    curv : (W, Z) of the orientation rows (see :func:`kkt_step`), or None

    The position's curvature is d2p/dq_a dq_b = z_a x J_b (a <= b, a
    revolute); the orientation rows' is z_b . W z_a (a <= b, both revolute).
    """
    n, npts = hd.shape
    h = np.zeros((n, n, npts))
    for a, jt in zip(range(n), robot.joints, strict=False):
        if not jt.revolute:
            continue
        z = axes[a]
        v0 = lam[1] * z[2] - lam[2] * z[1]
        v1 = lam[2] * z[0] - lam[0] * z[2]
        v2 = lam[0] * z[1] - lam[1] * z[0]
        row = jac[a:, 0] * v0 + jac[a:, 1] * v1 + jac[a:, 2] * v2
        if curv is not None:
            w, zs = curv
            for r in range(3):
                row = row + zs[a:n, r] * (w[r][0] * z[0] + w[r][1] * z[1] + w[r][2] * z[2])
        h[a, a:] = row
        h[a:, a] = row
    idx = np.arange(n)
    h[idx, idx] += hd
    return h
