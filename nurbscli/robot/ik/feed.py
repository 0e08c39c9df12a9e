"""Path speed allowed by the joint speed limits, and the singularity check on it."""

from __future__ import annotations

import math

import numpy as np

from nurbscli.errors import InputError
from nurbscli.robot.ik.diagnose import PathPointError, fmt_mm
from nurbscli.robot.ik.jointpath import JointPath
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.ik.singularity import describe_singularity
from nurbscli.robot.ik.targets import pack
from nurbscli.robot.kinematics import fk
from nurbscli.robot.model import Robot


def feed_limit_from_joints(path: JointPath, vmax_joint) -> np.ndarray:
    """Path speed allowed by the joint speed limits.

    Parameters
    ----------
    path : JointPath
    vmax_joint : (n,) [rad/s or m/s] joint speed limits (inf: no limit)

    Returns
    -------
    (M,) [m/s] min_j vmax_j / |dq_j/ds| (inf where no joint limits the feed)
    """
    v = np.asarray(vmax_joint, dtype=float).reshape(-1)
    if v.shape != (path.q.shape[1],):
        raise InputError(
            f"vmax_joint has {v.size} values", expected=f"{path.q.shape[1]}, one per joint"
        )
    if np.any(np.isnan(v)) or np.any(v <= 0):
        raise InputError(
            f"vmax_joint {v.tolist()} has non-positive values", expected="vmax > 0 (inf for none)"
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isinf(v)[None, :], np.inf, v[None, :] / np.abs(path.q_s))
    return np.min(ratio, axis=1)


def singular_check(
    path: JointPath, robot: Robot, vmax_cart: float, *, settings: IKSettings | None = None
) -> np.ndarray:
    """Raise where the joint-limited feed collapses (a singularity).

    Parameters
    ----------
    path : JointPath
    robot : Robot (its joint vmax; joints without one do not limit)
    vmax_cart : float [m/s] the job's Cartesian speed limit
    settings : IKSettings, optional (default: those ``path`` was solved with)

    Returns
    -------
    (M,) [m/s] the joint-limited feed, when nowhere below
    singular_feed_fraction * vmax_cart.

    Raises
    ------
    PathPointError (an InfeasibleError)
        Naming the first grid point (index, s, position in mm) where the
        feed the joints allow is below singular_feed_fraction * vmax_cart,
        and the kind of singularity near it.
    """
    if not (isinstance(vmax_cart, int | float) and math.isfinite(vmax_cart) and vmax_cart > 0):
        raise InputError(f"vmax_cart = {vmax_cart!r}", expected="a finite speed > 0 [m/s]")
    fraction = (path.settings if settings is None else settings).singular_feed_fraction
    feed = feed_limit_from_joints(path, robot.vmax)
    floor = fraction * vmax_cart
    low = np.nonzero(feed < floor)[0]
    if low.size:
        i = int(low[0])
        pose = fk(robot, path.q[i])
        pb = Problem.of(robot, path.settings, path.task)
        rot = pose[None, :3, :3] if pb.k > 3 else None
        xt = pack(pose[None, :3, 3], rot, pb.task.tool_rot)[:, 0]
        kind, joints = describe_singularity(pb, path.q[i], xt)
        j = int(np.argmax(np.abs(path.q_s[i]) / robot.vmax))
        raise PathPointError(
            f"path point {i} (s = {path.s[i]:.6g} m, at {fmt_mm(pose[:3, 3])}) is singular ({kind}): "
            f"joint {j + 1} needs {abs(path.q_s[i, j]):.4g} per m of path, so the joint speed "
            f"limits allow only {1e3 * feed[i]:.4g} mm/s (< {fraction:g} x {1e3 * vmax_cart:g} mm/s)",
            expected="a path away from singular configurations",
            index=i,
            s=path.s[i],
            position=pose[:3, 3],
            kind="singular",
            joints=joints,
        )
    return feed
