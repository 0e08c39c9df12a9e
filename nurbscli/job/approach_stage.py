"""The robot's last part of the interpolation stage: the approach move and the end state.

With ``approach`` the setpoints begin with the synchronized jerk-limited
joint-space move (:func:`nurbscli.plan.plan_approach`) from the start to the
joints of the first setpoint, ending at rest; its rows (formats-2 section 4)
have u = 0, s = 0, x, y, z = FK(q) and feed to chord_error 0, and the path's
rows follow, t = k T throughout. The summary (of the path, as without the
approach) gains ``approach_duration``, ``end_q`` and ``end_pose``; the
metadata ``approach_rows``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nurbscli.errors import warn
from nurbscli.job.start import Start, approach_limits
from nurbscli.job.summary import EndPose, Summary
from nurbscli.plan.approach import JointMove, plan_approach
from nurbscli.plan.setpoints import SetpointMeta, Setpoints
from nurbscli.robot.kinematics import fk, tool_positions
from nurbscli.robot.model import Robot


def finish_joints(
    robot: Robot,
    sp: Setpoints,
    summary: Summary,
    meta: SetpointMeta,
    start: Start | None,
    period: float,
    *,
    starts_at_rest: bool = True,
) -> tuple[Setpoints, Summary, SetpointMeta]:
    """The setpoints with the approach rows (when asked for), and the summary
    and metadata that say so; the summary's end state in any case.

    ``starts_at_rest`` is whether the path's first setpoint is at rest (the
    look-ahead with amax): without it the approach's rest is followed by a
    feed step, and a warning says so.
    """
    joints = summary.joints
    if start is not None and joints is not None:
        summary = replace(summary, joints=replace(joints, start="the start"))
    approach = None
    if start is not None and start.approach:
        move = approach_move(robot, start.q, sp.q[0], period)
        sp, approach = with_approach(robot, sp, move), move
        meta = replace(meta, approach_rows=move.periods, stops=_shifted(meta.stops, move))
        if not starts_at_rest and move.periods:
            warn(
                "the approach ends at rest but the path starts at full feed (it starts "
                "from rest with --amax and the look-ahead scheduler): the joints step there"
            )
    summary = replace(
        summary,
        end_q=[float(v) for v in sp.q[-1]],
        end_pose=end_pose(robot, sp.q[-1]),
        approach_duration=0.0 if approach is None else approach.duration,
    )
    return sp, summary, meta


def approach_move(robot: Robot, q0: np.ndarray, q1: np.ndarray, period: float) -> JointMove:
    """The approach from q0 to q1 under the robot's joint limits (jmax
    defaulting to 10 x amax per second)."""
    vmax, amax, jmax = approach_limits(robot)
    return plan_approach(q0, q1, vmax=vmax, amax=amax, jmax=jmax, period=period)


def with_approach(robot: Robot, sp: Setpoints, move: JointMove) -> Setpoints:
    """The approach's rows k = 0..N-1 before the path's (its row N is the
    path's first setpoint), t = k T for all rows."""
    n = move.periods
    if n == 0:
        return sp
    q = move.q[:-1]
    zeros = np.zeros(n)

    def cat(rows, path):
        return np.concatenate([rows, path])

    return Setpoints(
        t=np.arange(n + sp.count) * move.period,
        u=cat(zeros, sp.u),
        s=cat(zeros, sp.s),
        xyz=cat(tool_positions(robot, q), sp.xyz),
        feed=cat(zeros, sp.feed),
        accel=cat(zeros, sp.accel),
        accel_normal=cat(zeros, sp.accel_normal),
        jerk=cat(zeros, sp.jerk),
        chord_error=cat(zeros, sp.chord_error),
        q=cat(q, sp.q),
        dq=cat(move.dq[:-1], sp.dq),
        ddq=cat(move.ddq[:-1], sp.ddq),
        joint_names=sp.joint_names,
        joint_units=sp.joint_units,
        **_approach_orientation(robot, q, sp),
    )


def _approach_orientation(robot: Robot, q: np.ndarray, sp: Setpoints) -> dict:
    """The approach rows' quat (FK of their joints, signs continuous into the
    path's) and omega (0, as their feed), when the path has an orientation."""
    if sp.quat is None:
        return {}
    from scipy.spatial.transform import Rotation

    from nurbscli.curve import continuous_signs

    rot = fk(robot, q)[..., :3, :3].reshape(-1, 3, 3)
    quat = Rotation.from_matrix(rot).as_quat()[:, [3, 0, 1, 2]]
    joined = continuous_signs(np.concatenate([quat[::-1], sp.quat[:1]]))[::-1]
    sign = 1.0 if np.dot(joined[-1], sp.quat[0]) > 0 else -1.0
    return {
        "quat": np.concatenate([sign * joined[:-1], sp.quat]),
        "omega": np.concatenate([np.zeros(len(q)), sp.omega]),
    }


def _shifted(stops: list | None, move: JointMove) -> list | None:
    """The stops' [t, u] with t after the approach."""
    if not stops:
        return stops
    return [[t + move.duration, u] for t, u in stops]


def end_pose(robot: Robot, q: np.ndarray) -> EndPose:
    """The tool's world pose at joints q: xyz [m], quaternion [w, x, y, z], w >= 0."""
    from scipy.spatial.transform import Rotation

    pose = fk(robot, np.asarray(q, dtype=float))
    x, y, z, w = Rotation.from_matrix(pose[:3, :3]).as_quat()
    quat = np.array([w, x, y, z])
    if quat[0] < 0 or (quat[0] == 0 and quat[np.flatnonzero(quat)[0]] < 0):
        quat = -quat
    return EndPose(xyz=[float(v) for v in pose[:3, 3]], quat=[float(v) + 0.0 for v in quat])
