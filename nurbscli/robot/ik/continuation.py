"""Continuation of the criterion's optimum: from home, and along lanes of points."""

from __future__ import annotations

import math

import numpy as np

from nurbscli.constants import IK_HOMOTOPY_STEP, IK_MAX_STEP_FRACTION, IK_NEWTON_MAX_ITER
from nurbscli.errors import InfeasibleError
from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.newton import _newton
from nurbscli.robot.kinematics import tool_positions

# Sub-step levels (2, 4, ..., 64 sub-steps) for a failed continuation step.
_SUBSTEP_LEVELS = 6

# Newton iterations per sub-step of a failed continuation step: near a
# singularity Newton's quadratic basin shrinks and it needs more.
_SUBSTEP_NEWTON_ITER = 4 * IK_NEWTON_MAX_ITER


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
