"""Joints at setpoints: interpolation on the solved joint path, Newton polish."""

from __future__ import annotations

import numpy as np

from nurbscli.constants import (
    IK_POLISH_JUMP_TOL,
    IK_POLISH_OPTIMALITY_TARGET,
    IK_POLISH_POSITION_TARGET,
)
from nurbscli.errors import InfeasibleError, InputError
from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.diagnose import _fmt_mm
from nurbscli.robot.ik.jointpath import JointPath
from nurbscli.robot.ik.newton import _block_slices, _newton, _newton_blocks
from nurbscli.robot.ik.splines import hermite_cm
from nurbscli.robot.model import Robot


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
    qc, mc = np.ascontiguousarray(path.q.T), np.ascontiguousarray(path.q_s.T)
    cc = np.ascontiguousarray(path.q_ss.T)
    lo = crit.lo[:, None] + 1e-9 * crit.r[:, None]
    hi = crit.hi[:, None] - 1e-9 * crit.r[:, None]
    t = np.clip(sk, s[0], s[-1])
    xc = np.ascontiguousarray(xk.T)
    targets = (IK_POLISH_POSITION_TARGET, IK_POLISH_OPTIMALITY_TARGET)
    q_out = np.empty((sk.size, n))
    residual = 0.0
    redo, redo_guess = [], []
    # Block by block, so the guess is still in the caches when it is checked.
    # On a grid of ~1 mm the quintic Hermite spline in q, q_s, q_ss meets the
    # polish targets nearly everywhere: one evaluation confirms it; the few
    # setpoints it does not satisfy are polished by Newton afterwards, all
    # together, from the same guess (as if polished one by one).
    for sl in _block_slices(sk.size):
        guess = hermite_cm(s, qc, mc, t[sl], cc=cc) if s.size > 1 else hermite_cm(s, qc, mc, t[sl])
        np.clip(guess, lo, hi, out=guess)
        check = _newton(robot, crit, guess, None, xc[:, sl], max_iter=0, targets=targets)
        with np.errstate(invalid="ignore"):
            done = (check.pos <= targets[0]) & (check.opt <= targets[1])
        q_out[sl] = guess.T
        if done.any():
            residual = max(residual, float(np.max(check.pos[done])))
        if not done.all():
            miss = np.flatnonzero(~done)
            redo.append(sl.start + miss)
            redo_guess.append(guess[:, miss])
    if redo:
        idx = np.concatenate(redo)
        guess = np.concatenate(redo_guess, axis=1)
        nw = _newton_blocks(robot, crit, guess, None, xc[:, idx], targets=targets)
        jump = np.max(np.abs(nw.q - guess) / crit.r[:, None], axis=0)
        bad = ~nw.ok | (jump > IK_POLISH_JUMP_TOL)
        if bad.any():
            b = int(np.argmax(bad))
            i = int(idx[b])
            raise InfeasibleError(
                f"setpoint {i} (s = {sk[i]:.6g} m, at {_fmt_mm(xk[i])}) cannot be polished onto the "
                f"criterion's optimum: position residual {1e3 * nw.pos[b]:.3g} mm, joint move "
                f"{100 * jump[b]:.3g} % of a range from the interpolated joints",
                expected="setpoints on the solved path, away from singularities",
            )
        q_out[idx] = nw.q.T
        residual = max(residual, float(np.max(nw.pos)))
    return q_out, residual
