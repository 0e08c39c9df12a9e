"""Newton's method on the KKT system of the IK criterion, vectorized over points.

Each iteration evaluates the chain once at the current joints (tip,
Jacobian, criterion terms), decides which points are finished, and takes
one Newton step (:func:`nurbscli.robot.ik.kkt.kkt_step`) for the others;
finished points leave the active set, so the work shrinks with convergence.
"""

from __future__ import annotations

import numpy as np

from nurbscli.robot.ik.evaluation import PointEval, take_points
from nurbscli.robot.ik.jacobian import sigma_min
from nurbscli.robot.ik.problem import Problem


class NewtonResult:
    """Result of :func:`newton_solve` (component-major).

    Attributes
    ----------
    q (n, N), lam (m, N) : joints and multipliers
    pos, opt : (N,) position [m] and optimality residuals
    iters : (N,) int, Newton iterations taken
    ok : (N,) bool, the point met the targets or the acceptance tolerances
    sigma : (N,) or None, sigma_min of the task Jacobian (with ``want_sigma``)
    q_s : (n, N) or None, the sensitivity dq/ds (with ``tangent``)
    rot : (N,) [rad] or None, the orientation residual (with orientation rows)
    """

    __slots__ = ("q", "lam", "pos", "opt", "iters", "ok", "sigma", "q_s", "rot")

    def __init__(self, q, lam, pos, opt, iters, ok, sigma, q_s=None, rot=None):
        self.q, self.lam, self.pos, self.opt = q, lam, pos, opt
        self.iters, self.ok, self.sigma, self.q_s, self.rot = iters, ok, sigma, q_s, rot


def newton_solve(
    pb: Problem,
    q: np.ndarray,
    lam: np.ndarray | None,
    x: np.ndarray,
    *,
    max_iter: int | None = None,
    want_sigma: bool = False,
    tangent: np.ndarray | None = None,
    targets: tuple[float, float] | None = None,
    min_steps: int = 0,
) -> NewtonResult:
    """Newton on the KKT system for points q (n, N) -> targets x (k, N).

    ``lam`` (m, N) is the multiplier guess (None: least squares at q).
    A point is ok when its residuals meet the targets (position and
    orientation the first, optimality the second; default the settings'
    Newton targets), or after the last iteration (default the settings'
    ``newton_max_iter``) when they meet the acceptance tolerances. With
    ``tangent`` (3, N) = dx/ds, or (6, N) = (dx/ds, omega_s) with
    orientation rows, the result also holds q_s, the
    sensitivity of the optimum, solved with the factors of the last step
    taken within ``sens_residual`` of the solution, or else with the factors
    at the solution itself (from the evaluation that found the point
    converged). With ``min_steps`` every point takes at least that many
    steps: from a guess already within the targets a step still lands on the
    optimum to round-off, not merely within the targets.
    """
    st = pb.settings
    max_iter = st.newton_max_iter if max_iter is None else max_iter
    if targets is None:
        targets = (st.newton_position_target, st.newton_optimality_target)
    run = _Run(pb, q, lam, x, tangent, want_sigma)
    for it in range(max_iter + 1):
        ev = PointEval(pb, run.qa, run.la, run.xa, run.trig)
        if run.la is None:
            run.la = ev.multiplier()
            ev.o = ev.optimality(pb.crit, run.la)
        fin, good = run.status(ev, it, it == max_iter, it < min_steps, targets)
        n_fin = int(np.count_nonzero(fin))
        if n_fin:
            run.record(ev, fin, good, it)
        whole = n_fin == fin.size
        stepped = run.solve_kkt(ev, fin, whole)
        if stepped is None or whole:
            break
        run.advance(ev, fin, n_fin, *stepped)
    return run.result()


