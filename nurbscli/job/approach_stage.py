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
from nurbscli.plan.rows import concat_rows, take_rows
from nurbscli.plan.setpoints import SetpointMeta, Setpoints
from nurbscli.robot.kinematics import fk, jacobian, tool_positions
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
    tool=None,
) -> tuple[Setpoints, Summary, SetpointMeta]:
    """The setpoints with the approach rows (when asked for), and the summary
    and metadata that say so; the summary's end state in any case.

    ``starts_at_rest`` is whether the path's first setpoint is at rest (the
    look-ahead with amax): without it the approach's rest is followed by a
    feed step, and a warning says so. ``tool`` (the job's Limits) bounds the
    tool's Cartesian speed and acceleration on the approach too.
    """
    first = take_rows(sp, 0, 1)
    args = (robot, first, sp, summary, meta, start, period)
    rows, summary, meta = finish_stream(*args, starts_at_rest=starts_at_rest, tool=tool)
    return (sp if rows is None else concat_rows([rows, sp])), summary, meta


def finish_stream(
    robot: Robot,
    first: Setpoints,
    last: Setpoints,
    summary: Summary,
    meta: SetpointMeta,
    start: Start | None,
    period: float,
    *,
    starts_at_rest: bool = True,
    tool=None,
) -> tuple[Setpoints | None, Summary, SetpointMeta]:
    """:func:`finish_joints` for a run read in chunks: from its ``first``
    setpoint (one row: the joints, the orientation) and its ``last`` chunk, the approach's rows (t = k T, the
    path's to follow from t = N T) or None, the summary and the metadata."""
    joints = summary.joints
    if start is not None and joints is not None:
        summary = replace(summary, joints=replace(joints, start="the start"))
    approach = rows = None
    if start is not None and start.approach:
        move = approach_move(robot, start.q, first.q[0], period, tool)
        rows, approach = approach_rows(robot, first, move), move
        meta = replace(meta, approach_rows=move.periods, stops=_shifted(meta.stops, move))
        if not starts_at_rest and move.periods:
            warn(
                "the approach ends at rest but the path starts at full feed (it starts "
                "from rest with --amax and the look-ahead scheduler): the joints step there"
            )
    end_q = last.q[-1]
    summary = replace(
        summary,
        end_q=[float(v) for v in end_q],
        end_pose=end_pose(robot, end_q),
        approach_duration=0.0 if approach is None else approach.duration,
    )
    return rows, summary, meta


def approach_move(
    robot: Robot, q0: np.ndarray, q1: np.ndarray, period: float, tool=None
) -> JointMove:
    """The approach from q0 to q1 under the robot's joint limits (jmax
    defaulting to 10 x amax per second) and, with ``tool`` (the job's
    Limits), the tool's Cartesian vmax and amax on the FK of the line."""
    from nurbscli.plan.approach import TOOL_SAMPLES, line_limits, tool_caps

    vmax, amax, jmax = approach_limits(robot)
    caps = None
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    if tool is not None and np.any(q1 != q0):
        sigma = np.linspace(0.0, 1.0, TOOL_SAMPLES)
        line = tool_positions(robot, q0[None, :] + sigma[:, None] * (q1 - q0)[None, :])
        joint = line_limits(q1 - q0, vmax, amax, jmax)
        caps = tool_caps(line, joint[:2], tool.vmax, tool.amax)
    return plan_approach(q0, q1, vmax=vmax, amax=amax, jmax=jmax, period=period, caps=caps)


def with_approach(robot: Robot, sp: Setpoints, move: JointMove) -> Setpoints:
    """The approach's rows k = 0..N-1 before the path's (its row N is the
    path's first setpoint), t = k T for all rows."""
    rows = approach_rows(robot, sp, move)
    if rows is None:
        return sp
    path = replace(sp, t=(move.periods + np.arange(sp.count)) * move.period)
    return concat_rows([rows, path])


def approach_rows(robot: Robot, like: Setpoints, move: JointMove) -> Setpoints | None:
    """The approach's N rows (t = k T; u, s and the rates 0; xyz = FK(q); with
    an orientation quat = FK(q)'s, signs continuous into ``like``'s first row,
    and omega the tool's angular speed |J_w(q) dq|), every other per-row
    field of ``like`` 0; None for an approach of no periods."""
    n = move.periods
    if n == 0:
        return None
    q = move.q[:-1]
    one = take_rows(like, 0, 1)
    given = {
        "t": np.arange(n) * move.period,
        "xyz": tool_positions(robot, q),
        "q": q,
        "dq": move.dq[:-1],
        "ddq": move.ddq[:-1],
    }
    if one.quat is not None:
        given["quat"] = _approach_quat(robot, q, one.quat[0])
    if one.omega is not None:
        w = np.einsum("nij,nj->ni", jacobian(robot, q)[:, 3:], move.dq[:-1])
        given["omega"] = np.sqrt(np.einsum("ni,ni->n", w, w))
    zeros = {k: np.zeros((n, *v.shape[1:])) for k, v in vars(one).items() if _per_row(v)}
    return replace(one, **{**zeros, **given})


def _approach_quat(robot: Robot, q: np.ndarray, first: np.ndarray) -> np.ndarray:
    """The approach rows' quaternions (N, 4) [w, x, y, z]: FK of their joints, signs
    continuous into the path's ``first`` (4,)."""
    from scipy.spatial.transform import Rotation

    from nurbscli.curve import continuous_signs

    rot = fk(robot, q)[..., :3, :3].reshape(-1, 3, 3)
    quat = Rotation.from_matrix(rot).as_quat()[:, [3, 0, 1, 2]]
    # backwards from the path's first row: [first, q_{N-1}, ..., q_0]
    chain = continuous_signs(np.concatenate([first[None, :], quat[::-1]]))
    sign = 1.0 if np.dot(chain[0], first) > 0 else -1.0
    return sign * chain[:0:-1]


def _per_row(value) -> bool:
    return isinstance(value, np.ndarray) and value.ndim >= 1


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
