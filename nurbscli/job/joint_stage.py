"""The robot's part of the interpolation stage: joint paths per piece, joint columns, its summary."""

from __future__ import annotations

import numpy as np

from nurbscli.errors import warn
from nurbscli.job.summary import JointExtreme, JointSummary, binding_shares
from nurbscli.modes import JointLimitPolicy
from nurbscli.plan.limits import Limits
from nurbscli.plan.setpoints import Setpoints


def solve_piece(robot, grid, limits: Limits, policy, start, settings, frames=None):
    """The joint path on one piece's grid (continued from ``start``) and its PathLimit
    sources; with ``frames`` (the piece's orientation) the robot's pose task."""
    from nurbscli.robot.ik import singular_check, solve_path
    from nurbscli.robot.joint_limits import JointLimits

    if frames is None:
        path = solve_path(robot, grid.s, grid.point, start_q=start)
    else:
        f = frames(grid.s, grid.u)
        path = solve_path(robot, grid.s, grid.point, f.rot, omega_s=f.omega_s, start_q=start)
    if policy is not JointLimitPolicy.SLOW:
        return path, ()
    singular_check(path, robot, limits.vmax)
    source = JointLimits(
        robot=robot,
        path=path,
        period=limits.period,
        margin=settings.joint_check_margin,
        frames=frames,
    )
    return path, (source,)


def piece_joints(robot, path, plan, sp: Setpoints, frames=None) -> tuple[np.ndarray, float, float]:
    """The joints at a piece's setpoints, their position and orientation residuals:
    from its plan's last check, or solved."""
    from nurbscli.robot.joint_limits import JointSamples, setpoint_joints

    checks = () if plan is None else plan.checks
    samples = next((c.data for c in checks if isinstance(c.data, JointSamples)), None)
    if samples is not None:
        return samples.q, samples.residual, samples.orientation_residual
    return setpoint_joints(robot, path, sp, frames)


def joint_columns(robot, paths, runs, joints):
    """Each piece's q, dq, ddq at its setpoints (lists of (N_i, n) arrays)."""
    from nurbscli.robot.joint_limits import joint_rates_at

    q_all, dq_all, ddq_all = [], [], []
    for path, sp, (q, *_) in zip(paths, runs, joints, strict=True):
        q_s, q_ss = joint_rates_at(path, sp.s)
        q_all.append(q)
        dq_all.append(q_s * sp.feed[:, None])
        ddq_all.append(q_s * sp.accel[:, None] + q_ss * np.square(sp.feed)[:, None])
    return q_all, dq_all, ddq_all


def joint_summary(robot, sp: Setpoints, paths, residual: float, period: float):
    """The joint part of the summary and the joints' binding masks."""
    from nurbscli.robot.joint_limits import joint_masks

    q = sp.q
    fd_dq = np.abs(np.diff(q, axis=0)) / period
    fd_ddq = np.abs(np.diff(q, 2, axis=0)) / period**2
    masks = joint_masks(robot, q, period)
    extremes = {
        name: JointExtreme(
            min=float(q[:, j].min()),
            max=float(q[:, j].max()),
            max_abs_speed=float(max(fd_dq[:, j].max(), np.abs(sp.dq[:, j]).max())),
            max_abs_accel=float(
                max(fd_ddq[:, j].max() if len(fd_ddq) else 0.0, np.abs(sp.ddq[:, j]).max())
            ),
            unit=sp.joint_units[j],
        )
        for j, name in enumerate(sp.joint_names)
    }
    summary = JointSummary(
        robot=robot.name,
        ik_max_residual=float(max(residual, *(p.residual for p in paths))),
        ik_iterations=int(max(p.iterations for p in paths)),
        ik_optimality=float(max(getattr(p, "optimality", 0.0) for p in paths)),
        start_distance=float(paths[0].start_distance),
        joint_extremes=extremes,
        joint_binding_share=binding_shares(masks),
    )
    return summary, masks


def warn_paper_joint_limits(robot, sp: Setpoints) -> None:
    """--scheduler paper ignores joint limits: say which joint goes furthest over, once."""
    ratios = []
    for label, rates, lim, unit in (
        ("vmax", sp.dq, robot.vmax, "/s"),
        ("amax", sp.ddq, robot.amax, "/s^2"),
    ):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.abs(rates) / lim[None, :]
        r = np.where(np.isfinite(r), r, 0.0)
        k, j = np.unravel_index(int(np.argmax(r)), r.shape)
        ratios.append((float(r[k, j]), label, j, k, float(lim[j]), unit))
    ratio, label, j, k, lim, unit = max(ratios)
    if ratio <= 1.0:
        return
    base = "rad" if robot.revolute[j] else "m"
    warn(
        f"--scheduler paper does not apply joint limits: joint {sp.joint_names[j]} reaches "
        f"{ratio:.1f}x of its {label} {lim:.4g} {base}{unit} at t = {sp.t[k]:.3f} s"
    )
