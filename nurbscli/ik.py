"""Inverse kinematics of the tool-point position along a path.

The task is the tool point's position x (3 constraints); an arm with n > 3
joints is redundant for it, so each point's joints are defined as the optimum
of one criterion, solved tightly:

    minimise  f(q) = 1/2 sum_j ((q_j - home_j) / r_j)^2
                     + mu sum_j [ beta((q_j - lo_j) / r_j) + beta((hi_j - q_j) / r_j) ]
    subject to p(q) = x,

with r_j = hi_j - lo_j the joint range, mu = IK_BARRIER_WEIGHT, m =
IK_BARRIER_MARGIN and the barrier beta(d) = (m - d)^4 / (m^3 d) for d < m,
0 otherwise: C3, convex, zero with three zero derivatives at d = m (so the
optimum at the home pose is home itself) and infinite at a limit (so every
joint stays strictly inside its limits).

Each point is solved by Newton's method on the KKT system

    [ H_f + sum_k lam_k d2p_k/dq2   J^T ] [ dq      ]     [ grad f ]
    [ J                             0   ] [ lam_new ] = - [ p - x  ]

to position residual <= IK_NEWTON_POSITION_TARGET and optimality residual
(max_j r_j |grad f + J^T lam|_j) <= IK_NEWTON_OPTIMALITY_TARGET, with the
exact second derivatives of the chain (d2p/dq_a dq_b = z_a x J_b for a <= b,
a revolute), so the joint path is the optimum itself and not iteration noise.

The solution is followed along the path by continuation from home: a
straight approach from the home pose to the first point, then a skeleton of
the path (every IK_SKELETON_STEP) tracked step by step with a secant
predictor. To vectorize the sweep the skeleton is cut into lanes swept side
by side; every lane starts from a continuation from home, and lanes are
chained by a consistency check (a lane whose start disagrees with its
predecessor's end is re-swept from that end), so the result is the
continuation from home along the path itself. The grid points between
skeleton points are interpolated (C2 spline) and polished by Newton. dq/ds
is the exact sensitivity of the optimum, [H J^T; J 0] [q_s; lam_s] =
[0; dx/ds] (dx/ds from a C2 spline of the positions), solved with the
Newton step's factors; d2q/ds2 is the slope of the C2 spline through q_s.

Everything is SI (m, rad, s) with the sample axis first in the public API;
internally arrays are component-major, (n, N), so each joint or vector
component is one contiguous (N,) row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded

from nurbscli.constants import (
    IK_BARRIER_MARGIN,
    IK_BARRIER_WEIGHT,
    IK_CONSISTENCY_TOL,
    IK_HOMOTOPY_STEP,
    IK_LANE_STEPS,
    IK_MAX_STEP_FRACTION,
    IK_NEWTON_MAX_ITER,
    IK_NEWTON_OPTIMALITY_TARGET,
    IK_NEWTON_POSITION_TARGET,
    IK_OPTIMALITY_TOL,
    IK_POLISH_JUMP_TOL,
    IK_POLISH_OPTIMALITY_TARGET,
    IK_POLISH_POSITION_TARGET,
    IK_POSITION_TOL,
    IK_SINGLE_LANE_STEPS,
    IK_SINGULAR_SIGMA_REL,
    IK_SKELETON_STEP,
    SINGULAR_FEED_FRACTION,
)
from nurbscli.errors import InfeasibleError, InputError
from nurbscli.robot import Robot, chain, jacobian_columns, tool_positions

# Points per vectorized Newton block: bounds the (n, n, B) temporaries to a
# few MB so they stay in cache; larger blocks gain nothing.
_BLOCK = 1 << 15

# Sub-step levels (2, 4, ..., 64 sub-steps) for a failed continuation step.
_SUBSTEP_LEVELS = 6

# The sensitivity dq/ds is taken from a Newton step's factors when the step
# started this close to the solution (m and optimality units): the factors
# then differ from those at the solution by ~1e-8 relative.
_SENS_RESIDUAL = 1e-8

# Iterations of the Levenberg-Marquardt that measures how far a failing point
# is missed (one point, only on the error path).
_LM_ITERATIONS = 500

# Newton iterations per sub-step of a failed continuation step: near a
# singularity Newton's quadratic basin shrinks and it needs more.
_SUBSTEP_NEWTON_ITER = 4 * IK_NEWTON_MAX_ITER

# Largest Newton step [rad] for which cos/sin are advanced by the addition
# formulas instead of recomputed (Taylor truncation d^6/720 < 2e-21).
_TRIG_STEP = 1e-3


# --------------------------------------------------------------------------
# The criterion


@dataclass(frozen=True, kw_only=True, eq=False)
class Criterion:
    """The IK criterion of a robot (see the module docstring).

    Attributes
    ----------
    home, lo, hi, r : (n,) [rad or m] home, limits and range hi - lo
    mu : float, barrier weight
    margin : float, barrier margin as a fraction of the range
    reach : float [m], the robot's length scale (for relative tests)
    """

    home: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    r: np.ndarray
    mu: float
    margin: float
    reach: float

    @classmethod
    def of(cls, robot: Robot) -> Criterion:
        """The criterion of ``robot``."""
        lo, hi = robot.lower, robot.upper
        return cls(
            home=np.asarray(robot.home, dtype=float),
            lo=lo,
            hi=hi,
            r=hi - lo,
            mu=IK_BARRIER_WEIGHT,
            margin=IK_BARRIER_MARGIN,
            reach=robot.reach_bound,
        )

    def value(self, q: np.ndarray) -> np.ndarray:
        """f(q) for q of shape (N, n); returns (N,) (inf outside the limits)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        f = 0.5 * np.sum(((q - self.home) / self.r) ** 2, axis=1)
        for d in ((q - self.lo) / self.r, (self.hi - q) / self.r):
            with np.errstate(divide="ignore", invalid="ignore"):
                u = np.maximum(self.margin - d, 0.0)
                b = np.where(d > 0, u**4 / (self.margin**3 * np.where(d > 0, d, 1.0)), np.inf)
            f = f + self.mu * np.sum(b, axis=1)
        return f

    def terms(self, qc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gradient and (diagonal) Hessian of f at component-major qc (n, N)."""
        inv_r = (1.0 / self.r)[:, None]
        w2 = inv_r * inv_r
        g = (qc - self.home[:, None]) * w2
        hd = np.repeat(w2, qc.shape[1], axis=1)
        m = self.margin
        for d, sign in (
            ((qc - self.lo[:, None]) * inv_r, 1.0),
            ((self.hi[:, None] - qc) * inv_r, -1.0),
        ):
            near = d < m
            if not near.any():
                continue
            rows = np.nonzero(near)[0]
            dd = np.maximum(d[near], 1e-100)
            u = m - dd
            u2 = u * u
            b1 = -u2 * u * (4.0 * dd + u) / (m**3 * dd * dd)
            b2 = (12.0 * u2 / dd + 8.0 * u2 * u / (dd * dd) + 2.0 * u2 * u2 / (dd * dd * dd)) / m**3
            ir = 1.0 / self.r[rows]
            g[near] += self.mu * sign * b1 * ir
            hd[near] += self.mu * b2 * ir * ir
        return g, hd


# --------------------------------------------------------------------------
# Newton on the KKT system, vectorized over points


class _Newton:
    """Result of :func:`_newton` (component-major)."""

    __slots__ = ("q", "lam", "pos", "opt", "iters", "ok", "sigma", "q_s")

    def __init__(self, q, lam, pos, opt, iters, ok, sigma, q_s=None):
        self.q, self.lam, self.pos, self.opt = q, lam, pos, opt
        self.iters, self.ok, self.sigma, self.q_s = iters, ok, sigma, q_s


def _jac_array(robot: Robot, ch, n_pts: int) -> np.ndarray:
    cols = jacobian_columns(robot, ch)
    jac = np.empty((robot.n, 3, n_pts))
    for j, col in enumerate(cols):
        for k in range(3):
            jac[j, k] = col[k]
    return jac


def _sym3_solve(s00, s01, s02, s11, s12, s22, b0, b1, b2):
    """Solve a symmetric 3x3 system per point by cofactors; returns x and det."""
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

    def gram(c, d):
        return np.sum(jac[:, c] * jac[:, d], axis=0)

    b = [-np.sum(jac[:, c] * g, axis=0) for c in range(3)]
    x0, x1, x2, _ = _sym3_solve(
        gram(0, 0), gram(0, 1), gram(0, 2), gram(1, 1), gram(1, 2), gram(2, 2), b[0], b[1], b[2]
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
        return np.sum(jac[:, c] * jac[:, d], axis=0)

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
    exact derivative of the optimum along the path.

    Arguments are component-major: axes n 3-tuples, jac (n, 3, N), hd and g
    (n, N), lam and res (3, N). All work is on contiguous (N,) rows.

    Returns
    -------
    dq (n, N), lam_new (3, N), bad (N,) bool: rows where the augmented block
    was not positive definite or the Schur complement singular (recomputed
    by :func:`_kkt_full` by the caller); and q_s (n, N) or None.
    """
    n = hd.shape[0]
    jr = [(jac[j, 0], jac[j, 1], jac[j, 2]) for j in range(n)]
    l0, l1, l2 = lam[0], lam[1], lam[2]
    jn = np.maximum.reduce([c[0] * c[0] + c[1] * c[1] + c[2] * c[2] for c in jr])
    jn = np.maximum(jn, 1e-300)
    scale = np.maximum.reduce(list(hd)) + np.sqrt((l0 * l0 + l1 * l1 + l2 * l2) * jn)
    rho = 10.0 * scale / jn
    # Lower triangle of the augmented block: hl[b][a], a <= b.
    hl = [[None] * n for _ in range(n)]
    for a_, jt in enumerate(robot.joints):
        ja = jr[a_]
        if jt.revolute:
            z = axes[a_]
            w0 = l1 * z[2] - l2 * z[1] + rho * ja[0]
            w1 = l2 * z[0] - l0 * z[2] + rho * ja[1]
            w2 = l0 * z[1] - l1 * z[0] + rho * ja[2]
        else:
            w0, w1, w2 = rho * ja[0], rho * ja[1], rho * ja[2]
        for b_ in range(a_, n):
            jb = jr[b_]
            hl[b_][a_] = w0 * jb[0] + w1 * jb[1] + w2 * jb[2]
        hl[a_][a_] = hl[a_][a_] + hd[a_]
    h_diag = [hl[k][k] for k in range(n)]
    # rhs of the first block row: -(g + rho J^T res)
    r0, r1, r2 = res[0], res[1], res[2]
    rg = [-(g[j] + rho * (jr[j][0] * r0 + jr[j][1] * r1 + jr[j][2] * r2)) for j in range(n)]
    n_rhs = 4
    if tangent is not None:
        t0, t1, t2 = tangent[0], tangent[1], tangent[2]
        for j in range(n):
            rg.append(rho * (jr[j][0] * t0 + jr[j][1] * t1 + jr[j][2] * t2))
        n_rhs = 5
    # Cholesky in place (lower).
    bad = np.zeros(hd.shape[1], dtype=bool)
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
    # Forward substitution: Y = L^-1 [J^T | rg (| rs)] (4 or 5 right-hand sides).
    y = []
    for i in range(n):
        row = [jr[i][0], jr[i][1], jr[i][2], rg[i]] + ([rg[n + i]] if n_rhs == 5 else [])
        for k in range(i):
            lik = hl[i][k]
            yk = y[k]
            row = [row[c] - lik * yk[c] for c in range(n_rhs)]
        y.append([v * inv[i] for v in row])

    def dot(c, d):
        acc = y[0][c] * y[0][d]
        for i in range(1, n):
            acc = acc + y[i][c] * y[i][d]
        return acc

    s00, s01, s02, s11, s12, s22 = dot(0, 0), dot(0, 1), dot(0, 2), dot(1, 1), dot(1, 2), dot(2, 2)
    lam0, lam1, lam2, det = _sym3_solve(
        s00, s01, s02, s11, s12, s22, dot(0, 3) + r0, dot(1, 3) + r1, dot(2, 3) + r2
    )
    with np.errstate(invalid="ignore"):
        bad |= ~(det > 1e-24 * s00 * s11 * s22)

    def back(col: int, m0, m1, m2) -> np.ndarray:
        u = [y[i][col] - (y[i][0] * m0 + y[i][1] * m1 + y[i][2] * m2) for i in range(n)]
        out = [None] * n
        for k in range(n - 1, -1, -1):
            acc = u[k]
            for j in range(k + 1, n):
                acc = acc - hl[j][k] * out[j]
            out[k] = acc * inv[k]
        return np.stack(out)

    dq = back(3, lam0, lam1, lam2)
    lam_new = np.stack([lam0, lam1, lam2])
    bad |= ~(np.all(np.isfinite(dq), axis=0) & np.all(np.isfinite(lam_new), axis=0))
    q_s = None
    if n_rhs == 5:
        m0, m1, m2, _ = _sym3_solve(
            s00, s01, s02, s11, s12, s22, dot(0, 4) - t0, dot(1, 4) - t1, dot(2, 4) - t2
        )
        q_s = back(4, m0, m1, m2)
    return dq, lam_new, bad, q_s


def _hessian(
    robot: Robot, axes: list, jac: np.ndarray, hd: np.ndarray, lam: np.ndarray
) -> np.ndarray:
    """Lagrangian Hessian H_f + sum_k lam_k d2p_k/dq2 as an (n, n, N) array
    (for the fallback and the tests)."""
    n, npts = hd.shape
    h = np.zeros((n, n, npts))
    for a, jt in enumerate(robot.joints):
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


def _newton(
    robot: Robot,
    crit: Criterion,
    q: np.ndarray,
    lam: np.ndarray | None,
    x: np.ndarray,
    *,
    max_iter: int = IK_NEWTON_MAX_ITER,
    want_sigma: bool = False,
    tangent: np.ndarray | None = None,
    targets: tuple[float, float] = (IK_NEWTON_POSITION_TARGET, IK_NEWTON_OPTIMALITY_TARGET),
) -> _Newton:
    """Newton on the KKT system for points q (n, N) -> targets x (3, N).

    ``lam`` (3, N) is the multiplier guess (None: least squares at q).
    A point is ok when both residuals meet the targets, or after the last
    iteration when they meet the acceptance tolerances. With ``tangent``
    (3, N) = dx/ds the result also holds q_s, the sensitivity of the optimum,
    solved with the factors of the last step taken within _SENS_RESIDUAL of
    the solution (or of an extra factorization at the solution).
    """
    n, npts = q.shape
    out_q = np.array(q, dtype=float, copy=True)
    out_l = np.zeros((3, npts)) if lam is None else np.array(lam, dtype=float, copy=True)
    pos = np.full(npts, np.inf)
    opt = np.full(npts, np.inf)
    iters = np.zeros(npts, dtype=np.int64)
    ok = np.zeros(npts, dtype=bool)
    sigma = np.full(npts, np.nan) if want_sigma else None
    q_s = None if tangent is None else np.full((n, npts), np.nan)
    ta = tangent
    inv_r_col = (1.0 / crit.r)[:, None]
    lo_col, hi_col = crit.lo[:, None], crit.hi[:, None]
    act = np.arange(npts)
    qa = out_q
    la = out_l
    xa = x
    need_lsq = lam is None
    trig = None
    dead = None  # points whose KKT step was not finite
    for it in range(max_iter + 1):
        na = act.size
        ch = chain(robot, qa, full=False, trig=trig)
        jac = _jac_array(robot, ch, na)
        res = np.empty((3, na))
        for k in range(3):
            np.subtract(ch.tip[k], xa[k], out=res[k])
        g, hd = crit.terms(qa)
        if need_lsq:
            la = _lsq_multiplier(jac, g)
            need_lsq = False
        if dead is not None:
            dead_a = dead[act]
        else:
            dead_a = None
        o = None
        for j in range(n):
            gl = np.abs(g[j] + jac[j, 0] * la[0] + jac[j, 1] * la[1] + jac[j, 2] * la[2])
            gl *= crit.r[j]
            o = gl if o is None else np.maximum(o, gl)
        p = np.sqrt(res[0] * res[0] + res[1] * res[1] + res[2] * res[2])
        with np.errstate(invalid="ignore"):
            conv = (p <= targets[0]) & (o <= targets[1])
        broken = ~(np.isfinite(p) & np.isfinite(o))
        if dead_a is not None:
            broken |= dead_a
        conv &= ~broken
        last = it == max_iter
        fin = np.ones(na, dtype=bool) if last else (conv | broken)
        n_fin = int(np.count_nonzero(fin))
        if n_fin:
            whole = n_fin == na
            ids = act if whole else act[fin]
            sel = slice(None) if whole else fin
            out_q[:, ids] = qa[:, sel]
            out_l[:, ids] = la[:, sel]
            pos[ids], opt[ids] = p[sel], o[sel]
            iters[ids] = it
            with np.errstate(invalid="ignore"):
                ok[ids] = (
                    conv[sel] | ((p[sel] <= IK_POSITION_TOL) & (o[sel] <= IK_OPTIMALITY_TOL))
                ) & ~broken[sel]
            if want_sigma:
                sigma[ids] = sigma_min(
                    jac if whole else jac[:, :, fin], IK_SINGULAR_SIGMA_REL * crit.reach
                )
            if whole:
                break
            keep = ~fin
            act = act[keep]
            qa, la, xa = qa[:, keep], la[:, keep], xa[:, keep]
            jac, g, hd, res = jac[:, :, keep], g[:, keep], hd[:, keep], res[:, keep]
            p, o = p[keep], o[keep]
            ta = None if ta is None else ta[:, keep]
            axes = [tuple(c if np.ndim(c) == 0 else c[keep] for c in z) for z in ch.axes]
            trig = [None if cs is None else (cs[0][keep], cs[1][keep]) for cs in ch.trig]
        else:
            axes = ch.axes
            trig = ch.trig
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            # a singular KKT system gives inf/NaN rows here; they are caught as bad
            dq, lnew, bad, qs_step = _kkt_newton_step(robot, axes, jac, hd, g, la, res, ta)
        if bad.any():
            # Not positive definite even augmented (a saddle of the criterion, or
            # a singular J): the full system by pseudo-inverse.
            b = np.nonzero(bad)[0]
            ab = [tuple(c if np.ndim(c) == 0 else c[b] for c in z) for z in axes]
            hb = _hessian(robot, ab, jac[:, :, b], hd[:, b], la[:, b])
            dq[:, b], lnew[:, b] = _kkt_full(hb, jac[:, :, b], g[:, b], res[:, b])
            if qs_step is not None:
                qs_step[:, b] = _kkt_full(hb, jac[:, :, b], np.zeros_like(g[:, b]), -ta[:, b])[0]
        finite = np.all(np.isfinite(dq), axis=0) & np.all(np.isfinite(lnew), axis=0)
        if not finite.all():
            # No usable step (a singular KKT system): the point fails.
            if dead is None:
                dead = np.zeros(npts, dtype=bool)
            dead[act[~finite]] = True
            dq[:, ~finite] = 0.0
            lnew[:, ~finite] = la[:, ~finite]
        if qs_step is not None:
            near = (p <= _SENS_RESIDUAL) & (o <= _SENS_RESIDUAL)
            if near.any():
                q_s[:, act[near]] = qs_step[:, near]
        # Step control: a bounded move per iteration, and never more than 90 %
        # of the way to a limit (fraction to the boundary).
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.max(np.abs(dq) * inv_r_col, axis=0)
            toward = np.maximum(-dq / (qa - lo_col), dq / (hi_col - qa))
            ratio = np.max(toward, axis=0)
        alpha = np.minimum(
            1.0,
            np.minimum(
                2.0 * IK_MAX_STEP_FRACTION / np.maximum(frac, 1e-300),
                0.9 / np.maximum(ratio, 1e-300),
            ),
        )
        if np.all(alpha == 1.0):
            step = dq
            la = lnew
        else:
            step = alpha * dq
            la = la + alpha * (lnew - la)
        qa = qa + step
        trig = _advance_trig(trig, step)
    if q_s is not None:
        miss = np.nonzero(np.isnan(q_s[0]))[0]
        if miss.size:
            q_s[:, miss] = _sensitivity(
                robot, crit, out_q[:, miss], out_l[:, miss], tangent[:, miss]
            )
    return _Newton(out_q, out_l, pos, opt, iters, ok, sigma, q_s)


def _advance_trig(trig: list, step: np.ndarray) -> list:
    """(cos, sin) of theta + step from those of theta, by the addition
    formulas with Taylor series of the step: exact to round-off for
    |step| <= _TRIG_STEP (truncation < 1e-20); joints with a larger step
    anywhere are left to be recomputed (None)."""
    out = []
    for j, cs in enumerate(trig):
        if cs is None:
            out.append(None)
            continue
        d = step[j]
        if np.max(np.abs(d)) > _TRIG_STEP:
            out.append(None)
            continue
        d2 = d * d
        cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0))
        sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)))
        c, s = cs
        out.append((c * cd - s * sd, s * cd + c * sd))
    return out


