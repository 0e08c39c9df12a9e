"""Joints along a path: the skeleton swept in lanes from home, the grid polished."""

from __future__ import annotations

import math

import numpy as np

from nurbscli.constants import (
    IK_CONSISTENCY_TOL,
    IK_LANE_STEPS,
    IK_SINGLE_LANE_STEPS,
    IK_SINGULAR_SIGMA_REL,
    IK_SKELETON_STEP,
)
from nurbscli.robot.ik.continuation import _from_home, _home_optimum, _track
from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.diagnose import _approach_error, _final_checks, _first_failure, _unreachable
from nurbscli.robot.ik.jointpath import JointPath, _validate_path
from nurbscli.robot.ik.newton import _newton_blocks
from nurbscli.robot.ik.polish import _Grid, _polish_fine, _refine_segments
from nurbscli.robot.ik.splines import slopes_cm
from nurbscli.robot.model import Robot


def _pick_skeleton(s: np.ndarray) -> np.ndarray:
    """Grid indices of the skeleton: every IK_SKELETON_STEP (in median grid
    steps) and the last point."""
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
    xc = np.ascontiguousarray(x.T)  # (3, M)
    tangent = slopes_cm(s, xc) if m_pts > 1 else np.zeros((3, 1))  # (3, M) dx/ds
    grid = _Grid(n, m_pts)
    grid.q[:, skel], grid.lam[:, skel] = q_sk, l_sk
    # Skeleton points: residuals, sigma and the exact q_s (converged already).
    nw = _newton_blocks(
        robot, crit, q_sk, l_sk, xs, want_sigma=True, max_iter=2, tangent=tangent[:, skel]
    )
    if not nw.ok.all():  # pragma: no cover - skeleton points were converged
        i = int(skel[np.argmin(nw.ok)])
        raise _unreachable(robot, crit, s, x, i, grid.q[:, max(i - 1, 0)], sigma_tol)
    grid.put(skel, nw)
    fine = np.ones(m_pts, dtype=bool)
    fine[skel] = False
    fine_idx = np.nonzero(fine)[0]
    if fine_idx.size:
        bad, it_fine = _polish_fine(robot, crit, s, xc, tangent, skel, fine_idx, grid)
        iterations = max(iterations, it_fine)
        if bad.size:
            _refine_segments(robot, crit, s, x, skel, tangent, grid, bad, sigma_tol)

    _final_checks(robot, crit, s, x, grid.q, grid.sig, sigma_tol)
    q = np.ascontiguousarray(grid.q.T)
    q_s = np.ascontiguousarray(grid.q_s.T)
    q_ss = slopes_cm(s, grid.q_s).T if m_pts > 1 else np.zeros_like(q)
    pos_all, opt_all = grid.pos, grid.opt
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
