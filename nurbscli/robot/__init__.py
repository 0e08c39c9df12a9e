"""Robots: the D-H model, its kinematics, IK along a path (``ik``) and joint limits.

The contract of the package:

* :class:`Robot`, :class:`Joint` (the D-H model, SI units), with
  :func:`transform_from_xyz_rpy`, :func:`rpy_from_rotation`, :func:`rot_x`,
  :func:`rot_y`, :func:`rot_z`;
* kinematics: :func:`fk`, :func:`tool_positions`, :func:`jacobian`,
  :func:`position_jacobian`;
* joint limits in the planner: :class:`JointLimits` (a PathLimit),
  :class:`JointSamples`, :func:`joint_bounds`, :func:`first_violation`,
  :func:`with_joints`, :func:`joint_masks`, :func:`joint_names`,
  :func:`joint_units`.

IK along a path is :mod:`nurbscli.robot.ik` (``solve_path``, ``joints_at``).
"""

from nurbscli.robot.joint_limits import (
    JointLimits,
    JointSamples,
    first_violation,
    joint_bounds,
    joint_masks,
    joint_names,
    joint_units,
    setpoint_joints,
    with_joints,
)
from nurbscli.robot.kinematics import fk, jacobian, position_jacobian, tool_positions
from nurbscli.robot.model import (
    TASK_ROWS,
    TASKS,
    Joint,
    Robot,
    rot_x,
    rot_y,
    rot_z,
    rpy_from_rotation,
    transform_from_xyz_rpy,
)

__all__ = [
    "TASKS",
    "TASK_ROWS",
    "Joint",
    "JointLimits",
    "JointSamples",
    "Robot",
    "first_violation",
    "fk",
    "jacobian",
    "joint_bounds",
    "joint_masks",
    "joint_names",
    "joint_units",
    "position_jacobian",
    "rot_x",
    "rot_y",
    "rot_z",
    "rpy_from_rotation",
    "setpoint_joints",
    "tool_positions",
    "transform_from_xyz_rpy",
    "with_joints",
]