def _sensitivity(robot, crit, q, lam, tangent) -> np.ndarray:
    """dq/ds of the optimum at (q, lam) (n, N) for dx/ds = tangent (3, N):
    [H J^T; J 0] [q_s; lam_s] = [0; tangent]."""
    ch = chain(robot, q, full=False)
    jac = _jac_array(robot, ch, q.shape[1])
    g, hd = crit.terms(q)
    zero = np.zeros((3, q.shape[1]))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        _, _, bad, qs = _kkt_newton_step(robot, ch.axes, jac, hd, g, lam, zero, tangent)
    if bad.any():
        b = np.nonzero(bad)[0]
        ab = [tuple(c if np.ndim(c) == 0 else c[b] for c in z) for z in ch.axes]
        hb = _hessian(robot, ab, jac[:, :, b], hd[:, b], lam[:, b])
        qs[:, b] = _kkt_full(hb, jac[:, :, b], np.zeros_like(g[:, b]), -tangent[:, b])[0]
    return qs


def _newton_blocks(robot, crit, q, lam, x, **kw) -> _Newton:
    """:func:`_newton` over blocks of at most _BLOCK points."""
    npts = q.shape[1]
    if npts <= _BLOCK:
        return _newton(robot, crit, q, lam, x, **kw)
    parts = []
    tangent = kw.pop("tangent", None)
    for a in range(0, npts, _BLOCK):
        sl = slice(a, min(a + _BLOCK, npts))
        tg = None if tangent is None else tangent[:, sl]
        parts.append(
            _newton(
                robot,
                crit,
                q[:, sl],
                None if lam is None else lam[:, sl],
                x[:, sl],
                tangent=tg,
                **kw,
            )
        )
    sig = None if parts[0].sigma is None else np.concatenate([p.sigma for p in parts])
    qs = None if parts[0].q_s is None else np.concatenate([p.q_s for p in parts], axis=1)
    return _Newton(
        np.concatenate([p.q for p in parts], axis=1),
        np.concatenate([p.lam for p in parts], axis=1),
        np.concatenate([p.pos for p in parts]),
        np.concatenate([p.opt for p in parts]),
        np.concatenate([p.iters for p in parts]),
        np.concatenate([p.ok for p in parts]),
        sig,
        qs,
    )


