"""Joints along a path: the skeleton swept in lanes from home, the grid polished."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from nurbscli.errors import InputError
from nurbscli.robot.ik.continuation import from_home, home_optimum, track_path
from nurbscli.robot.ik.diagnose import (
    approach_error,
    final_checks,
    first_failure,
    unreachable_error,
)
from nurbscli.robot.ik.jointpath import JointPath, PathPoints, validate_orientations, validate_path
from nurbscli.robot.ik.newton import newton_blocks
from nurbscli.robot.ik.polish import Grid, polish_fine, refine_segments
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.ik.splines import slopes_cm
from nurbscli.robot.ik.targets import matrices, pack, rotation_rates
from nurbscli.robot.model import POSITION_TASK, TASKS, Robot

# Sub-step levels for a failed straight line from home to a lane start other
# than the path's: none. Such a line runs into a fold (its start would be on
# another branch, re-swept anyway) or needs the deep levels that failed lines
# spend 40 Newton iterations a sub-step in: on the 1 h UR5 helix sub-steps
# were ~10 s of ~24 s and saved 7 of 18 rounds of the chain (0.03 s each).
_LANE_START_LEVELS = 0


def solve_path(
    robot: Robot,
    s,
    positions,
    orientations=None,
    *,
    omega_s=None,
    task: tuple[str, ...] | None = None,
    start_q=None,
    settings: IKSettings | None = None,
) -> JointPath:
    """Joints along a path by continuation of the IK criterion's optimum from home.

    Parameters
    ----------
    robot : Robot
    s : (M,) [m] strictly increasing arc length of the grid (spacing ~1 mm)
    positions : (M, 3) [m] tool-point positions at s
    orientations : (M, 3, 3) rotation matrices or (M, 4) quaternions
        [x, y, z, w] (scalar last, as scipy), optional
        The commanded tool frame (world <- tool) at s. With them the task is
        ``task`` (default ``robot.task``): the position and the orientation
        components it names; without them, or with a position-only task,
        the position alone (the orientation is then the criterion's).
    omega_s : (M, 3) [rad/m], optional
        The commanded frame's angular velocity per unit arc length (world),
        for the sensitivity q_s; default from the C2 spline of the rotation
        matrices' entries (O(h^4)).
    task : tuple of str, optional, one of ``nurbscli.robot.model.TASKS``
    start_q : (n,) [rad or m], optional
        Follow the path from this configuration's branch instead of home's
        (home stays the criterion's reference); strictly inside the limits.
    settings : IKSettings, optional (default ``IKSettings()``)

    Returns
    -------
    JointPath
        q (M, n) with q_s, q_ss; every point meets the settings'
        position_tol, orientation_tol and optimality_tol, every joint stays
        strictly inside its limits.

    Raises
    ------
    PathPointError (an InfeasibleError, exit 1)
        A point is out of reach, not reachable continuously from home within
        the limits, or singular; the message names the first such point
        (index, s, position in mm), by how far it is missed (mm, and deg for
        the orientation) or what kind of singularity it is (and which
        joints); the exception carries ``index``, ``s``, ``position``,
        ``kind`` and ``joints``.
    InputError
        Malformed s, positions, orientations or task.
    """
    s, x = validate_path(s, positions)
    task = _task_of(robot, orientations, task)
    rot = None if task == POSITION_TASK else validate_orientations(orientations, s.size)
    pb = Problem.of(robot, settings, task)
    pts = PathPoints(s=s, x=x, xt=pack(x, rot, pb.task.tool_rot))
    qh, lh, xh = home_optimum(pb, _check_start(robot, start_q))
    skel = _pick_skeleton(s, pb.settings.skeleton_step)
    q_sk, l_sk, iterations = _solve_skeleton(pb, pts, skel, (qh, lh, xh))
    tangent = _tangents(s, pts.xt, rot, omega_s)
    grid, it_fine = _solve_grid(pb, pts, skel, q_sk, l_sk, tangent)
    final_checks(pb, pts, grid.q, grid.sig)
    return _joint_path(pb, pts, grid, max(iterations, it_fine), xh)


def _joint_path(pb: Problem, pts: PathPoints, grid: Grid, iterations: int, xh) -> JointPath:
    """The JointPath of the solved grid (q_ss from the C2 spline of q_s)."""
    s = pts.s
    q = np.ascontiguousarray(grid.q.T)
    q_s = np.ascontiguousarray(grid.q_s.T)
    q_ss = slopes_cm(s, grid.q_s).T if s.size > 1 else np.zeros_like(q)
    return JointPath(
        s=s,
        q=q,
        q_s=q_s,
        q_ss=q_ss,
        residual=float(np.max(grid.pos)),
        iterations=iterations,
        start_distance=float(np.linalg.norm(pts.x[0] - xh[:3])),
        optimality=float(np.max(grid.opt)),
        settings=pb.settings,
        task=pb.task_components,
        orientation_residual=0.0 if grid.rot is None else float(np.max(grid.rot)),
        start_angle=_start_angle(pts.xt, xh),
    )


def _task_of(robot: Robot, orientations, task) -> tuple[str, ...]:
    """The task followed: position only without orientations."""
    if task is not None and tuple(task) not in TASKS:
        forms = ", ".join("[" + ", ".join(t) + "]" for t in TASKS)
        raise InputError(f"task {task!r} is unknown", expected=f"one of {forms}")
    if orientations is None:
        return POSITION_TASK
    return robot.task if task is None else tuple(task)


def _check_start(robot: Robot, start_q) -> np.ndarray | None:
    """start_q as (n,) floats strictly inside the limits, or None."""
    if start_q is None:
        return None
    q = np.asarray(start_q, dtype=float).reshape(-1)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise InputError(f"start_q has {q.size} values", expected=f"{robot.n} finite joint values")
    inside = (q > robot.lower) & (q < robot.upper)
    if not inside.all():
        j = int(np.argmin(inside))
        raise InputError(
            f"start_q joint {j + 1} = {q[j]:.6g} is not strictly inside its limits "
            f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}]",
            expected="a start configuration inside the joint limits",
        )
    return q


def _start_angle(xt: np.ndarray, xh: np.ndarray) -> float:
    """[rad] from the home pose's frame to the first commanded one."""
    if xt.shape[0] == 3:
        return 0.0
    rel = matrices(xt[:, :1])[0] @ matrices(xh[:, None])[0].T
    return float(Rotation.from_matrix(rel).magnitude())


def _tangents(s, xt, rot, omega_s) -> np.ndarray:
    """(3, M) dx/ds from the C2 spline of the positions, with (3, M) omega_s
    below it when the task has orientation rows: (6, M)."""
    m_pts = s.size
    tangent = slopes_cm(s, np.ascontiguousarray(xt[:3])) if m_pts > 1 else np.zeros((3, 1))
    if rot is None:
        return tangent
    if omega_s is None:
        omega = rotation_rates(s, rot)
    else:
        omega = np.asarray(omega_s, dtype=float)
        if omega.shape != (m_pts, 3) or not np.all(np.isfinite(omega)):
            raise InputError(f"omega_s has shape {omega.shape}", expected=f"finite ({m_pts}, 3)")
        omega = omega.T
    return np.concatenate([tangent, omega])


def _pick_skeleton(s: np.ndarray, step: float) -> np.ndarray:
    """Grid indices of the skeleton: every ``step`` [m] (in median grid
    steps) and the last point."""
    m_pts = s.size
    if m_pts <= 2:
        return np.arange(m_pts)
    ds = float(np.median(np.diff(s)))
    stride = max(1, int(round(step / ds))) if ds > 0 else 1
    idx = np.arange(0, m_pts, stride)
    if idx[-1] != m_pts - 1:
        idx = np.append(idx, m_pts - 1)
    return idx


@dataclass(frozen=True, kw_only=True, eq=False)
class _Lanes:
    """The skeleton cut into lanes of ``length`` steps.

    Attributes
    ----------
    length, count : int, steps per lane and lanes
    starts : (C,) skeleton index of each lane's start
    tgt_idx : (L, C) skeleton index of each step's target (padded with the last)
    """

    length: int
    count: int
    starts: np.ndarray
    tgt_idx: np.ndarray

    @classmethod
    def of(cls, k_pts: int, st: IKSettings) -> _Lanes:
        steps = k_pts - 1
        if steps <= st.single_lane_steps:
            length, count = max(steps, 0), 1
        else:
            length = st.lane_steps
            count = math.ceil(steps / length)
        starts = np.arange(count) * length
        tgt_idx = np.minimum(starts[None, :] + np.arange(1, length + 1)[:, None], k_pts - 1)
        return cls(length=length, count=count, starts=starts, tgt_idx=tgt_idx)


def _solve_skeleton(pb: Problem, pts: PathPoints, skel, home) -> tuple:
    """The criterion's optimum at the skeleton points by continuation from
    home, in lanes. Returns q (n, K), lam (m, K) and the most iterations."""
    qh, lh, xh = home
    xs = pts.xt[:, skel]  # (k, K)
    lanes = _Lanes.of(skel.size, pb.settings)
    # Lane starts: continuation from home along straight lines.
    # Only the path start needs its straight line from home to succeed; the
    # other lane starts are hints for the parallel sweep (the chain fills a
    # missing one from its predecessor's end), not worth sub-steps.
    levels = np.full(lanes.count, _LANE_START_LEVELS)
    levels[0] = pb.settings.substep_levels
    qs_h, ls_h, ok_st, fail_st, tg_h, it_h = from_home(pb, qh, lh, xh, xs[:, lanes.starts], levels)
    if not ok_st[0]:
        raise approach_error(pb, pts, qh, xh, qs_h[:, :, 0], tg_h[:, :, 0], int(fail_st[0]))
    sweep = _Sweep(pb, lanes, xs, qs_h[-1], ls_h[-1], ok_st)
    sweep.run(pts, skel)
    n, k_pts = pb.robot.n, skel.size
    q_sk = np.empty((n, k_pts))
    l_sk = np.empty((pb.m, k_pts))
    q_sk[:, 0], l_sk[:, 0] = sweep.q_st[:, 0], sweep.l_st[:, 0]
    if lanes.length:
        valid = lanes.tgt_idx <= k_pts - 1
        q_sk[:, lanes.tgt_idx[valid]] = sweep.qs.transpose(1, 0, 2)[:, valid]
        l_sk[:, lanes.tgt_idx[valid]] = sweep.ls.transpose(1, 0, 2)[:, valid]
    iterations = int(max(np.max(sweep.iters, initial=0), np.max(it_h, initial=0)))
    return q_sk, l_sk, iterations


class _Sweep:
    """The lanes swept side by side and chained: a lane whose start
    disagrees with its predecessor's end (or has none) is re-swept from that
    end, so the result is the continuation from home along the path."""

    def __init__(self, pb: Problem, lanes: _Lanes, xs, q_st, l_st, have):
        n, c = pb.robot.n, lanes.count
        self.pb, self.lanes, self.xs = pb, lanes, xs
        self.q_st, self.l_st = q_st, l_st  # (n | m, C) lane starts
        self.have = have.copy()  # lanes with a start
        # Step targets per lane, padded with the last point.
        self.targets = xs[:, lanes.tgt_idx].transpose(1, 0, 2)  # (L, k, C)
        self.qs = np.full((lanes.length, n, c), np.nan)
        self.ls = np.full((lanes.length, pb.m, c), np.nan)
        self.fail = np.zeros(c, dtype=np.int64)
        self.iters = np.zeros(c, dtype=np.int64)

    def run(self, pts: PathPoints, skel) -> None:
        """Sweep until every lane is certified and tracked to its end."""
        lanes = self.lanes
        todo = np.nonzero(self.have)[0] if lanes.length else np.zeros(0, dtype=np.int64)
        while lanes.length:
            if todo.size:
                self._sweep(todo)
            good, cons, cert = self._chain()
            done = cert & good
            if done.all():
                return
            c0 = int(np.argmin(done))
            if cert[c0]:
                raise self._failure(pts, skel, c0)
            redo = self._redo(good, cons, c0)
            self.q_st[:, redo] = self.qs[-1][:, redo - 1]
            self.l_st[:, redo] = self.ls[-1][:, redo - 1]
            self.have[redo] = True
            todo = redo

    @staticmethod
    def _redo(good, cons, c0: int) -> np.ndarray:
        """(R,) lanes to re-sweep from their predecessor's end: from c0 on, each
        whose predecessor is good but whose start disagrees (or is missing),
        when the predecessor's own start agrees with its predecessor (or it is
        lane 0). A predecessor that disagrees is re-swept itself this round and
        its end will move: starting from that end now would only overwrite a
        lane's own start (from home, mostly on the path's branch already) with
        a wrong one, and the fix would then crawl one lane a round to the end."""
        settled = np.concatenate([[True], cons[1:-1]])  # of the predecessors 0..C-2
        redo = np.nonzero(np.concatenate([[False], good[:-1] & settled & ~cons[1:]]))[0]
        return redo[redo >= c0]

    def _sweep(self, lanes: np.ndarray) -> None:
        starts = self.lanes.starts[lanes]
        qq, ll, ff, ii = track_path(
            self.pb,
            self.q_st[:, lanes],
            self.l_st[:, lanes],
            self.xs[:, starts],
            self.targets[:, :, lanes],
        )
        self.qs[:, :, lanes], self.ls[:, :, lanes], self.fail[lanes], self.iters[lanes] = (
            qq,
            ll,
            ff,
            ii,
        )

    def _chain(self) -> tuple:
        """good: tracked to its end from its start; cons: the start agrees
        with the predecessor's end; cert: the lane starts on the
        continuation from home along the path."""
        n_lanes = self.lanes.count
        good = self.have & (self.fail == self.lanes.length)
        end_q = self.qs[-1]  # (n, C)
        cons = np.zeros(n_lanes, dtype=bool)
        if n_lanes > 1:
            with np.errstate(invalid="ignore"):
                diff = np.max(
                    np.abs(end_q[:, :-1] - self.q_st[:, 1:]) / self.pb.crit.r[:, None], axis=0
                )
            cons[1:] = good[:-1] & self.have[1:] & (diff <= self.pb.settings.consistency_tol)
        cert = np.concatenate([[True], np.logical_and.accumulate(good[:-1] & cons[1:])])
        return good, cons, cert

    def _failure(self, pts: PathPoints, skel, c0: int):
        """A lane with a certified start failed: the path fails in it."""
        t = int(self.fail[c0])
        tgt_idx, starts = self.lanes.tgt_idx, self.lanes.starts
        k_fail = int(tgt_idx[t, c0])
        k_good = int(starts[c0]) if t == 0 else int(tgt_idx[t - 1, c0])
        q_good = self.q_st[:, c0] if t == 0 else self.qs[t - 1, :, c0]
        l_good = self.l_st[:, c0] if t == 0 else self.ls[t - 1, :, c0]
        return first_failure(self.pb, pts, skel[k_good], skel[k_fail], q_good, l_good)


def _solve_grid(pb: Problem, pts: PathPoints, skel, q_sk, l_sk, tangent) -> tuple[Grid, int]:
    """Every grid point: the skeleton's sensitivities, the points between
    interpolated and polished by Newton, bad segments re-solved."""
    m_pts = pts.s.size
    grid = Grid(pb.robot.n, pb.m, m_pts)
    grid.q[:, skel], grid.lam[:, skel] = q_sk, l_sk
    # Skeleton points: residuals, sigma and the exact q_s (converged already).
    nw = newton_blocks(
        pb, q_sk, l_sk, pts.xt[:, skel], want_sigma=True, max_iter=2, tangent=tangent[:, skel]
    )
    if not nw.ok.all():  # pragma: no cover - skeleton points were converged
        i = int(skel[np.argmin(nw.ok)])
        raise unreachable_error(pb, pts, i, grid.q[:, max(i - 1, 0)])
    grid.put(skel, nw)
    fine = np.ones(m_pts, dtype=bool)
    fine[skel] = False
    fine_idx = np.nonzero(fine)[0]
    iterations = 0
    if fine_idx.size:
        bad, iterations = polish_fine(pb, pts, tangent, skel, fine_idx, grid)
        if bad.size:
            refine_segments(pb, pts, skel, tangent, grid, bad)
    return grid, iterations
