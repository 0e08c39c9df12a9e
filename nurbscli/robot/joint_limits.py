"""Joint space along the path: the joints' limits as a PathLimit of the planner.

The joint path q(s) is solved once on the scheduler's geometric grid, so it
and its derivatives q_s, q_ss do not depend on the schedule. Joint limits
enter the look-ahead through the same interface as the Cartesian ones:
|q_s|*s' <= vmax_j is a speed limit and |q_s*s'' + q_ss*s'^2| <= amax_j two
linear (s'', s'^2) rows per joint. After sampling, the servo's view (finite
differences of the polished joint setpoints) is checked and the feed is
lowered where a joint would exceed its limit by more than the margin.

A joint's jerk limit (the robot file's optional ``jmax``) is honoured by a
jerk-limited plan (the job's jmax given): d3q/dt3 = s' (q_s s_k + 3 q_ss s''
+ q_sss s'^2) with s_k = ds''/ds, as JerkBounds rows, q_sss the slope of the
C2 spline through q_ss; its check (third differences of the joints) is the
``jerk`` part of the Violations.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from nurbscli.constants import BIND_FRACTION, LIMIT_CHECK_SLACK
from nurbscli.errors import InfeasibleError
from nurbscli.plan.constraints import (
    JerkBounds,
    LinearBounds,
    PathConstraints,
    SpeedLimit,
    Violations,
)
from nurbscli.plan.path_grid import PathGrid
from nurbscli.plan.setpoints import Setpoints
from nurbscli.robot.ik import JointPath, feed_limit_from_joints, hermite, joints_at, spline_slopes
from nurbscli.robot.model import Robot


@dataclass(frozen=True, kw_only=True, eq=False)
class JointSamples:
    """The joints at the setpoints: q (N, n) [rad or m], the largest IK residual [m]
    and the largest orientation residual [rad] (0 for a position task)."""

    q: np.ndarray
    residual: float
    orientation_residual: float = 0.0


def joint_bounds(q_s: np.ndarray, q_ss: np.ndarray, amax: np.ndarray) -> LinearBounds:
    """|q_s*s'' + q_ss*s'^2| <= amax_j per joint, (M, 2n) rows; joints without amax are dropped."""
    keep = np.isfinite(amax)
    qs, qss, am = q_s[:, keep], q_ss[:, keep], amax[keep]
    return LinearBounds(
        a=np.hstack([qs, -qs]),
        b=np.hstack([qss, -qss]),
        c=np.concatenate([am, am])[None, :],
        name="joint_amax",
    )


