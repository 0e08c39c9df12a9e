"""Joints at setpoints: interpolation on the solved joint path, Newton polish."""

from __future__ import annotations

import numpy as np

from nurbscli.errors import InputError
from nurbscli.robot.ik.diagnose import PathPointError, fmt_mm
from nurbscli.robot.ik.jointpath import JointPath, validate_orientations
from nurbscli.robot.ik.newton import block_slices, newton_blocks, newton_solve
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.ik.splines import hermite_cm
from nurbscli.robot.ik.targets import pack
from nurbscli.robot.model import POSITION_TASK, Robot

# Interpolated setpoint joints are clipped this far inside the limits (a share
# of the range): they are within ~1e-10 of the grid's optimum, which the
# barrier keeps farther in.
_GUESS_MARGIN = 1e-9


def joints_at(
    robot: Robot,
    path: JointPath,
    s_k,
    x_k,
    R_k=None,
    *,
    settings: IKSettings | None = None,
    return_orientation: bool = False,
):
    """Joints at setpoints: Hermite interpolation on the grid, Newton polish.

    Parameters
    ----------
    robot : Robot, the one ``path`` was solved for
    path : JointPath
    s_k : (N,) [m] arc length of each setpoint, within [s[0], s[-1]]
    x_k : (N, 3) [m] tool-point position of each setpoint (on the path)
    R_k : (N, 3, 3) rotation matrices or (N, 4) quaternions [x, y, z, w], optional
        The commanded tool frame at each setpoint (on the path); required
        when the path was solved with orientations (``path.task`` beyond the
        position), ignored otherwise.
    settings : IKSettings, optional (default: those ``path`` was solved with)
    return_orientation : bool
        Also return the largest orientation residual.

    Returns
    -------
    q_k : (N, n) [rad or m] the criterion's optimum at each setpoint
    residual : float [m] max |p(q_k) - x_k| (<= the settings' position_tol)
    orientation_residual : float [rad], only with ``return_orientation``
        (0 for a position task; <= the settings' orientation_tol)

    Raises
    ------
    InputError
        Shapes, s_k outside the path, or R_k missing for a pose path.
    PathPointError (an InfeasibleError)
        A setpoint the polish cannot bring onto the criterion's optimum near
        the path's joints (a setpoint off the path, or singular); ``index``
        is the setpoint's.
    """
    sk, xk = _check_setpoints(robot, path, s_k, x_k)
    n = path.q.shape[1]
    pose = path.task != POSITION_TASK
    if pose and R_k is None:
        raise InputError(
            f"the joint path follows the task [{', '.join(path.task)}]: setpoint orientations are missing",
            expected="R_k, the commanded tool frame at each setpoint",
        )
    rot = validate_orientations(R_k, sk.size, "setpoint orientations") if pose else None
    if sk.size == 0:
        return (np.zeros((0, n)), 0.0, 0.0) if return_orientation else (np.zeros((0, n)), 0.0)
    pb = Problem.of(robot, path.settings if settings is None else settings, path.task)
    q_out = np.empty((sk.size, n))
    xc = pack(xk, rot, pb.task.tool_rot)
    residual, rot_res, redo, redo_guess = _interpolate(pb, path, sk, xc, q_out)
    if redo:
        idx = np.concatenate(redo)
        guess = np.concatenate(redo_guess, axis=1)
        q_out[idx], res, rres = _polish(pb, sk, xk, xc, idx, guess)
        residual, rot_res = max(residual, res), max(rot_res, rres)
    return (q_out, residual, rot_res) if return_orientation else (q_out, residual)