class _Run:
    """The state of one :func:`newton_solve`: the results by point, and the
    active (unfinished) points' joints, multipliers, targets and trig."""

    def __init__(self, pb: Problem, q, lam, x, tangent, want_sigma: bool):
        n, npts = q.shape
        self.pb = pb
        self.out_q = np.array(q, dtype=float, copy=True)
        self.out_l = (
            np.zeros((pb.m, npts)) if lam is None else np.array(lam, dtype=float, copy=True)
        )
        self.rot = None if pb.m == 3 else np.full(npts, np.inf)
        self.pos = np.full(npts, np.inf)
        self.opt = np.full(npts, np.inf)
        self.iters = np.zeros(npts, dtype=np.int64)
        self.ok = np.zeros(npts, dtype=bool)
        self.sigma = np.full(npts, np.nan) if want_sigma else None
        self.q_s = None if tangent is None else np.full((n, npts), np.nan)
        # has_qs: the active points that have their q_s (in active order)
        self.has_qs = None if tangent is None else np.zeros(npts, dtype=bool)
        self.sigma_floor = pb.sigma_tol
        self.act = None  # indices of the active points (None: all, in order)
        self.qa, self.la, self.xa, self.ta = (
            self.out_q,
            (None if lam is None else self.out_l),
            x,
            tangent,
        )
        self.trig = None
        self.dead = None  # active points whose KKT step was not finite
        self.p = self.o = self.a = None

    def status(self, ev, it: int, last: bool, forced: bool, targets) -> tuple:
        """Which active points are finished (converged, broken, or at the
        last iteration) and which of them are good; keeps the residuals."""
        st = self.pb.settings
        self.p, self.o, self.a = p, o, a = ev.p, ev.o, ev.a
        with np.errstate(invalid="ignore"):
            conv = (p <= targets[0]) & (o <= targets[1])
            broken = ~(np.isfinite(p) & np.isfinite(o))
            if a is not None:
                conv &= a <= targets[0]
                broken |= ~np.isfinite(a)
            if self.dead is not None:
                broken |= self.dead
            conv &= ~broken
            if forced:
                conv[:] = False
            fin = np.ones(p.size, dtype=bool) if last else (conv | broken)
            accept = (p <= st.position_tol) & (o <= st.optimality_tol)
            if a is not None:
                accept &= a <= st.orientation_tol
            good = conv | accept
        good &= ~broken
        return fin, good

    def record(self, ev, fin, good, it: int) -> None:
        """Store the finished points. Contiguous writes of every active point
        are cheaper than gathers: the unfinished ones are overwritten when
        they finish."""
        act, na = self.act, fin.size
        n_fin = int(np.count_nonzero(fin))
        most = 2 * n_fin >= na
        fi = None if (act is None or most) else np.flatnonzero(fin)
        ids = (slice(None) if act is None else act) if fi is None else act[fi]

        def sel(v, fi=fi):
            return v if fi is None else v.take(fi, axis=-1)

        self.out_q[:, ids], self.out_l[:, ids] = sel(self.qa), sel(self.la)
        self.pos[ids], self.opt[ids], self.iters[ids], self.ok[ids] = (
            sel(self.p),
            sel(self.o),
            it,
            sel(good),
        )
        if self.rot is not None:
            self.rot[ids] = sel(self.a)
        if self.sigma is None:
            return
        if most:
            self.sigma[ids] = sigma_min(ev.jac, self.sigma_floor)
        else:
            fs = np.flatnonzero(fin)
            self.sigma[fs if act is None else act[fs]] = sigma_min(
                ev.jac.take(fs, axis=2), self.sigma_floor
            )

    def solve_kkt(self, ev, fin, whole: bool):
        """The KKT systems of every unfinished point, and of the finished
        ones still without q_s (their sensitivity, from the factors at the
        solution). Returns (dq, lam_new, si) of the solved set (si: its
        active indices, None for all), or None when nothing is left."""
        lack = None if self.has_qs is None else fin & ~self.has_qs
        solve = ~fin if lack is None else ~fin | lack
        if not solve.any():
            return None
        near = None
        if self.has_qs is not None:
            sens = self.pb.settings.sens_residual
            with np.errstate(invalid="ignore"):
                close = (self.p <= sens) & (self.o <= sens)
                if self.a is not None:
                    close &= self.a <= sens
                near = lack | (~fin & close)
        si = None if solve.all() else np.flatnonzero(solve)
        es, ls_, ts = ev, self.la, self.ta
        if si is not None:
            es, ls_ = ev.take(si), self.la.take(si, axis=1)
            ts = None if self.ta is None else self.ta.take(si, axis=1)
        want_qs = near is not None and bool(near.any())
        dq, lnew, qs_step = es.kkt(self.pb, ls_, ts if want_qs else None, step=not whole)
        if want_qs:
            self._store_qs(near, si, qs_step)
        return dq, lnew, si

    def _store_qs(self, near, si, qs_step) -> None:
        act = self.act
        if si is None and act is None:  # in place, no gathers
            np.copyto(self.q_s, qs_step, where=near)
            self.has_qs |= near
            return
        nsel = near if si is None else near[si]
        pts = np.flatnonzero(nsel)
        loc = pts if si is None else si[pts]
        self.q_s[:, loc if act is None else act[loc]] = qs_step[:, pts]
        self.has_qs[loc] = True

    def advance(self, ev, fin, n_fin: int, dq, lnew, si) -> None:
        """Drop the finished points from the active set and step the others."""
        if n_fin:
            keep = np.flatnonzero(~fin)
            # positions of the unfinished points in the solved set
            step_pos = np.searchsorted(si, keep) if si is not None else keep
            dq, lnew = dq.take(step_pos, axis=1), lnew.take(step_pos, axis=1)
            self.act = keep if self.act is None else self.act[keep]
            self.qa, self.la = self.qa.take(keep, axis=1), self.la.take(keep, axis=1)
            self.xa = self.xa.take(keep, axis=1)
            self.ta = None if self.ta is None else self.ta.take(keep, axis=1)
            self.has_qs = None if self.has_qs is None else self.has_qs[keep]
            self.dead = None if self.dead is None else self.dead[keep]
            trig = take_points(ev.trig, keep)
        else:
            trig = ev.trig
        finite = np.all(np.isfinite(dq), axis=0) & np.all(np.isfinite(lnew), axis=0)
        if not finite.all():
            # No usable step (a singular KKT system): the point fails.
            if self.dead is None:
                self.dead = np.zeros(self.qa.shape[1], dtype=bool)
            self.dead |= ~finite
            dq[:, ~finite] = 0.0
            lnew[:, ~finite] = self.la[:, ~finite]
        self.qa, self.la = _step(self.pb, self.qa, self.la, dq, lnew)
        self.trig = _advance_trig(trig, dq, self.pb.settings.trig_step)

    def result(self) -> NewtonResult:
        return NewtonResult(
            self.out_q,
            self.out_l,
            self.pos,
            self.opt,
            self.iters,
            self.ok,
            self.sigma,
            self.q_s,
            self.rot,
        )


