"""Newton's method on the KKT system of the IK criterion, vectorized over points.

Each iteration evaluates the chain once at the current joints (tip,
Jacobian, criterion terms), decides which points are finished, and takes
one Newton step (:func:`nurbscli.robot.ik.kkt._kkt_newton_step`) for the others;
finished points leave the active set, so the work shrinks with convergence.
"""

from __future__ import annotations

import numpy as np

from nurbscli.constants import (
    IK_MAX_STEP_FRACTION,
    IK_NEWTON_MAX_ITER,
    IK_NEWTON_OPTIMALITY_TARGET,
    IK_NEWTON_POSITION_TARGET,
    IK_OPTIMALITY_TOL,
    IK_POSITION_TOL,
    IK_SINGULAR_SIGMA_REL,
)
from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.kkt import (
    _hessian,
    _jac_array,
    _kkt_full,
    _kkt_newton_step,
    _lsq_multiplier,
    sigma_min,
)
from nurbscli.robot.kinematics import chain
from nurbscli.robot.model import Robot

# Points per vectorized Newton block: (N,) temporaries of 64 kB, so a step's
# working set (a few hundred of them) stays in the caches and is reused from
# block to block; larger blocks are slower, smaller ones pay numpy's per-call
# overhead.
_BLOCK = 1 << 13

# The sensitivity dq/ds is taken from a Newton step's factors when the step
# started this close to the solution (m and optimality units): the factors
# then differ from those at the solution by ~1e-8 relative.
_SENS_RESIDUAL = 1e-8

# Largest Newton step [rad] for which cos/sin are advanced by the addition
# formulas instead of recomputed (Taylor truncation d^6/720 < 2e-21).
_TRIG_STEP = 1e-3


class _Newton:
    """Result of :func:`_newton` (component-major)."""

    __slots__ = ("q", "lam", "pos", "opt", "iters", "ok", "sigma", "q_s")

    def __init__(self, q, lam, pos, opt, iters, ok, sigma, q_s=None):
        self.q, self.lam, self.pos, self.opt = q, lam, pos, opt
        self.iters, self.ok, self.sigma, self.q_s = iters, ok, sigma, q_s


def _take(v, idx: np.ndarray):
    """Points ``idx`` of an array (along its last axis), of a 3-tuple of
    (N,) arrays or floats, or of a list of (cos, sin) pairs or None."""
    if isinstance(v, np.ndarray):
        return v.take(idx, axis=-1)
    if isinstance(v, tuple):
        return tuple(c if np.ndim(c) == 0 else c.take(idx) for c in v)
    return [None if cs is None else (cs[0].take(idx), cs[1].take(idx)) for cs in v]