# --------------------------------------------------------------------------
# Continuation


def _step_ok(crit: Criterion, q_new: np.ndarray, q_old: np.ndarray) -> np.ndarray:
    return np.max(np.abs(q_new - q_old) / crit.r[:, None], axis=0) <= IK_MAX_STEP_FRACTION


def _substeps(robot, crit, q0, l0, x0, x1):
    """Move lanes from (q0, l0) at x0 to x1 in 2, 4, ... 64 straight sub-steps.

    All (n|3, C). Returns q, lam, ok (C,), iterations (C,).
    """
    nl = q0.shape[1]
    q_out, l_out = q0.copy(), l0.copy()
    ok = np.zeros(nl, dtype=bool)
    iters = np.zeros(nl, dtype=np.int64)
    todo = np.arange(nl)
    # Lanes that failed at the very end of the last level: failing at the end
    # twice in a row means the endpoint itself cannot be reached; stop there.
    end_fail = np.zeros(nl, dtype=bool)
    for level in range(1, _SUBSTEP_LEVELS + 1):
        if todo.size == 0:
            break
        k = 2**level
        qc, lc = q0[:, todo], l0[:, todo]
        alive = np.ones(todo.size, dtype=bool)
        at_end = np.zeros(todo.size, dtype=bool)
        it_max = np.zeros(todo.size, dtype=np.int64)
        q_prev = None
        for m in range(1, k + 1):
            sel = np.nonzero(alive)[0]
            if sel.size == 0:
                break
            xt = x0[:, todo[sel]] + (m / k) * (x1[:, todo[sel]] - x0[:, todo[sel]])
            guess = (
                qc[:, sel]
                if q_prev is None
                else np.clip(
                    2.0 * qc[:, sel] - q_prev[:, sel],
                    crit.lo[:, None] + 1e-3 * crit.r[:, None],
                    crit.hi[:, None] - 1e-3 * crit.r[:, None],
                )
            )
            nw = _newton(robot, crit, guess, lc[:, sel], xt, max_iter=_SUBSTEP_NEWTON_ITER)
            good = nw.ok & _step_ok(crit, nw.q, qc[:, sel])
            q_prev = qc.copy()
            qc[:, sel], lc[:, sel] = nw.q, nw.lam
            it_max[sel] = np.maximum(it_max[sel], nw.iters)
            alive[sel[~good]] = False
            if m == k:
                at_end[sel[~good]] = True
        done = alive
        ids = todo[done]
        q_out[:, ids], l_out[:, ids] = qc[:, done], lc[:, done]
        ok[ids] = True
        iters[ids] = it_max[done]
        give_up = ~done & at_end & end_fail[todo]
        end_fail[todo] = at_end
        todo = todo[~done & ~give_up]
    return q_out, l_out, ok, iters


