"""Linear algebra of the IK's Newton step, vectorized over points.

Component-major throughout: jac is (n, 3, N) (joint, component, point) and
every vector component one contiguous (N,) row.
"""

from __future__ import annotations

import math

import numpy as np

from nurbscli.robot.model import Robot


def _jac_array(robot: Robot, ch, n_pts: int, n_cols: int | None = None) -> np.ndarray:
    """(n_cols, 3, N) Jacobian columns of the tool point, component-major:
    ``z_j x (tip - o_j)`` (revolute) or ``z_j`` (prismatic), for the first
    ``n_cols`` joints (default all), as :func:`nurbscli.robot.kinematics.jacobian_columns`.
    """
    n_cols = robot.n if n_cols is None else n_cols
    jac = np.empty((n_cols, 3, n_pts))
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


def _sym3_solve(s00, s01, s02, s11, s12, s22, b0, b1, b2):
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


def _lsq_multiplier(jac: np.ndarray, g: np.ndarray) -> np.ndarray:
    """lam minimising |g + J^T lam|: (J J^T) lam = -J g; jac (n, 3, N)."""
    j0, j1, j2 = jac[:, 0], jac[:, 1], jac[:, 2]

    def dot(a, b):
        return np.einsum("ij,ij->j", a, b)

    x0, x1, x2, _ = _sym3_solve(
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
    """Smallest singular value of the (3, n) position Jacobians.

    Parameters
    ----------
    jac : (n, 3, N) component-major Jacobian columns [m/rad]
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


def _kkt_full(h, jac, g, r):
    """The KKT step by a pseudo-inverse of the full (n+3) system (fallback).

    h (n, n, N), jac (n, 3, N), g (n, N), r (3, N) -> dq (n, N), lam (3, N).
    """
    n, npts = g.shape
    k = np.zeros((npts, n + 3, n + 3))
    k[:, :n, :n] = h.transpose(2, 0, 1)
    k[:, :n, n:] = jac.transpose(2, 0, 1)
    k[:, n:, :n] = jac.transpose(2, 1, 0)
    rhs = np.concatenate([-g, -r]).T[:, :, None]
    sol = np.full((n + 3, npts), np.nan)
    fine = np.all(np.isfinite(k), axis=(1, 2)) & np.all(np.isfinite(rhs), axis=(1, 2))
    if fine.any():
        try:
            sol[:, fine] = (np.linalg.pinv(k[fine]) @ rhs[fine])[:, :, 0].T
        except np.linalg.LinAlgError:  # pragma: no cover - SVD failure on finite input
            pass
    return sol[:n], sol[n:]


def _kkt_newton_step(
    robot: Robot,
    axes: list,
    jac: np.ndarray,
    hd: np.ndarray,
    g: np.ndarray,
    lam: np.ndarray,
    res: np.ndarray,
    tangent: np.ndarray | None = None,
    step: bool = True,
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

    Arguments are component-major: axes n 3-tuples, jac (n, 3, N), hd and g
    (n, N), lam and res (3, N). The Cholesky factor is kept entry by entry,
    (N,) rows; the substitutions work on one joint's right-hand sides at a
    time, (4 or 5, N) blocks: [J^T | -(g + rho J^T res) | rho J^T tangent].

    Returns
    -------
    dq (n, N) and lam_new (3, N) or None, bad (N,) bool: rows where the augmented block
    was not positive definite or the Schur complement singular (recomputed
    by :func:`_kkt_full` by the caller); and q_s (n, N) or None.
    """
    n, npts = g.shape
    k_rhs = int(step) + int(tangent is not None)  # right-hand sides besides J^T
    m = 3 + k_rhs
    c_sens = 3 + int(step)  # column of the sensitivity right-hand side
    j0, j1, j2 = jac[:, 0], jac[:, 1], jac[:, 2]  # (n, N) views
    jsq = j0 * j0
    jsq += j1 * j1
    jsq += j2 * j2
    jn = np.maximum(np.maximum.reduce(jsq), 1e-300)
    l0, l1, l2 = lam[0], lam[1], lam[2]
    scale = np.maximum.reduce(hd) + np.sqrt((l0 * l0 + l1 * l1 + l2 * l2) * jn)
    rho = 10.0 * scale / jn
    # Columns of the lower triangle of the augmented block: col[a][b - a] = w_a . J_b.
    cols = []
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
        c[0] += hd[a_]
        cols.append(c)
    hl = [[None] * n for _ in range(n)]
    for a_ in range(n):
        for b_ in range(a_, n):
            hl[b_][a_] = cols[a_][b_ - a_]
    h_diag = [hl[k][k] for k in range(n)]
    # Right-hand sides per joint row: [J^T | -(g + rho J^T res) | rho J^T tangent].
    rhs = np.empty((n, m, npts))
    rhs[:, :3] = jac
    r0, r1, r2 = res[0], res[1], res[2]
    if step:
        jr = j0 * r0
        jr += j1 * r1
        jr += j2 * r2
        jr *= rho
        jr += g
        np.negative(jr, out=rhs[:, 3])
    if tangent is not None:
        t0, t1, t2 = tangent[0], tangent[1], tangent[2]
        jt_ = rhs[:, c_sens]
        np.multiply(j0, t0, out=jt_)
        jt_ += j1 * t1
        jt_ += j2 * t2
        jt_ *= rho
    # Cholesky in place (lower).
    bad = np.zeros(npts, dtype=bool)
    inv = [None] * n
    for j in range(n):
        sjj = hl[j][j]
        for k in range(j):
            sjj = sjj - hl[j][k] * hl[j][k]
        badj = ~(sjj > 1e-13 * h_diag[j])
        bad |= badj
        d = np.sqrt(np.where(badj, 1.0, sjj))
        hl[j][j] = d
        inv[j] = 1.0 / d
        for i in range(j + 1, n):
            sij = hl[i][j]
            for k in range(j):
                sij = sij - hl[i][k] * hl[j][k]
            hl[i][j] = sij * inv[j]
    # Forward substitution, one (m, N) row block per joint: Y = L^-1 rhs.
    y = rhs
    for i in range(n):
        yi = y[i]
        for k in range(i):
            yi -= hl[i][k] * y[k]
        yi *= inv[i]
    # Schur complement S = Y3^T Y3 and its right-hand sides.
    p0 = y[0, 0] * y[0]
    p1 = y[0, 1] * y[0, 1:]
    p2 = y[0, 2] * y[0, 2:]
    for i in range(1, n):
        yi = y[i]
        p0 += yi[0] * yi
        p1 += yi[1] * yi[1:]
        p2 += yi[2] * yi[2:]
    s00, s01, s02 = p0[0], p0[1], p0[2]
    s11, s12, s22 = p1[0], p1[1], p2[0]
    b = np.empty((3, k_rhs, npts))
    if step:
        np.add(p0[3], r0, out=b[0, 0])
        np.add(p1[2], r1, out=b[1, 0])
        np.add(p2[1], r2, out=b[2, 0])
    if tangent is not None:
        c = c_sens
        np.subtract(p0[c], t0, out=b[0, c - 3])
        np.subtract(p1[c - 1], t1, out=b[1, c - 3])
        np.subtract(p2[c - 2], t2, out=b[2, c - 3])
    mu0, mu1, mu2, det = _sym3_solve(s00, s01, s02, s11, s12, s22, b[0], b[1], b[2])
    with np.errstate(invalid="ignore"):
        bad |= ~(det > 1e-24 * s00 * s11 * s22)
    # Back substitution, (k, N) blocks: L^T X = Y_rhs - Y3 mu.
    u = y[:, 3:] - y[:, 0, None] * mu0
    u -= y[:, 1, None] * mu1
    u -= y[:, 2, None] * mu2
    for kk in range(n - 1, -1, -1):
        xk = u[kk]
        for j in range(kk + 1, n):
            xk -= hl[j][kk] * u[j]
        xk *= inv[kk]
    q_s = u[:, c_sens - 3] if tangent is not None else None
    if not step:
        bad |= ~np.all(np.isfinite(q_s), axis=0)
        return None, None, bad, q_s
    dq = u[:, 0]
    lam_new = np.stack([mu0[0], mu1[0], mu2[0]])
    bad |= ~(np.all(np.isfinite(dq), axis=0) & np.all(np.isfinite(lam_new), axis=0))
    return dq, lam_new, bad, q_s


def _hessian(
    robot: Robot, axes: list, jac: np.ndarray, hd: np.ndarray, lam: np.ndarray
) -> np.ndarray:
    """Lagrangian Hessian H_f + sum_k lam_k d2p_k/dq2 as an (n, n, N) array
    (for the fallback and the tests)."""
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
        h[a, a:] = row
        h[a:, a] = row
    idx = np.arange(n)
    h[idx, idx] += hd
    return h