def joint_jerk_bounds(s: np.ndarray, q_s: np.ndarray, q_ss: np.ndarray, jmax) -> JerkBounds:
    """|s' (q_s s_k + 3 q_ss s'' + q_sss s'^2)| <= jmax_j per joint with a jerk
    limit, (M, n') rows; q_sss is the slope of the C2 spline through q_ss (s (M,))."""
    keep = np.isfinite(jmax)
    q_sss = spline_slopes(s, q_ss[:, keep])
    return JerkBounds(
        k=q_s[:, keep],
        a=3.0 * q_ss[:, keep],
        x=q_sss,
        c=np.asarray(jmax)[keep][None, :],
        name="joint_jmax",
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class JointLimits:
    """The robot's joint vmax/amax as a PathLimit, on a joint path solved on the grid.

    Attributes
    ----------
    robot : Robot
    path : JointPath solved on the planning grid
    period : float [s] the servo period
    margin : float, the share a finite-difference rate may exceed its limit
        by before the feed is lowered there (below the 1 % acceptance slack)
    frames : callable (s, u) -> an object with ``rot`` (N, 3, 3), optional
        The commanded tool frame at a piece's setpoints, for a path solved
        with orientations (its task beyond the position)
    """

    robot: Robot
    path: JointPath
    period: float
    margin: float
    frames: object = None

    def on_grid(self, grid: PathGrid) -> PathConstraints:
        """Speed limits and (s'', s'^2) rows from the joints' vmax and amax on ``grid``.

        On another grid of the same stretch (the lower bound's finer one) the
        solved joint path is interpolated (q_s as the cubic Hermite with
        slopes q_ss, q_ss linearly), not solved again.
        """
        path = self.path
        if len(path.s) != len(grid.s) or not np.array_equal(path.s, grid.s):
            path = resampled(path, grid.s)
        speeds = (
            SpeedLimit(name="joint_vmax", limit=feed_limit_from_joints(path, self.robot.vmax)),
        )
        amax = self.robot.amax
        bounds = (joint_bounds(path.q_s, path.q_ss, amax),) if np.isfinite(amax).any() else ()
        jmax = self.robot.jmax
        jerks = ()
        if np.isfinite(jmax).any():
            jerks = (joint_jerk_bounds(path.s, path.q_s, path.q_ss, jmax),)
        return PathConstraints(speeds=speeds, bounds=bounds, jerks=jerks)

    def check(self, sp: Setpoints) -> Violations:
        """Setpoint segments whose finite-difference joint rates exceed the limits.

        Returns the segments k (ending at setpoint k) and the speed factors < 1
        there, with the joints computed on the way (a :class:`JointSamples`).
        """
        q, residual, rot_res = setpoint_joints(self.robot, self.path, sp, self.frames)
        T = self.period
        vmax, amax = self.robot.vmax, self.robot.amax
        aim = 1.0 + self.margin
        dq = np.abs(np.diff(q, axis=0)) / T  # segment k-1..k
        ddq = np.abs(np.diff(q, 2, axis=0)) / T**2  # centred on k
        with np.errstate(divide="ignore", invalid="ignore"):
            rv = np.min(np.where(np.isfinite(vmax), vmax / dq, np.inf), axis=1)
            ra = np.min(np.where(np.isfinite(amax), amax / ddq, np.inf), axis=1)
        factor = np.ones(len(sp.t))
        factor[1:] = np.minimum(factor[1:], np.where(rv * aim < 1.0, rv, 1.0))
        acc_factor = np.where(ra * aim < 1.0, np.sqrt(ra), 1.0)
        factor[1:-1] = np.minimum(factor[1:-1], acc_factor)
        factor[2:] = np.minimum(factor[2:], acc_factor)
        bad = np.flatnonzero(factor < 1.0)
        samples = JointSamples(q=q, residual=residual, orientation_residual=rot_res)
        return Violations(index=bad, factor=factor[bad], data=samples, jerk=self._jerk_check(q))

    def _jerk_check(self, q: np.ndarray) -> Violations | None:
        """Third differences of the joints over their jmax (index: the last
        setpoint of the difference; factor (jmax/jerk)^(1/3))."""
        jmax = self.robot.jmax
        if not np.isfinite(jmax).any() or len(q) < 4:
            return None
        d3 = np.abs(np.diff(q, 3, axis=0)) / self.period**3
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.min(np.where(np.isfinite(jmax), jmax / d3, np.inf), axis=1)
        bad = np.flatnonzero(ratio * (1.0 + self.margin) < 1.0)
        return Violations(index=bad + 3, factor=np.cbrt(ratio[bad]), span=3)


def setpoint_joints(robot: Robot, path: JointPath, sp: Setpoints, frames=None):
    """(q (N, n), position residual [m], orientation residual [rad]) at a piece's
    setpoints, with the commanded frames ``frames(s, u).rot`` when given."""
    if frames is None:
        q, residual = joints_at(robot, path, sp.s, sp.xyz)
        return q, residual, 0.0
    rot = frames(sp.s, sp.u).rot
    return joints_at(robot, path, sp.s, sp.xyz, rot, return_orientation=True)


def joint_rates_at(path: JointPath, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q_s and q_ss of the joint path at arc lengths s, (N, n) each: q_s the
    cubic Hermite with slopes q_ss (error ~h^4), q_ss the linear interpolation."""
    q_s = hermite(path.s, path.q_s, path.q_ss, s)
    q_ss = np.column_stack([np.interp(s, path.s, path.q_ss[:, j]) for j in range(path.q.shape[1])])
    return q_s, q_ss


def resampled(path: JointPath, s: np.ndarray) -> JointPath:
    """The joint path's rates on other nodes of the same stretch (q by Hermite too)."""
    q_s, q_ss = joint_rates_at(path, s)
    return replace(path, s=s, q=hermite(path.s, path.q, path.q_s, s), q_s=q_s, q_ss=q_ss)


def joint_names(robot: Robot) -> list[str]:
    """The joints' names (the robot file's, q<i> where a joint has none): the
    setpoints' ``joint_names`` metadata, the ROS output's and the messages'
    (the setpoint columns stay q1..qn)."""
    return list(robot.joint_names)


def joint_units(robot: Robot) -> list[str]:
    return ["rad" if r else "m" for r in robot.revolute]


def first_violation(robot: Robot, sp: Setpoints, q: np.ndarray, amax_given: bool) -> None:
    """--joint-limits error: raise at the first joint over its limit (with the slack).

    The robot stands before the first setpoint and after the last: without
    an acceleration bound the feed jumps there, and so do the joint speeds.
    """
    T = float(sp.t[1] - sp.t[0])
    slack = 1.0 + LIMIT_CHECK_SLACK
    standing = np.concatenate([q[:1], q, q[-1:]])
    # index k of either difference below belongs to setpoint k
    checks = [
        ("speed", np.abs(np.diff(standing, axis=0))[:-1] / T, robot.vmax),
        ("acceleration", np.abs(np.diff(standing, 2, axis=0)) / T**2, robot.amax),
    ]
    first = None
    for label, value, lim in checks:
        over = value > slack * lim[None, :]
        if over.any():
            k, j = np.argwhere(over)[0]
            if first is None or k < first[0]:
                first = (k, j, label, value[k, j], lim[j])
    if first is None:
        return
    k, j, label, value, lim = first
    unit = "rad" if robot.revolute[j] else "m"
    power = "/s" if label == "speed" else "/s^2"
    ends = k in (0, len(q) - 1) and not amax_given
    hint = "{amax}, so that the move starts and stops at rest, " if ends else "a slower job, "
    raise InfeasibleError(
        f"joint {joint_names(robot)[j]} {label} {value:.4g} {unit}{power} exceeds its limit {lim:.4g} {unit}{power} "
        f"at t = {sp.t[k]:.4f} s (setpoint {k}, position {np.round(sp.xyz[k] * 1e3, 3).tolist()} mm)",
        expected=f"{hint}or {{joint_limits}} slow to lower the feed where a joint needs it",
        fields=("joint_limits", "amax"),
    )


def with_joints(sp: Setpoints, robot: Robot, path: JointPath, q: np.ndarray) -> Setpoints:
    """The setpoints with joint columns: q, dq = q_s*feed, ddq = q_s*accel + q_ss*feed^2.

    q_s between the grid's nodes is the cubic Hermite of q_s with slopes q_ss
    (error ~h^4), q_ss the linear interpolation.
    """
    q_s, q_ss = joint_rates_at(path, sp.s)
    dq = q_s * sp.feed[:, None]
    ddq = q_s * sp.accel[:, None] + q_ss * np.square(sp.feed)[:, None]
    return sp.with_joints(q, dq, ddq, joint_names(robot), joint_units(robot))


def joint_masks(robot: Robot, q: np.ndarray, period: float) -> dict[str, np.ndarray]:
    """Where a joint limit binds, per setpoint: the segment ending there, the
    second difference centred there (within BIND_FRACTION of the limit)."""
    near = 1.0 - BIND_FRACTION
    fd_dq = np.abs(np.diff(q, axis=0)) / period
    fd_ddq = np.abs(np.diff(q, 2, axis=0)) / period**2
    v_mask = np.concatenate([[False], (fd_dq >= near * robot.vmax[None, :]).any(axis=1)])
    a_mask = np.concatenate([[False], (fd_ddq >= near * robot.amax[None, :]).any(axis=1), [False]])
    return {"joint_vmax": v_mask, "joint_amax": a_mask}