def _track(robot, crit, q0, l0, x0, targets):
    """Continuation of lanes through ``targets``.

    Parameters
    ----------
    q0 (n, C), l0 (3, C) : the optimum at x0 (3, C) for each lane
    targets : (T, 3, C) successive points of each lane

    Returns
    -------
    q (T, n, C), lam (T, 3, C) : the tracked optima (NaN after a failure)
    fail : (C,) int, the first failed step (T where none failed)
    iters : (C,) int, the most Newton iterations of any step
    """
    n, nl = q0.shape
    n_steps = targets.shape[0]
    qs = np.full((n_steps, n, nl), np.nan)
    ls = np.full((n_steps, 3, nl), np.nan)
    fail = np.full(nl, n_steps, dtype=np.int64)
    iters = np.zeros(nl, dtype=np.int64)
    q_cur, l_cur, x_cur = q0.copy(), l0.copy(), x0.copy()
    q_old = None  # the state before q_cur, and the one before that (q_old2)
    q_old2 = None
    dx_old = None  # path length of the step into q_cur, and of the one before
    dx_old2 = None
    alive = np.arange(nl)
    lo_in = crit.lo[:, None] + 1e-3 * crit.r[:, None]
    hi_in = crit.hi[:, None] - 1e-3 * crit.r[:, None]
    for t in range(n_steps):
        if alive.size == 0:
            break
        xt = targets[t][:, alive]
        qa, la, xa = q_cur[:, alive], l_cur[:, alive], x_cur[:, alive]
        dx = np.sqrt(np.sum((xt - xa) ** 2, axis=0))
        if q_old is not None:
            # Extrapolate in path length through the last two (or three) states.
            h1 = dx_old[alive]
            with np.errstate(divide="ignore", invalid="ignore"):
                if q_old2 is not None:
                    h2 = dx_old2[alive]
                    # Lagrange through (-h1-h2, q2), (-h1, q1), (0, q0) at +dx.
                    w0 = (dx + h1) * (dx + h1 + h2) / (h1 * (h1 + h2))
                    w1 = -dx * (dx + h1 + h2) / (h1 * h2)
                    w2 = dx * (dx + h1) / (h2 * (h1 + h2))
                    guess = w0 * qa + w1 * q_old[:, alive] + w2 * q_old2[:, alive]
                    lin = (h2 <= 0) | (h1 <= 0) | (dx > 2 * h1)
                else:
                    lin = np.ones(alive.size, dtype=bool)
                    guess = qa
                ratio = np.clip(np.where(h1 > 0, dx / h1, 0.0), 0.0, 2.0)
                guess = np.where(lin, qa + ratio * (qa - q_old[:, alive]), guess)
            guess = np.clip(guess, lo_in, hi_in)
            guess = np.where(np.isfinite(guess), guess, qa)
        else:
            guess = qa
        nw = _newton(robot, crit, guess, la, xt)
        good = nw.ok & _step_ok(crit, nw.q, qa)
        qn, ln, itn = nw.q, nw.lam, nw.iters
        if not good.all():
            b = np.nonzero(~good)[0]
            qb, lb, okb, itb = _substeps(robot, crit, qa[:, b], la[:, b], xa[:, b], xt[:, b])
            qn[:, b], ln[:, b], itn[b] = qb, lb, itb
            good[b] = okb
        q_prev_full = q_cur.copy()
        q_prev2_full = q_old
        dx_prev2_full = dx_old
        dx_prev_full = np.zeros(nl) if dx_old is None else dx_old.copy()
        ids = alive[good]
        q_cur[:, ids], l_cur[:, ids], x_cur[:, ids] = qn[:, good], ln[:, good], xt[:, good]
        qs[t][:, ids], ls[t][:, ids] = qn[:, good], ln[:, good]
        iters[ids] = np.maximum(iters[ids], itn[good])
        dx_prev_full[ids] = dx[good]
        fail[alive[~good]] = t
        alive = ids
        q_old, dx_old = q_prev_full, dx_prev_full
        q_old2, dx_old2 = q_prev2_full, dx_prev2_full
    return qs, ls, fail, iters


