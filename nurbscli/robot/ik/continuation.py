"""Continuation of the criterion's optimum: from home, and along lanes of points."""

from __future__ import annotations

import math

import numpy as np

from nurbscli.errors import InfeasibleError
from nurbscli.robot.ik.newton import newton_solve
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.targets import blend, distance, pack
from nurbscli.robot.kinematics import fk


def _step_ok(pb: Problem, q_new: np.ndarray, q_old: np.ndarray) -> np.ndarray:
    """(C,) the move from q_old is no branch jump (within max_step_fraction)."""
    frac = np.max(np.abs(q_new - q_old) / pb.crit.r[:, None], axis=0)
    return frac <= pb.settings.max_step_fraction


def _inside(pb: Problem) -> tuple[np.ndarray, np.ndarray]:
    """(n, 1) bounds ``guess_margin`` inside the limits for predictors."""
    crit, margin = pb.crit, pb.settings.guess_margin
    return crit.lo[:, None] + margin * crit.r[:, None], crit.hi[:, None] - margin * crit.r[:, None]


def _substeps(pb: Problem, q0, l0, x0, x1, levels):
    """Move lanes from (q0, l0) at x0 to x1 in 2, 4, ... 2^levels straight sub-steps.

    All (n|m|k, C); levels (C,) int, each lane's deepest level. Returns q,
    lam, ok (C,), iterations (C,).
    """
    nl = q0.shape[1]
    q_out, l_out = q0.copy(), l0.copy()
    ok = np.zeros(nl, dtype=bool)
    iters = np.zeros(nl, dtype=np.int64)
    todo = np.arange(nl)
    # Lanes that failed at the very end of the last level: failing at the end
    # twice in a row means the endpoint itself cannot be reached; stop there.
    end_fail = np.zeros(nl, dtype=bool)
    for level in range(1, pb.settings.substep_levels + 1):
        todo = todo[levels[todo] >= level]
        if todo.size == 0:
            break
        qc, lc, alive, at_end, it_max = _substep_level(pb, q0, l0, x0, x1, todo, 2**level)
        done = alive
        ids = todo[done]
        q_out[:, ids], l_out[:, ids] = qc[:, done], lc[:, done]
        ok[ids] = True
        iters[ids] = it_max[done]
        give_up = ~done & at_end & end_fail[todo]
        end_fail[todo] = at_end
        todo = todo[~done & ~give_up]
    return q_out, l_out, ok, iters


def _substep_level(pb: Problem, q0, l0, x0, x1, todo, k: int):
    """The lanes ``todo`` in k straight sub-steps, with a linear predictor.

    Returns q, lam (of the lanes todo), alive (every sub-step succeeded),
    at_end (the last sub-step failed) and the most iterations per lane."""
    lo_in, hi_in = _inside(pb)
    qc, lc = q0[:, todo], l0[:, todo]
    alive = np.ones(todo.size, dtype=bool)
    at_end = np.zeros(todo.size, dtype=bool)
    it_max = np.zeros(todo.size, dtype=np.int64)
    q_prev = None
    for m in range(1, k + 1):
        sel = np.nonzero(alive)[0]
        if sel.size == 0:
            break
        xt = blend(x0[:, todo[sel]], x1[:, todo[sel]], m / k)
        guess = (
            qc[:, sel]
            if q_prev is None
            else np.clip(2.0 * qc[:, sel] - q_prev[:, sel], lo_in, hi_in)
        )
        nw = newton_solve(pb, guess, lc[:, sel], xt, max_iter=pb.settings.substep_newton_iter)
        good = nw.ok & _step_ok(pb, nw.q, qc[:, sel])
        q_prev = qc.copy()
        qc[:, sel], lc[:, sel] = nw.q, nw.lam
        it_max[sel] = np.maximum(it_max[sel], nw.iters)
        alive[sel[~good]] = False
        if m == k:
            at_end[sel[~good]] = True
    return qc, lc, alive, at_end, it_max


class _History:
    """The last three states of each lane and the path lengths between them,
    for the predictor (all (n, C) or (C,); None before they exist)."""

    def __init__(self, q0, l0, x0):
        self.q_cur, self.l_cur, self.x_cur = q0.copy(), l0.copy(), x0.copy()
        self.q_old = self.q_old2 = None  # the state before q_cur, and before that
        self.dx_old = self.dx_old2 = None  # path length into q_cur, and the one before

    def predict(self, pb: Problem, alive, xt) -> tuple[np.ndarray, np.ndarray]:
        """Predicted joints at targets xt (3, A) of the lanes ``alive``:
        extrapolation in path length through the last two (or three) states,
        linear where the steps are uneven. Returns (guess, dx)."""
        qa, xa = self.q_cur[:, alive], self.x_cur[:, alive]
        dx = distance(xt, xa, pb.task.scale)
        if self.q_old is None:
            return qa, dx
        h1 = self.dx_old[alive]
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.q_old2 is not None:
                h2 = self.dx_old2[alive]
                # Lagrange through (-h1-h2, q2), (-h1, q1), (0, q0) at +dx.
                w0 = (dx + h1) * (dx + h1 + h2) / (h1 * (h1 + h2))
                w1 = -dx * (dx + h1 + h2) / (h1 * h2)
                w2 = dx * (dx + h1) / (h2 * (h1 + h2))
                guess = w0 * qa + w1 * self.q_old[:, alive] + w2 * self.q_old2[:, alive]
                lin = (h2 <= 0) | (h1 <= 0) | (dx > 2 * h1)
            else:
                lin = np.ones(alive.size, dtype=bool)
                guess = qa
            ratio = np.clip(np.where(h1 > 0, dx / h1, 0.0), 0.0, 2.0)
            guess = np.where(lin, qa + ratio * (qa - self.q_old[:, alive]), guess)
        lo_in, hi_in = _inside(pb)
        guess = np.clip(guess, lo_in, hi_in)
        return np.where(np.isfinite(guess), guess, qa), dx

    def push(self, alive, good, qn, ln, xt, dx) -> None:
        """The lanes ``alive[good]`` moved to (qn, ln) at xt."""
        nl = self.q_cur.shape[1]
        q_prev = self.q_cur.copy()
        q_prev2, dx_prev2 = self.q_old, self.dx_old
        dx_prev = np.zeros(nl) if self.dx_old is None else self.dx_old.copy()
        ids = alive[good]
        self.q_cur[:, ids], self.l_cur[:, ids], self.x_cur[:, ids] = (
            qn[:, good],
            ln[:, good],
            xt[:, good],
        )
        dx_prev[ids] = dx[good]
        self.q_old, self.dx_old = q_prev, dx_prev
        self.q_old2, self.dx_old2 = q_prev2, dx_prev2