def _step(pb: Problem, qa, la, dq, lnew):
    """Step control: a bounded move per iteration (twice the continuation's
    max_step_fraction), and never more than fraction_to_boundary of the way
    to a limit. Returns q, lam."""
    crit, st = pb.crit, pb.settings
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.max(np.abs(dq) * (1.0 / crit.r)[:, None], axis=0)
        toward = np.maximum(-dq / (qa - crit.lo[:, None]), dq / (crit.hi[:, None] - qa))
        ratio = np.max(toward, axis=0)
    alpha = np.minimum(
        1.0,
        np.minimum(
            2.0 * st.max_step_fraction / np.maximum(frac, 1e-300),
            st.fraction_to_boundary / np.maximum(ratio, 1e-300),
        ),
    )
    if np.all(alpha == 1.0):
        return qa + dq, lnew
    dq *= alpha
    return qa + dq, la + alpha * (lnew - la)


def _advance_trig(trig: list, step: np.ndarray, trig_step: float) -> list:
    """(cos, sin) of theta + step from those of theta, by the addition
    formulas with Taylor series of the step: exact to round-off for
    |step| <= trig_step (truncation < 1e-20 at 1e-3); joints with a larger
    step anywhere are left to be recomputed (None)."""
    out = []
    for j, cs in enumerate(trig):
        if cs is None:
            out.append(None)
            continue
        d = step[j]
        if np.max(np.abs(d), initial=0.0) > trig_step:
            out.append(None)
            continue
        d2 = d * d
        cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0))
        sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)))
        c, s = cs
        out.append((c * cd - s * sd, s * cd + c * sd))
    return out


def block_slices(npts: int, block: int) -> list[slice]:
    """Equal slices of at most ``block`` points covering range(npts)."""
    n_blocks = max(1, -(-npts // block))
    size = max(1, -(-npts // n_blocks))
    return [slice(a, min(a + size, npts)) for a in range(0, npts, size)]


def newton_blocks(pb: Problem, q, lam, x, **kw) -> NewtonResult:
    """:func:`newton_solve` over blocks of at most ``newton_block`` points."""
    npts = q.shape[1]
    block = pb.settings.newton_block
    if npts <= block:
        return newton_solve(pb, q, lam, x, **kw)
    tangent = kw.pop("tangent", None)
    parts = []
    for sl in block_slices(npts, block):
        tg = None if tangent is None else tangent[:, sl]
        lm = None if lam is None else lam[:, sl]
        parts.append(newton_solve(pb, q[:, sl], lm, x[:, sl], tangent=tg, **kw))
    return concat_results(parts)


def concat_results(parts: list[NewtonResult]) -> NewtonResult:
    """The results of consecutive blocks as one."""
    sig = None if parts[0].sigma is None else np.concatenate([p.sigma for p in parts])
    qs = None if parts[0].q_s is None else np.concatenate([p.q_s for p in parts], axis=1)
    rot = None if parts[0].rot is None else np.concatenate([p.rot for p in parts])
    return NewtonResult(
        np.concatenate([p.q for p in parts], axis=1),
        np.concatenate([p.lam for p in parts], axis=1),
        np.concatenate([p.pos for p in parts]),
        np.concatenate([p.opt for p in parts]),
        np.concatenate([p.iters for p in parts]),
        np.concatenate([p.ok for p in parts]),
        sig,
        qs,
        rot,
    )