def _home_optimum(robot, crit):
    """The criterion's optimum at the home pose, from home (usually home)."""
    h = crit.home[:, None].copy()
    x_h = tool_positions(robot, crit.home[None, :])[0]
    nw = _newton(robot, crit, h, None, x_h[:, None])
    if not nw.ok[0]:
        raise InfeasibleError(
            f"the criterion has no regular optimum at the home pose (position residual {nw.pos[0]:.3g} m)",
            expected="a home configuration away from singularities",
        )
    return nw.q[:, 0], nw.lam[:, 0], x_h


def _from_home(robot, crit, qh, lh, xh, goals):
    """Straight-line continuation from the home pose to each goal (3, C)."""
    nl = goals.shape[1]
    dist = np.sqrt(np.sum((goals - xh[:, None]) ** 2, axis=0))
    n_steps = max(1, math.ceil(float(np.max(dist, initial=0.0)) / IK_HOMOTOPY_STEP))
    frac = np.arange(1, n_steps + 1) / n_steps
    targets = xh[None, :, None] + frac[:, None, None] * (goals - xh[:, None])[None, :, :]
    q0 = np.repeat(qh[:, None], nl, axis=1)
    l0 = np.repeat(lh[:, None], nl, axis=1)
    x0 = np.repeat(xh[:, None], nl, axis=1)
    qs, ls, fail, iters = _track(robot, crit, q0, l0, x0, targets)
    ok = fail == n_steps
    return qs, ls, ok, fail, targets, iters


# --------------------------------------------------------------------------
# Splines on the grid (C2 cubic, clamped with 4-point end slopes)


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
    m_pts = s.size
    if m_pts == 1:
        return np.zeros_like(y)
    if m_pts == 2:
        return np.repeat((y[1] - y[0])[None, :] / (s[1] - s[0]), 2, axis=0)
    h = np.diff(s)
    delta = np.diff(y, axis=0) / h[:, None]
    m0 = _end_slope(s, y)
    m1 = _end_slope(-s[::-1], y[::-1]) * -1.0
    ab = np.zeros((3, m_pts))
    rhs = np.empty_like(y)
    ab[1, 0] = ab[1, -1] = 1.0
    rhs[0], rhs[-1] = m0, m1
    # h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i d_{i-1} + h_{i-1} d_i)
    ab[1, 1:-1] = 2.0 * (h[:-1] + h[1:])
    ab[2, :-2] = h[1:]  # sub-diagonal: coefficient of m_{i-1} in row i
    ab[0, 2:] = h[:-1]  # super-diagonal: coefficient of m_{i+1} in row i
    rhs[1:-1] = 3.0 * (h[1:, None] * delta[:-1] + h[:-1, None] * delta[1:])
    return solve_banded((1, 1), ab, rhs, check_finite=False)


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


# --------------------------------------------------------------------------
# The public API


@dataclass(frozen=True, kw_only=True, eq=False)
class JointPath:
    """Joints along a path (the IK criterion's optimum at every grid point).

    Attributes
    ----------
    s : (M,) [m] the path's arc-length grid
    q : (M, n) [rad or m] joints at the grid points
    q_s : (M, n) [rad/m or m/m] dq/ds, the exact sensitivity of the optimum
    q_ss : (M, n) [rad/m^2 or 1/m] d2q/ds2, slope of the C2 spline through q_s
    residual : float [m] max position residual |p(q) - x| over the grid
    iterations : int, the most Newton iterations any point's final solve took
    start_distance : float [m] distance from the home pose to the first point
    optimality : float, max optimality residual (range-normalized units)
    """

    s: np.ndarray
    q: np.ndarray
    q_s: np.ndarray
    q_ss: np.ndarray
    residual: float
    iterations: int
    start_distance: float
    optimality: float = 0.0

    def __post_init__(self) -> None:
        m_pts = np.shape(self.s)[0] if np.ndim(self.s) == 1 else -1
        if m_pts < 1:
            raise InputError(
                f"JointPath s has shape {np.shape(self.s)}", expected="(M,) with M >= 1"
            )
        for name in ("q", "q_s", "q_ss"):
            shape = np.shape(getattr(self, name))
            if len(shape) != 2 or shape[0] != m_pts or shape != np.shape(self.q):
                raise InputError(
                    f"JointPath {name} has shape {shape}", expected=f"({m_pts}, n) like q"
                )
        for name in ("s", "q", "q_s", "q_ss"):
            arr = np.asarray(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)


def _validate_path(s, positions) -> tuple[np.ndarray, np.ndarray]:
    s = np.asarray(s, dtype=float)
    x = np.asarray(positions, dtype=float)
    if s.ndim != 1 or s.size < 1:
        raise InputError(f"path grid s has shape {s.shape}", expected="(M,) with M >= 1")
    if x.shape != (s.size, 3):
        raise InputError(f"path positions have shape {x.shape}", expected=f"({s.size}, 3)")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(x))):
        raise InputError("the path has non-finite values", expected="finite s and positions")
    if s.size > 1 and not np.all(np.diff(s) > 0):
        k = int(np.argmin(np.diff(s)))
        raise InputError(
            f"path grid s is not strictly increasing at index {k + 1}",
            expected="increasing arc length",
        )
    return s, x


def _fmt_mm(x) -> str:
    return "(" + ", ".join(f"{1e3 * v:.3f}" for v in x) + ") mm"


def _closest_reach(robot, crit, q0: np.ndarray, x: np.ndarray) -> tuple[float, np.ndarray]:
    """Least distance [m] from x to the tool point reachable from q0 within the
    limits, and its joints: projected Levenberg-Marquardt with adaptive
    damping (a local minimum; used only to diagnose a failure)."""
    lo = crit.lo + 1e-9 * crit.r
    hi = crit.hi - 1e-9 * crit.r
    q = np.clip(np.array(q0, dtype=float), lo, hi)

    def err(qv):
        ch = chain(robot, qv[:, None], full=False)
        tip = np.array([float(np.asarray(c).reshape(-1)[0]) for c in ch.tip])
        return x - tip, _jac_array(robot, ch, 1)[:, :, 0].T  # (3,), (3, n)

    e, jac = err(q)
    d = float(np.linalg.norm(e))
    nu = 1e-3 * float(np.max(np.sum(jac * jac, axis=0)))
    for _ in range(_LM_ITERATIONS):
        a = jac.T @ jac + nu * np.eye(robot.n)
        q_try = np.clip(q + np.linalg.solve(a, jac.T @ e), lo, hi)
        e_try, jac_try = err(q_try)
        d_try = float(np.linalg.norm(e_try))
        if d_try < d:
            moved = np.max(np.abs(q_try - q) / crit.r)
            q, e, jac, d = q_try, e_try, jac_try, d_try
            nu = max(nu / 3.0, 1e-30)
            if d < 1e-13 or moved < 1e-15:
                break
        else:
            nu *= 4.0
            if nu > 1e30:
                break
    return d, q


