"""Joint space along the path: IK on the planning grid, joint limits as scheduler constraints.

The joint path q(s) is solved once on the scheduler's geometric grid, so it
and its derivatives q_s, q_ss do not depend on the schedule. Joint limits
enter the look-ahead through the same interface as the Cartesian ones:
|q_s|*s' <= vmax_j is a speed limit and |q_s*s'' + q_ss*s'^2| <= amax_j two
linear (s'', s'^2) rows per joint. After sampling, the servo's view (finite
differences of the polished joint setpoints) is verified and the feed is
lowered where a joint would exceed its limit by more than the slack.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nurbscli.constants import BIND_FRACTION, JOINT_CHECK_MARGIN, LIMIT_CHECK_SLACK
from nurbscli.plan.constraints import Limits, joint_bounds
from nurbscli.errors import InfeasibleError
from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.plan.grid import PathGrid, build_grid
from nurbscli.plan.setpoints import Setpoints
from nurbscli.job.summary import binding_shares, binding_spans


@dataclass(kw_only=True, eq=False)
class JointContext:
    """The robot's part of one interpolation (holds the solved joint path)."""

    robot: object
    curve: NurbsCurve
    limits: Limits
    mode: str = "slow"
    path: object | None = None
    _last: tuple | None = field(default=None, repr=False)

    # -- constraints for the scheduler ----------------------------------------
    def solve(self, grid: PathGrid):
        from nurbscli.robot.ik import singular_check, solve_path

        if (
            self.path is None
            or len(self.path.s) != len(grid.s)
            or not np.array_equal(self.path.s, grid.s)
        ):
            self.path = solve_path(self.robot, grid.s, grid.point)
            if self.mode == "slow":
                singular_check(self.path, self.robot, self.limits.vmax)
        return self.path

    def constraints(self, grid: PathGrid):
        """(speed limit (M,) [m/s], [LinearBounds]) from the joints' vmax and amax."""
        from nurbscli.robot.ik import feed_limit_from_joints

        path = self.solve(grid)
        speed = feed_limit_from_joints(path, self.robot.vmax)
        amax = self.robot.amax
        bounds = [joint_bounds(path.q_s, path.q_ss, amax)] if np.isfinite(amax).any() else []
        return speed, bounds

    # -- setpoints --------------------------------------------------------------
    def joints(self, sp: Setpoints) -> tuple[np.ndarray, float]:
        from nurbscli.robot.ik import joints_at

        if self._last is not None and self._last[0] is sp:
            return self._last[1], self._last[2]
        q, residual = joints_at(self.robot, self.path, sp.s, sp.xyz)
        self._last = (sp, q, residual)
        return q, residual

    def violations(self, sp: Setpoints) -> tuple[np.ndarray, np.ndarray]:
        """Setpoint segments whose finite-difference joint rates exceed the limits.

        Returns (indices k of segments ending at k, speed factors < 1 there).
        """
        q, _ = self.joints(sp)
        T = self.limits.period
        vmax, amax = self.robot.vmax, self.robot.amax
        aim = 1.0 + JOINT_CHECK_MARGIN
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
        return bad, factor[bad]

    def first_violation(self, sp: Setpoints) -> None:
        """--joint-limits error: raise at the first joint over its limit (with the slack)."""
        q, _ = self.joints(sp)
        T = self.limits.period
        slack = 1.0 + LIMIT_CHECK_SLACK
        names = [f"q{j + 1}" for j in range(q.shape[1])]
        # the robot stands before the first setpoint and after the last: without
        # --amax the feed jumps there, and so do the joint speeds
        standing = np.concatenate([q[:1], q, q[-1:]])
        # index k of either difference below belongs to setpoint k
        checks = [
            ("speed", np.abs(np.diff(standing, axis=0))[:-1] / T, self.robot.vmax),
            ("acceleration", np.abs(np.diff(standing, 2, axis=0)) / T**2, self.robot.amax),
        ]
        first = None
        for label, value, lim in checks:
            over = value > slack * lim[None, :]
            if over.any():
                k, j = np.argwhere(over)[0]
                if first is None or k < first[0]:
                    first = (k, j, label, value[k, j], lim[j])
        if first is not None:
            k, j, label, value, lim = first
            unit = "rad" if self.robot.revolute[j] else "m"
            power = "/s" if label == "speed" else "/s^2"
            ends = k in (0, len(q) - 1) and self.limits.amax is None
            hint = (
                "--amax, so that the move starts and stops at rest, " if ends else "a slower job, "
            )
            raise InfeasibleError(
                f"joint {names[j]} {label} {value:.4g} {unit}{power} exceeds its limit {lim:.4g} {unit}{power} "
                f"at t = {sp.t[k]:.4f} s (setpoint {k}, position {np.round(sp.xyz[k] * 1e3, 3).tolist()} mm)",
                expected=f"{hint}or --joint-limits slow to lower the feed where a joint needs it",
            )

    def attach(self, sp: Setpoints, plan) -> tuple[Setpoints, dict]:
        """Joint columns and the joint part of the summary."""
        if self.path is None:
            grid = (
                plan.grid
                if plan is not None
                else build_grid(
                    self.curve, max(self.limits.vmax * self.limits.period, self.curve.length / 2000)
                )
            )
            self.solve(grid)
        if self.mode == "error":
            self.first_violation(sp)
        q, residual = self.joints(sp)
        path = self.path
        q_s = np.column_stack([np.interp(sp.s, path.s, path.q_s[:, j]) for j in range(q.shape[1])])
        q_ss = np.column_stack(
            [np.interp(sp.s, path.s, path.q_ss[:, j]) for j in range(q.shape[1])]
        )
        dq = q_s * sp.feed[:, None]
        ddq = q_s * sp.accel[:, None] + q_ss * np.square(sp.feed)[:, None]
        names = [f"q{j + 1}" for j in range(q.shape[1])]
        units = ["rad" if r else "m" for r in self.robot.revolute]
        out = sp.with_joints(q, dq, ddq, names, units)
        T = self.limits.period
        fd_dq = np.abs(np.diff(q, axis=0)) / T
        fd_ddq = np.abs(np.diff(q, 2, axis=0)) / T**2
        vmax, amax = self.robot.vmax, self.robot.amax
        near = 1.0 - BIND_FRACTION
        # per setpoint: the segment ending there, the second difference centred there
        v_mask = np.concatenate([[False], (fd_dq >= near * vmax[None, :]).any(axis=1)])
        a_mask = np.concatenate([[False], (fd_ddq >= near * amax[None, :]).any(axis=1), [False]])
        masks = {"joint_vmax": v_mask, "joint_amax": a_mask}
        summary = {
            "robot": self.robot.name,
            "ik_max_residual": float(max(residual, path.residual)),
            "ik_iterations": int(path.iterations),
            "ik_optimality": float(getattr(path, "optimality", 0.0)),
            "start_distance": float(path.start_distance),
            "joint_extremes": {
                n: {
                    "min": float(q[:, j].min()),
                    "max": float(q[:, j].max()),
                    "max_abs_speed": float(fd_dq[:, j].max()),
                    "max_abs_accel": float(fd_ddq[:, j].max()) if len(fd_ddq) else 0.0,
                    "unit": units[j],
                }
                for j, n in enumerate(names)
            },
            "joint_binding_share": binding_shares(masks),
            "joint_binding_spans": binding_spans(sp.t, masks),
        }
        return out, summary

    def meta(self) -> dict:
        robot = self.robot
        return {
            "robot": robot.name,
            "joint_vmax": [None if not np.isfinite(v) else float(v) for v in robot.vmax],
            "joint_amax": [None if not np.isfinite(a) else float(a) for a in robot.amax],
            "joint_lower": robot.lower.tolist(),
            "joint_upper": robot.upper.tolist(),
        }