def _check_setpoints(robot: Robot, path: JointPath, s_k, x_k) -> tuple[np.ndarray, np.ndarray]:
    """s_k (N,) and x_k (N, 3) as float arrays, checked against the path."""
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
        return sk, xk
    span = max(float(s[-1] - s[0]), 1.0)
    slack = 1e-9 * span
    if sk.min() < s[0] - slack or sk.max() > s[-1] + slack:
        i = int(np.argmax((sk < s[0] - slack) | (sk > s[-1] + slack)))
        raise InputError(
            f"setpoint {i} has s = {sk[i]:.9g} m outside the path [{s[0]:.9g}, {s[-1]:.9g}] m",
            expected="setpoints on the solved path",
        )
    return sk, xk


def _interpolate(pb: Problem, path: JointPath, sk, xc, q_out) -> tuple:
    """Interpolated joints into q_out, block by block, so the guess is still
    in the caches when it is checked.

    On a grid of ~1 mm the quintic Hermite spline in q, q_s, q_ss meets the
    polish targets nearly everywhere: one evaluation confirms it; the few
    setpoints it does not satisfy are returned (indices and guesses) to be
    polished by Newton afterwards, all together, from the same guess (as if
    polished one by one). Returns (position and orientation residuals of the
    confirmed, redo, guesses).
    """
    crit, st, s = pb.crit, pb.settings, path.s
    qc, mc = np.ascontiguousarray(path.q.T), np.ascontiguousarray(path.q_s.T)
    cc = np.ascontiguousarray(path.q_ss.T)
    lo = crit.lo[:, None] + _GUESS_MARGIN * crit.r[:, None]
    hi = crit.hi[:, None] - _GUESS_MARGIN * crit.r[:, None]
    t = np.clip(sk, s[0], s[-1])
    targets = (st.polish_position_target, st.polish_optimality_target)
    residual = rot_res = 0.0
    redo, redo_guess = [], []
    for sl in block_slices(sk.size, st.newton_block):
        guess = hermite_cm(s, qc, mc, t[sl], cc=cc) if s.size > 1 else hermite_cm(s, qc, mc, t[sl])
        np.clip(guess, lo, hi, out=guess)
        check = newton_solve(pb, guess, None, xc[:, sl], max_iter=0, targets=targets)
        with np.errstate(invalid="ignore"):
            done = (check.pos <= targets[0]) & (check.opt <= targets[1])
            if check.rot is not None:
                done &= check.rot <= targets[0]
        q_out[sl] = guess.T
        if done.any():
            residual = max(residual, float(np.max(check.pos[done])))
            if check.rot is not None:
                rot_res = max(rot_res, float(np.max(check.rot[done])))
        if not done.all():
            miss = np.flatnonzero(~done)
            redo.append(sl.start + miss)
            redo_guess.append(guess[:, miss])
    return residual, rot_res, redo, redo_guess


def _polish(pb: Problem, sk, xk, xc, idx, guess) -> tuple[np.ndarray, float, float]:
    """Newton from the interpolated guesses (n, B) of setpoints ``idx``:
    their joints (B, n) and largest position and orientation residuals, or
    the error of the first that does not land on the optimum near its guess."""
    st, crit = pb.settings, pb.crit
    targets = (st.polish_position_target, st.polish_optimality_target)
    nw = newton_blocks(pb, guess, None, np.ascontiguousarray(xc[:, idx]), targets=targets)
    jump = np.max(np.abs(nw.q - guess) / crit.r[:, None], axis=0)
    bad = ~nw.ok | (jump > st.polish_jump_tol)
    if bad.any():
        b = int(np.argmax(bad))
        i = int(idx[b])
        raise PathPointError(
            f"setpoint {i} (s = {sk[i]:.6g} m, at {fmt_mm(xk[i])}) cannot be polished onto the "
            f"criterion's optimum: position residual {1e3 * nw.pos[b]:.3g} mm, joint move "
            f"{100 * jump[b]:.3g} % of a range from the interpolated joints",
            expected="setpoints on the solved path, away from singularities",
            index=i,
            s=sk[i],
            position=xk[i],
            kind="setpoint",
        )
    rot = 0.0 if nw.rot is None else float(np.max(nw.rot))
    return nw.q.T, float(np.max(nw.pos)), rot