def _unreachable(
    robot, crit, s, x, i: int, q_good: np.ndarray, sigma_tol: float
) -> InfeasibleError:
    """The error for grid point i, diagnosed from the last good joints."""
    miss, qm = _closest_reach(robot, crit, q_good, x[i])
    where = f"point {i} (s = {s[i]:.6g} m, at {_fmt_mm(x[i])})"
    at_limit = np.nonzero((qm - crit.lo < 1e-6 * crit.r) | (crit.hi - qm < 1e-6 * crit.r))[0]
    limit_note = ""
    if at_limit.size:
        limit_note = " (joint " + ", ".join(str(j + 1) for j in at_limit) + " at its limit)"
    if miss > 1e3 * IK_POSITION_TOL or at_limit.size:
        return InfeasibleError(
            f"{where} is out of reach: missed by {1e3 * miss:.3f} mm within the joint limits{limit_note}",
            expected="a path inside the workspace, reachable continuously from home within the joint limits",
        )
    ch = chain(robot, qm[:, None])
    sig = float(sigma_min(_jac_array(robot, ch, 1))[0])
    if sig < 1e3 * sigma_tol:
        return InfeasibleError(
            f"{where} is singular: the position Jacobian's smallest singular value there is {sig:.3g} m/rad, "
            f"the joint path cannot follow it (missed by {1e3 * miss:.3f} mm on the tracked branch)",
            expected="a path that keeps away from singular configurations",
        )
    return InfeasibleError(
        f"{where} is not reachable continuously from home within the joint limits "
        f"(missed by {1e3 * miss:.3f} mm on the tracked branch: reaching it needs a jump to another branch)",
        expected="a path reachable continuously from home within the joint limits",
    )


def _pick_skeleton(s: np.ndarray) -> np.ndarray:
    m_pts = s.size
    if m_pts <= 2:
        return np.arange(m_pts)
    ds = float(np.median(np.diff(s)))
    stride = max(1, int(round(IK_SKELETON_STEP / ds))) if ds > 0 else 1
    idx = np.arange(0, m_pts, stride)
    if idx[-1] != m_pts - 1:
        idx = np.append(idx, m_pts - 1)
    return idx


def solve_path(robot: Robot, s, positions) -> JointPath:
    """Joints along a path by continuation of the IK criterion's optimum from home.

    Parameters
    ----------
    robot : Robot
    s : (M,) [m] strictly increasing arc length of the grid (spacing ~1 mm)
    positions : (M, 3) [m] tool-point positions at s

    Returns
    -------
    JointPath
        q (M, n) with q_s, q_ss; every point meets IK_POSITION_TOL and
        IK_OPTIMALITY_TOL, every joint stays strictly inside its limits.

    Raises
    ------
    InfeasibleError
        A point is out of reach, not reachable continuously from home within
        the limits, or singular; the message names the first such point
        (index, s, position in mm) and by how far it is missed (mm).
    InputError
        Malformed s or positions.
    """
    s, x = _validate_path(s, positions)
    crit = Criterion.of(robot)
    n = robot.n
    m_pts = s.size
    sigma_tol = IK_SINGULAR_SIGMA_REL * crit.reach
    qh, lh, xh = _home_optimum(robot, crit)
    start_distance = float(np.linalg.norm(x[0] - xh))

    skel = _pick_skeleton(s)
    k_pts = skel.size
    xs = x[skel].T  # (3, K)
    steps = k_pts - 1
    if steps <= IK_SINGLE_LANE_STEPS:
        lane_len, n_lanes = max(steps, 0), 1
    else:
        lane_len = IK_LANE_STEPS
        n_lanes = math.ceil(steps / lane_len)
    starts = np.arange(n_lanes) * lane_len  # skeleton index of each lane start
    # Step targets per lane, padded with the last point.
    tgt_idx = np.minimum(starts[None, :] + np.arange(1, lane_len + 1)[:, None], k_pts - 1)  # (L, C)
    targets = xs[:, tgt_idx].transpose(1, 0, 2)  # (L, 3, C)

    # Lane starts: continuation from home along straight lines.
    qs_h, ls_h, ok_st, fail_st, tg_h, it_h = _from_home(robot, crit, qh, lh, xh, xs[:, starts])
    if not ok_st[0]:
        raise _approach_error(
            robot, crit, s, x, qh, xh, qs_h[:, :, 0], tg_h[:, :, 0], int(fail_st[0]), sigma_tol
        )
    q_st, l_st = qs_h[-1], ls_h[-1]

    def sweep(lanes: np.ndarray):
        return _track(
            robot, crit, q_st[:, lanes], l_st[:, lanes], xs[:, starts[lanes]], targets[:, :, lanes]
        )

    have = ok_st.copy()  # lanes with a start
    qs_l = np.full((lane_len, n, n_lanes), np.nan)
    ls_l = np.full((lane_len, 3, n_lanes), np.nan)
    fail_l = np.zeros(n_lanes, dtype=np.int64)
    iters_l = np.zeros(n_lanes, dtype=np.int64)
    todo = np.nonzero(have)[0] if lane_len else np.zeros(0, dtype=np.int64)
    while lane_len:
        if todo.size:
            qq, ll, ff, ii = sweep(todo)
            qs_l[:, :, todo], ls_l[:, :, todo], fail_l[todo], iters_l[todo] = qq, ll, ff, ii
        good = have & (fail_l == lane_len)  # tracked to its end from its start
        end_q = qs_l[-1]  # (n, C)
        cons = np.zeros(n_lanes, dtype=bool)  # start agrees with the predecessor's end
        if n_lanes > 1:
            with np.errstate(invalid="ignore"):
                diff = np.max(np.abs(end_q[:, :-1] - q_st[:, 1:]) / crit.r[:, None], axis=0)
            cons[1:] = good[:-1] & have[1:] & (diff <= IK_CONSISTENCY_TOL)
        # cert[c]: lane c starts on the continuation from home along the path.
        cert = np.concatenate([[True], np.logical_and.accumulate(good[:-1] & cons[1:])])
        done = cert & good
        if done.all():
            break
        c0 = int(np.argmin(done))
        if cert[c0]:
            # A lane with a certified start failed: the path fails in it.
            t = int(fail_l[c0])
            k_fail = int(tgt_idx[t, c0])
            k_good = int(starts[c0]) if t == 0 else int(tgt_idx[t - 1, c0])
            q_good = q_st[:, c0] if t == 0 else qs_l[t - 1, :, c0]
            l_good = l_st[:, c0] if t == 0 else ls_l[t - 1, :, c0]
            raise _first_failure(
                robot, crit, s, x, skel[k_good], skel[k_fail], q_good, l_good, sigma_tol
            )
        # Re-sweep every lane from c0 on whose predecessor is good but whose
        # start disagrees (or is missing): it starts at the predecessor's end.
        redo = np.nonzero(np.concatenate([[False], good[:-1] & ~cons[1:]]))[0]
        redo = redo[redo >= c0]
        q_st[:, redo] = end_q[:, redo - 1]
        l_st[:, redo] = ls_l[-1][:, redo - 1]
        have[redo] = True
        todo = redo
    # Skeleton joints in order.
    q_sk = np.empty((n, k_pts))
    l_sk = np.empty((3, k_pts))
    q_sk[:, 0], l_sk[:, 0] = q_st[:, 0], l_st[:, 0]
    if lane_len:
        valid = tgt_idx <= k_pts - 1
        q_sk[:, tgt_idx[valid]] = qs_l.transpose(1, 0, 2)[:, valid]
        l_sk[:, tgt_idx[valid]] = ls_l.transpose(1, 0, 2)[:, valid]
    iterations = int(max(np.max(iters_l, initial=0), np.max(it_h, initial=0)))

    # Fine grid: interpolate between skeleton points, polish by Newton.
    tangent = (spline_slopes(s, x) if m_pts > 1 else np.zeros((1, 3))).T  # (3, M) dx/ds
    q_all = np.empty((n, m_pts))
    qs_all = np.empty((n, m_pts))
    l_all = np.empty((3, m_pts))
    q_all[:, skel], l_all[:, skel] = q_sk, l_sk
    pos_all = np.zeros(m_pts)
    opt_all = np.zeros(m_pts)
    sig_all = np.full(m_pts, np.inf)
    fine = np.ones(m_pts, dtype=bool)
    fine[skel] = False
    fine_idx = np.nonzero(fine)[0]
    # Skeleton points: residuals, sigma and the exact q_s (converged already).
    nw = _newton_blocks(
        robot, crit, q_sk, l_sk, xs, want_sigma=True, max_iter=2, tangent=tangent[:, skel]
    )
    if not nw.ok.all():  # pragma: no cover - skeleton points were converged
        i = int(skel[np.argmin(nw.ok)])
        raise _unreachable(robot, crit, s, x, i, q_all[:, max(i - 1, 0)], sigma_tol)
    q_sk = nw.q
    q_all[:, skel], qs_all[:, skel], pos_all[skel], opt_all[skel], sig_all[skel] = (
        q_sk,
        nw.q_s,
        nw.pos,
        nw.opt,
        nw.sigma,
    )
    if fine_idx.size:
        # Cubic Hermite with the exact slopes (error h^4 |q^(4)| / 384); lam by a spline.
        gq = hermite(s[skel], q_sk.T, nw.q_s.T, s[fine_idx]).T
        gq = np.clip(
            gq, crit.lo[:, None] + 1e-6 * crit.r[:, None], crit.hi[:, None] - 1e-6 * crit.r[:, None]
        )
        gl = hermite(s[skel], l_sk.T, spline_slopes(s[skel], l_sk.T), s[fine_idx]).T
        nw = _newton_blocks(
            robot, crit, gq, gl, x[fine_idx].T, want_sigma=True, tangent=tangent[:, fine_idx]
        )
        jump = np.max(np.abs(nw.q - gq) / crit.r[:, None], axis=0)
        bad = ~nw.ok | (jump > IK_POLISH_JUMP_TOL)
        q_all[:, fine_idx], l_all[:, fine_idx], qs_all[:, fine_idx] = nw.q, nw.lam, nw.q_s
        pos_all[fine_idx], opt_all[fine_idx], sig_all[fine_idx] = nw.pos, nw.opt, nw.sigma
        iterations = max(iterations, int(np.max(nw.iters, initial=0)))
        if bad.any():
            _refine_segments(
                robot,
                crit,
                s,
                x,
                skel,
                tangent,
                q_all,
                qs_all,
                l_all,
                pos_all,
                opt_all,
                sig_all,
                fine_idx[bad],
                sigma_tol,
            )

    q = np.ascontiguousarray(q_all.T)
    _final_checks(robot, crit, s, x, q, sig_all, sigma_tol)
    q_s = np.ascontiguousarray(qs_all.T)
    q_ss = spline_slopes(s, q_s) if m_pts > 1 else np.zeros_like(q)
    return JointPath(
        s=s,
        q=q,
        q_s=q_s,
        q_ss=q_ss,
        residual=float(np.max(pos_all)),
        iterations=iterations,
        start_distance=start_distance,
        optimality=float(np.max(opt_all)),
    )