class _Eval:
    """The chain and the criterion at the active points (component-major).

    ``nr`` is the number of joints that move the tool point: n - 1 when the
    last joint is revolute and the tool point lies on its axis (the chain
    skips its rotation), n otherwise. The last joint then decouples from
    the KKT system (its Jacobian column and its curvature terms vanish), so
    jac holds only the first nr columns and the linear algebra is on nr
    joints; that joint's Newton step is -g / hd and its q_s is 0.
    """

    __slots__ = ("axes", "trig", "nr", "jac", "res", "g", "hd", "p", "o")

    def __init__(self, robot, crit, qa, la, xa, trig):
        ch = chain(robot, qa, full=False, trig=trig)
        self.axes, self.trig = ch.axes, ch.trig
        n = robot.n
        free = n > 1 and robot.joints[-1].revolute and ch.trig[-1] is None
        self.nr = n - 1 if free else n
        self.jac = _jac_array(robot, ch, qa.shape[1], self.nr)
        self.res = res = np.empty((3, qa.shape[1]))
        for k in range(3):
            np.subtract(ch.tip[k], xa[k], out=res[k])
        self.g, self.hd = crit.terms(qa)
        self.p = np.sqrt(res[0] * res[0] + res[1] * res[1] + res[2] * res[2])
        self.o = None if la is None else self.optimality(crit, la)

    def optimality(self, crit, la) -> np.ndarray:
        """max_j r_j |grad f + J^T lam|_j per point."""
        jac, nr = self.jac, self.nr
        if self.g.shape[1] == 0:
            return np.zeros(0)
        gl = self.g[:nr] + jac[:, 0] * la[0]
        gl += jac[:, 1] * la[1]
        gl += jac[:, 2] * la[2]
        np.abs(gl, out=gl)
        gl *= crit.r[:nr, None]
        o = gl.max(axis=0)
        if nr < self.g.shape[0]:  # the free joint: J^T lam is 0 there
            np.maximum(o, np.abs(self.g[nr]) * crit.r[nr], out=o)
        return o

    def multiplier(self) -> np.ndarray:
        """The least-squares multiplier at the evaluated joints."""
        return _lsq_multiplier(self.jac, self.g[: self.nr])

    def kkt(self, robot, lam, tangent, step: bool = True):
        """The Newton step (and q_s with ``tangent``; only that without
        ``step``), see :func:`~nurbscli.robot.ik.kkt._kkt_newton_step`, with the
        free joint's rows."""
        nr, g, hd = self.nr, self.g, self.hd
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            # a singular KKT system gives inf/NaN rows here; they are caught as bad
            dq, lnew, bad, qs = _kkt_newton_step(
                robot, self.axes, self.jac, hd[:nr], g[:nr], lam, self.res, tangent, step
            )
        if bad.any():
            # Not positive definite even augmented (a saddle of the criterion, or
            # a singular J): the full system by pseudo-inverse.
            b = np.nonzero(bad)[0]
            ab = [_take(z, b) for z in self.axes]
            jb, gb = self.jac[:, :, b], g[:nr, b]
            hb = _hessian(robot, ab, jb, hd[:nr, b], lam[:, b])
            if step:
                dq[:, b], lnew[:, b] = _kkt_full(hb, jb, gb, self.res[:, b])
            if qs is not None:
                qs[:, b] = _kkt_full(hb, jb, np.zeros_like(gb), -tangent[:, b])[0]
        if nr < g.shape[0]:
            if step:
                dq = np.concatenate([dq, -g[nr:] / hd[nr:]])
            if qs is not None:
                qs = np.concatenate([qs, np.zeros((g.shape[0] - nr, qs.shape[1]))])
        return dq, lnew, qs

    def take(self, idx: np.ndarray) -> _Eval:
        """The evaluation at the active points ``idx`` only."""
        out = _Eval.__new__(_Eval)
        out.axes = [_take(z, idx) for z in self.axes]
        out.trig = _take(self.trig, idx)
        out.nr = self.nr
        for name in ("jac", "res", "g", "hd", "p", "o"):
            setattr(out, name, getattr(self, name).take(idx, axis=-1))
        return out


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
    min_steps: int = 0,
) -> _Newton:
    """Newton on the KKT system for points q (n, N) -> targets x (3, N).

    ``lam`` (3, N) is the multiplier guess (None: least squares at q).
    A point is ok when both residuals meet the targets, or after the last
    iteration when they meet the acceptance tolerances. With ``tangent``
    (3, N) = dx/ds the result also holds q_s, the sensitivity of the optimum,
    solved with the factors of the last step taken within _SENS_RESIDUAL of
    the solution, or else with the factors at the solution itself (from the
    evaluation that found the point converged). With ``min_steps`` every
    point takes at least that many steps: from a guess already within the
    targets a step still lands on the optimum to round-off, not merely
    within the targets.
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
    has_qs = None if tangent is None else np.zeros(npts, dtype=bool)  # in active order
    sigma_floor = IK_SINGULAR_SIGMA_REL * crit.reach
    act = None  # indices of the active points (None: all, in order)
    qa, la, xa, ta = out_q, (None if lam is None else out_l), x, tangent
    trig = None
    dead = None  # active points whose KKT step was not finite
    for it in range(max_iter + 1):
        na = qa.shape[1]
        ev = _Eval(robot, crit, qa, la, xa, trig)
        if la is None:
            la = ev.multiplier()
            ev.o = ev.optimality(crit, la)
        p, o = ev.p, ev.o
        with np.errstate(invalid="ignore"):
            conv = (p <= targets[0]) & (o <= targets[1])
            broken = ~(np.isfinite(p) & np.isfinite(o))
            if dead is not None:
                broken |= dead
            conv &= ~broken
            if it < min_steps:
                conv[:] = False
            fin = np.ones(na, dtype=bool) if it == max_iter else (conv | broken)
            good = conv | ((p <= IK_POSITION_TOL) & (o <= IK_OPTIMALITY_TOL))
        good &= ~broken
        n_fin = int(np.count_nonzero(fin))
        whole = n_fin == na
        if n_fin:
            # Record the finished points. Contiguous writes of every active
            # point are cheaper than gathers: the unfinished ones are
            # overwritten when they finish.
            most = 2 * n_fin >= na
            fi = None if (act is None or most) else np.flatnonzero(fin)
            ids = (slice(None) if act is None else act) if fi is None else act[fi]

            def sel(v, fi=fi):
                return v if fi is None else v.take(fi, axis=-1)

            out_q[:, ids], out_l[:, ids] = sel(qa), sel(la)
            pos[ids], opt[ids], iters[ids], ok[ids] = sel(p), sel(o), it, sel(good)
            if want_sigma:
                if most:
                    sigma[ids] = sigma_min(ev.jac, sigma_floor)
                else:
                    fs = np.flatnonzero(fin)
                    sigma[fs if act is None else act[fs]] = sigma_min(
                        ev.jac.take(fs, axis=2), sigma_floor
                    )
        # KKT systems to solve: every unfinished point, and the finished ones
        # still without q_s (their sensitivity, from the factors at the solution)
        lack = None if has_qs is None else fin & ~has_qs
        solve = ~fin if lack is None else ~fin | lack
        if not solve.any():
            break
        near = None
        if has_qs is not None:
            with np.errstate(invalid="ignore"):
                near = lack | (~fin & (p <= _SENS_RESIDUAL) & (o <= _SENS_RESIDUAL))
        si = None if solve.all() else np.flatnonzero(solve)
        es, ls_, ts = ev, la, ta
        if si is not None:
            es, ls_ = ev.take(si), la.take(si, axis=1)
            ts = None if ta is None else ta.take(si, axis=1)
        want_qs = near is not None and bool(near.any())
        tg = ts if want_qs else None
        dq, lnew, qs_step = es.kkt(robot, ls_, tg, step=not whole)
        if want_qs:
            if si is None and act is None:  # in place, no gathers
                np.copyto(q_s, qs_step, where=near)
                has_qs |= near
            else:
                nsel = near if si is None else near[si]
                pts = np.flatnonzero(nsel)
                loc = pts if si is None else si[pts]
                q_s[:, loc if act is None else act[loc]] = qs_step[:, pts]
                has_qs[loc] = True
        if whole:
            break
        # The unfinished points step on.
        if n_fin:
            keep = np.flatnonzero(~fin)
            if si is not None:  # positions of the unfinished points in the solved set
                step_pos = np.searchsorted(si, keep)
            else:
                step_pos = keep
            dq, lnew = dq.take(step_pos, axis=1), lnew.take(step_pos, axis=1)
            act = keep if act is None else act[keep]
            qa, la, xa = qa.take(keep, axis=1), la.take(keep, axis=1), xa.take(keep, axis=1)
            ta = None if ta is None else ta.take(keep, axis=1)
            has_qs = None if has_qs is None else has_qs[keep]
            dead = None if dead is None else dead[keep]
            trig = _take(ev.trig, keep)
        else:
            trig = ev.trig
        finite = np.all(np.isfinite(dq), axis=0) & np.all(np.isfinite(lnew), axis=0)
        if not finite.all():
            # No usable step (a singular KKT system): the point fails.
            if dead is None:
                dead = np.zeros(qa.shape[1], dtype=bool)
            dead |= ~finite
            dq[:, ~finite] = 0.0
            lnew[:, ~finite] = la[:, ~finite]
        qa, la = _step(crit, qa, la, dq, lnew)
        trig = _advance_trig(trig, dq)
    return _Newton(out_q, out_l, pos, opt, iters, ok, sigma, q_s)


def _step(crit: Criterion, qa, la, dq, lnew):
    """Step control: a bounded move per iteration, and never more than 90 %
    of the way to a limit (fraction to the boundary). Returns q, lam."""
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.max(np.abs(dq) * (1.0 / crit.r)[:, None], axis=0)
        toward = np.maximum(-dq / (qa - crit.lo[:, None]), dq / (crit.hi[:, None] - qa))
        ratio = np.max(toward, axis=0)
    alpha = np.minimum(
        1.0,
        np.minimum(
            2.0 * IK_MAX_STEP_FRACTION / np.maximum(frac, 1e-300),
            0.9 / np.maximum(ratio, 1e-300),
        ),
    )
    if np.all(alpha == 1.0):
        return qa + dq, lnew
    dq *= alpha
    return qa + dq, la + alpha * (lnew - la)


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
        if np.max(np.abs(d), initial=0.0) > _TRIG_STEP:
            out.append(None)
            continue
        d2 = d * d
        cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0))
        sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)))
        c, s = cs
        out.append((c * cd - s * sd, s * cd + c * sd))
    return out


def _block_slices(npts: int) -> list[slice]:
    """Equal slices of at most _BLOCK points covering range(npts)."""
    n_blocks = max(1, -(-npts // _BLOCK))
    size = max(1, -(-npts // n_blocks))
    return [slice(a, min(a + size, npts)) for a in range(0, npts, size)]


def _newton_blocks(robot, crit, q, lam, x, **kw) -> _Newton:
    """:func:`_newton` over blocks of at most _BLOCK points."""
    npts = q.shape[1]
    if npts <= _BLOCK:
        return _newton(robot, crit, q, lam, x, **kw)
    tangent = kw.pop("tangent", None)
    parts = []
    for sl in _block_slices(npts):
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