def track_path(pb: Problem, q0, l0, x0, targets, levels=None):
    """Continuation of lanes through ``targets``.

    Parameters
    ----------
    pb : Problem
    q0 (n, C), l0 (m, C) : the optimum at x0 (k, C) for each lane
    targets : (T, k, C) successive points of each lane
    levels : (C,) int, optional
        Sub-step levels each lane may retry a failed step with (default
        every lane the settings' ``substep_levels``; 0: a failed step ends it).

    Returns
    -------
    q (T, n, C), lam (T, m, C) : the tracked optima (NaN after a failure)
    fail : (C,) int, the first failed step (T where none failed)
    iters : (C,) int, the most Newton iterations of any step
    """
    n, nl = q0.shape
    n_steps = targets.shape[0]
    qs = np.full((n_steps, n, nl), np.nan)
    ls = np.full((n_steps, l0.shape[0], nl), np.nan)
    fail = np.full(nl, n_steps, dtype=np.int64)
    iters = np.zeros(nl, dtype=np.int64)
    hist = _History(q0, l0, x0)
    alive = np.arange(nl)
    if levels is None:
        levels = np.full(nl, pb.settings.substep_levels)
    for t in range(n_steps):
        if alive.size == 0:
            break
        xt = targets[t][:, alive]
        guess, dx = hist.predict(pb, alive, xt)
        qa, la, xa = hist.q_cur[:, alive], hist.l_cur[:, alive], hist.x_cur[:, alive]
        nw = newton_solve(pb, guess, la, xt)
        good = nw.ok & _step_ok(pb, nw.q, qa)
        qn, ln, itn = nw.q, nw.lam, nw.iters
        if not good.all():
            b = np.nonzero(~good)[0]
            qb, lb, okb, itb = _substeps(
                pb, qa[:, b], la[:, b], xa[:, b], xt[:, b], levels[alive[b]]
            )
            qn[:, b], ln[:, b], itn[b] = qb, lb, itb
            good[b] = okb
        hist.push(alive, good, qn, ln, xt, dx)
        ids = alive[good]
        qs[t][:, ids], ls[t][:, ids] = qn[:, good], ln[:, good]
        iters[ids] = np.maximum(iters[ids], itn[good])
        fail[alive[~good]] = t
        alive = ids
    return qs, ls, fail, iters


def home_optimum(pb: Problem, start: np.ndarray | None = None):
    """The criterion's optimum at the pose of ``start`` (default home), from
    there (for home usually home itself; for a non-redundant task the start
    itself): joints (n,), multipliers (m,) and that pose's target (k,)."""
    q0 = pb.crit.home if start is None else np.asarray(start, dtype=float)
    pose = fk(pb.robot, q0)
    rot = pose[None, :3, :3] if pb.k > 3 else None
    x_h = pack(pose[None, :3, 3], rot, pb.task.tool_rot)[:, 0]
    nw = newton_solve(pb, q0[:, None].copy(), None, x_h[:, None])
    if not nw.ok[0]:
        which = "home" if start is None else "start"
        raise InfeasibleError(
            f"the criterion has no regular optimum at the {which} pose (position residual {nw.pos[0]:.3g} m)",
            expected=f"a {which} configuration away from singularities",
        )
    return nw.q[:, 0], nw.lam[:, 0], x_h


def from_home(pb: Problem, qh, lh, xh, goals, levels=None):
    """Straight-line continuation from the home pose to each goal (k, C)
    (the tool frame turned about one axis at a constant rate alongside),
    a failed step retried with up to ``levels`` (C,) sub-step levels (see
    :func:`track_path`).

    Returns the tracked q (T, n, C), lam (T, m, C), ok (C,), the failed step
    (C,), the step targets (T, k, C) and the most iterations (C,)."""
    nl = goals.shape[1]
    dist = distance(goals, xh[:, None], pb.task.scale)
    n_steps = max(1, math.ceil(float(np.max(dist, initial=0.0)) / pb.settings.homotopy_step))
    frac = np.arange(1, n_steps + 1) / n_steps
    targets = blend(xh[:, None], goals, frac)
    q0 = np.repeat(qh[:, None], nl, axis=1)
    l0 = np.repeat(lh[:, None], nl, axis=1)
    x0 = np.repeat(xh[:, None], nl, axis=1)
    qs, ls, fail, iters = track_path(pb, q0, l0, x0, targets, levels)
    ok = fail == n_steps
    return qs, ls, ok, fail, targets, iters