def _approach_error(
    robot, crit, s, x, qh, xh, qs, targets, step: int, sigma_tol
) -> InfeasibleError:
    """The error when the straight approach from the home pose to point 0 fails
    at ``step`` (qs (T, n), targets (T, 3) of that approach)."""
    q_good = qh if step == 0 else qs[step - 1]
    err = _unreachable(robot, crit, s, x, 0, q_good, sigma_tol)
    along = float(np.linalg.norm(targets[step] - xh))
    return InfeasibleError(
        f"{err.what}; the straight approach from the home pose at {_fmt_mm(xh)} to it fails "
        f"{1e3 * along:.3f} mm along its {1e3 * float(np.linalg.norm(x[0] - xh)):.3f} mm",
        expected=err.expected,
    )


def _first_failure(
    robot, crit, s, x, i_good: int, i_fail: int, q_good, l_good, sigma_tol
) -> InfeasibleError:
    """Track the grid points from i_good to i_fail one by one to name the
    first failing point, and diagnose it."""
    idx = np.arange(i_good + 1, i_fail + 1)
    tg = x[idx][:, :, None]  # (T, 3, 1)
    qs, _, fail, _ = _track(robot, crit, q_good[:, None], l_good[:, None], x[i_good][:, None], tg)
    t = int(fail[0])
    if t >= idx.size:  # fine steps succeeded where the skeleton step failed: step further
        t = idx.size - 1
    q_last = q_good if t == 0 else qs[t - 1, :, 0]
    return _unreachable(robot, crit, s, x, int(idx[t]), q_last, sigma_tol)


def _refine_segments(
    robot,
    crit,
    s,
    x,
    skel,
    tangent,
    q_all,
    qs_all,
    l_all,
    pos_all,
    opt_all,
    sig_all,
    bad_idx,
    sigma_tol,
):
    """Re-solve the skeleton segments holding bad fine points by sequential
    continuation over their grid points (vectorized across segments)."""
    seg = np.unique(np.searchsorted(skel, bad_idx, side="right") - 1)
    a, b = skel[seg], skel[seg + 1]
    length = int(np.max(b - a))
    steps = np.minimum(a[None, :] + np.arange(1, length + 1)[:, None], b[None, :])  # (T, G)
    qs, ls, fail, _ = _track(
        robot, crit, q_all[:, a], l_all[:, a], x[a].T, x[steps].transpose(0, 2, 1)
    )
    if np.any(fail < length):
        g = int(np.argmin(np.where(fail < length, a, np.iinfo(np.int64).max)))
        t = int(fail[g])
        q_last = q_all[:, a[g]] if t == 0 else qs[t - 1, :, g]
        raise _unreachable(robot, crit, s, x, int(steps[t, g]), q_last, sigma_tol)
    inner = steps < b[None, :]
    idx = steps[inner]
    q_all[:, idx] = qs.transpose(1, 0, 2)[:, inner]
    l_all[:, idx] = ls.transpose(1, 0, 2)[:, inner]
    nw = _newton_blocks(
        robot,
        crit,
        q_all[:, idx],
        l_all[:, idx],
        x[idx].T,
        want_sigma=True,
        max_iter=2,
        tangent=tangent[:, idx],
    )
    q_all[:, idx], pos_all[idx], opt_all[idx], sig_all[idx], qs_all[:, idx] = (
        nw.q,
        nw.pos,
        nw.opt,
        nw.sigma,
        nw.q_s,
    )


def _final_checks(robot, crit, s, x, q, sig, sigma_tol) -> None:
    """Singularity, continuity and limits of the assembled joint path (M, n)."""
    low = np.nonzero(sig < sigma_tol)[0]
    if low.size:
        i = int(low[0])
        raise InfeasibleError(
            f"point {i} (s = {s[i]:.6g} m, at {_fmt_mm(x[i])}) is singular: the position Jacobian's "
            f"smallest singular value is {sig[i]:.3g} m/rad (below {sigma_tol:.3g})",
            expected="a path that keeps away from singular configurations",
        )
    if q.shape[0] > 1:
        jump = np.max(np.abs(np.diff(q, axis=0)) / crit.r, axis=1)
        k = np.nonzero(jump > IK_MAX_STEP_FRACTION)[0]
        if k.size:
            i = int(k[0]) + 1
            raise InfeasibleError(
                f"point {i} (s = {s[i]:.6g} m, at {_fmt_mm(x[i])}): the joint path jumps by "
                f"{100 * jump[i - 1]:.2f} % of a joint range between neighbouring grid points",
                expected="a path the joints can follow continuously (away from singularities)",
            )
    outside = (q <= crit.lo) | (q >= crit.hi)
    if outside.any():  # pragma: no cover - the barrier and step control prevent it
        i, j = np.argwhere(outside)[0]
        raise InfeasibleError(
            f"point {i} (s = {s[i]:.6g} m): joint {j + 1} = {q[i, j]:.6g} is at or outside its limits",
            expected="joints strictly inside their limits",
        )


def joints_at(robot: Robot, path: JointPath, s_k, x_k) -> tuple[np.ndarray, float]:
    """Joints at setpoints: Hermite interpolation on the grid, Newton polish.

    Parameters
    ----------
    robot : Robot, the one ``path`` was solved for
    path : JointPath
    s_k : (N,) [m] arc length of each setpoint, within [s[0], s[-1]]
    x_k : (N, 3) [m] tool-point position of each setpoint (on the path)

    Returns
    -------
    q_k : (N, n) [rad or m] the criterion's optimum at each x_k
    residual : float [m] max |p(q_k) - x_k| (<= IK_POSITION_TOL)

    Raises
    ------
    InputError
        Shapes, or s_k outside the path.
    InfeasibleError
        A setpoint the polish cannot bring onto the criterion's optimum near
        the path's joints (a setpoint off the path, or singular).
    """
    s = path.s
    n = path.q.shape[1]
    if n != robot.n:
        raise InputError(
            f"the joint path has {n} joints, the robot {robot.n}",
            expected="the robot the path was solved for",
        )
    sk = np.asarray(s_k, dtype=float).reshape(-1)
    xk = np.asarray(x_k, dtype=float)
    if xk.shape != (sk.size, 3):
        raise InputError(f"setpoint positions have shape {xk.shape}", expected=f"({sk.size}, 3)")
    if not (np.all(np.isfinite(sk)) and np.all(np.isfinite(xk))):
        raise InputError("setpoints have non-finite values", expected="finite s and positions")
    if sk.size == 0:
        return np.zeros((0, n)), 0.0
    span = max(float(s[-1] - s[0]), 1.0)
    slack = 1e-9 * span
    if sk.min() < s[0] - slack or sk.max() > s[-1] + slack:
        i = int(np.argmax((sk < s[0] - slack) | (sk > s[-1] + slack)))
        raise InputError(
            f"setpoint {i} has s = {sk[i]:.9g} m outside the path [{s[0]:.9g}, {s[-1]:.9g}] m",
            expected="setpoints on the solved path",
        )
    crit = Criterion.of(robot)
    guess = hermite(s, path.q, path.q_s, np.clip(sk, s[0], s[-1])).T
    guess = np.clip(
        guess, crit.lo[:, None] + 1e-9 * crit.r[:, None], crit.hi[:, None] - 1e-9 * crit.r[:, None]
    )
    nw = _newton_blocks(
        robot,
        crit,
        guess,
        None,
        xk.T,
        targets=(IK_POLISH_POSITION_TARGET, IK_POLISH_OPTIMALITY_TARGET),
    )
    jump = np.max(np.abs(nw.q - guess) / crit.r[:, None], axis=0)
    bad = ~nw.ok | (jump > IK_POLISH_JUMP_TOL)
    if bad.any():
        i = int(np.argmax(bad))
        raise InfeasibleError(
            f"setpoint {i} (s = {sk[i]:.6g} m, at {_fmt_mm(xk[i])}) cannot be polished onto the "
            f"criterion's optimum: position residual {1e3 * nw.pos[i]:.3g} mm, joint move "
            f"{100 * jump[i]:.3g} % of a range from the interpolated joints",
            expected="setpoints on the solved path, away from singularities",
        )
    return np.ascontiguousarray(nw.q.T), float(np.max(nw.pos))


def feed_limit_from_joints(path: JointPath, vmax_joint) -> np.ndarray:
    """Path speed allowed by the joint speed limits.

    Parameters
    ----------
    path : JointPath
    vmax_joint : (n,) [rad/s or m/s] joint speed limits (inf: no limit)

    Returns
    -------
    (M,) [m/s] min_j vmax_j / |dq_j/ds| (inf where no joint limits the feed)
    """
    v = np.asarray(vmax_joint, dtype=float).reshape(-1)
    if v.shape != (path.q.shape[1],):
        raise InputError(
            f"vmax_joint has {v.size} values", expected=f"{path.q.shape[1]}, one per joint"
        )
    if np.any(np.isnan(v)) or np.any(v <= 0):
        raise InputError(
            f"vmax_joint {v.tolist()} has non-positive values", expected="vmax > 0 (inf for none)"
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isinf(v)[None, :], np.inf, v[None, :] / np.abs(path.q_s))
    return np.min(ratio, axis=1)


def singular_check(path: JointPath, robot: Robot, vmax_cart: float) -> np.ndarray:
    """Raise where the joint-limited feed collapses (a singularity).

    Parameters
    ----------
    path : JointPath
    robot : Robot (its joint vmax; joints without one do not limit)
    vmax_cart : float [m/s] the job's Cartesian speed limit

    Returns
    -------
    (M,) [m/s] the joint-limited feed, when nowhere below
    SINGULAR_FEED_FRACTION * vmax_cart.

    Raises
    ------
    InfeasibleError
        Naming the first grid point (index, s, position in mm) where the
        feed the joints allow is below SINGULAR_FEED_FRACTION * vmax_cart.
    """
    if not (isinstance(vmax_cart, int | float) and math.isfinite(vmax_cart) and vmax_cart > 0):
        raise InputError(f"vmax_cart = {vmax_cart!r}", expected="a finite speed > 0 [m/s]")
    feed = feed_limit_from_joints(path, robot.vmax)
    floor = SINGULAR_FEED_FRACTION * vmax_cart
    low = np.nonzero(feed < floor)[0]
    if low.size:
        i = int(low[0])
        x = tool_positions(robot, path.q[i][None, :])[0]
        j = int(np.argmax(np.abs(path.q_s[i]) / robot.vmax))
        raise InfeasibleError(
            f"point {i} (s = {path.s[i]:.6g} m, at {_fmt_mm(x)}) is singular: joint {j + 1} needs "
            f"{abs(path.q_s[i, j]):.4g} per m of path, so the joint speed limits allow only "
            f"{1e3 * feed[i]:.4g} mm/s (< {SINGULAR_FEED_FRACTION:g} x {1e3 * vmax_cart:g} mm/s)",
            expected="a path away from singular configurations",
        )
    return feed
