"""Serial-chain robot model: joints, D-H table, base and tool frames, home.

Values are SI (rad for revolute, m for prismatic joints); ``rpy = [roll,
pitch, yaw]`` means ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF). The D-H
conventions and the kinematics (forward kinematics, Jacobians) are in
:mod:`nurbscli.robot.kinematics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nurbscli.constants import RIGID_TRANSFORM_TOL
from nurbscli.errors import InputError

JOINT_TYPES = ("revolute", "prismatic")
CONVENTIONS = ("standard", "modified")
# The task components an arm may control (formats-2 section 3): the tool
# point's position, and none, one, two ('axis': the tool z held, spin free)
# or three orientation components.
POSITION_TASK = ("x", "y", "z")
POSE_TASK = ("x", "y", "z", "roll", "pitch", "yaw")
TASKS = (
    POSITION_TASK,
    ("x", "y", "z", "yaw"),
    ("x", "y", "z", "pitch"),
    ("x", "y", "z", "axis"),
    POSE_TASK,
)
# Task constraints per component list (the 'axis' component is two).
TASK_ROWS = {POSITION_TASK: 3, TASKS[1]: 4, TASKS[2]: 4, TASKS[3]: 5, POSE_TASK: 6}


def _finite(value: object, what: str) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(
            f"{what} = {value!r} is not a number", expected="a finite number"
        ) from None
    if not math.isfinite(x):
        raise InputError(f"{what} = {x!r} is not finite", expected="a finite number")
    return x


@dataclass(frozen=True, kw_only=True)
class Joint:
    """One row of the D-H table.

    Attributes
    ----------
    type : {'revolute', 'prismatic'}
    a : float [m]
        Link length (standard: after the joint; modified: of the axis before it).
    alpha : float [rad]
        Link twist (same placement as ``a``).
    d : float [m]
        Link offset; fixed for a revolute joint, ignored (it is the joint
        variable) for a prismatic one.
    theta : float [rad]
        Joint angle; fixed for a prismatic joint, ignored for a revolute one.
    offset : float [rad or m]
        Added to the joint variable ``q`` before it enters the table.
    limits : (lo, hi) [rad or m]
        Joint-variable range, ``lo < hi``, on ``q`` (before the offset).
    vmax, amax : float or None [rad/s, rad/s^2 or m/s, m/s^2]
        Joint speed and acceleration limits; None when not limited.
    jmax : float or None [rad/s^3 or m/s^3]
        Joint jerk limit; None when not limited (the approach move then
        takes 10 x amax per second, see :mod:`nurbscli.plan.approach`).
    name : str or None
        The joint's name (None: ``q<i>``, see :attr:`Robot.joint_names`).
    """

    type: str
    a: float
    alpha: float
    d: float = 0.0
    theta: float = 0.0
    offset: float = 0.0
    limits: tuple[float, float]
    vmax: float | None = None
    amax: float | None = None
    name: str | None = None
    jmax: float | None = None

    def __post_init__(self) -> None:
        if self.name is not None and not (isinstance(self.name, str) and self.name.strip()):
            raise InputError(
                f"joint name {self.name!r} is not a non-empty string", expected="a name"
            )
        if self.type not in JOINT_TYPES:
            raise InputError(
                f"joint type {self.type!r} is unknown", expected="revolute or prismatic"
            )
        for name in ("a", "alpha", "d", "theta", "offset"):
            object.__setattr__(self, name, _finite(getattr(self, name), f"joint {name}"))
        try:
            lo, hi = self.limits
        except (TypeError, ValueError):
            raise InputError(
                f"joint limits = {self.limits!r} is not a pair", expected="[lo, hi]"
            ) from None
        lo, hi = _finite(lo, "joint lower limit"), _finite(hi, "joint upper limit")
        if not lo < hi:
            raise InputError(
                f"joint limits [{lo!r}, {hi!r}] are reversed or empty", expected="lo < hi"
            )
        object.__setattr__(self, "limits", (lo, hi))
        for name in ("vmax", "amax", "jmax"):
            value = getattr(self, name)
            if value is not None:
                x = _finite(value, f"joint {name}")
                if not x > 0:
                    raise InputError(
                        f"joint {name} = {x!r} is not positive", expected=f"{name} > 0 or no {name}"
                    )
                object.__setattr__(self, name, x)

    @property
    def revolute(self) -> bool:
        """True for a revolute joint."""
        return self.type == "revolute"


def _as_transform(value: object, what: str) -> np.ndarray:
    try:
        t = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{what} is not a 4x4 matrix of numbers", expected="a 4x4 rigid transform"
        ) from None
    if t.shape != (4, 4) or not np.all(np.isfinite(t)):
        raise InputError(
            f"{what} has shape {t.shape} or non-finite entries",
            expected="a finite 4x4 rigid transform",
        )
    r = t[:3, :3]
    err = float(np.max(np.abs(r.T @ r - np.eye(3))))
    if err > RIGID_TRANSFORM_TOL or np.linalg.det(r) < 0 or np.any(t[3] != (0.0, 0.0, 0.0, 1.0)):
        raise InputError(
            f"{what} is not a rigid transform (|R^T R - I| = {err:.3g}, det R = {np.linalg.det(r):.3g}, last row {t[3].tolist()})",
            expected=f"an orthonormal rotation with det +1 (to {RIGID_TRANSFORM_TOL:g}) and last row [0, 0, 0, 1]",
        )
    t.setflags(write=False)
    return t


@dataclass(frozen=True, kw_only=True, eq=False)
class Robot:
    """A serial manipulator: D-H table, base and tool transforms, home.

    Attributes
    ----------
    name : str
    convention : {'standard', 'modified'}
    joints : tuple of Joint, base to tip, n >= 1
    base : (4, 4) world <- frame 0 transform
    tool : (4, 4) frame n <- tool transform; its origin is the tool point
    home : (n,) [rad or m] the joint values at rest, strictly inside the limits
    task : tuple of str, one of TASKS: the components the arm controls when
        the tool orientation is commanded (default: position only below 6
        joints, the full pose from 6 on); at most n constraints
    """

    name: str
    convention: str
    joints: tuple[Joint, ...]
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    home: np.ndarray
    task: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(
                f"robot name {self.name!r} is not a non-empty string", expected="a name"
            )
        if self.convention not in CONVENTIONS:
            raise InputError(
                f"convention {self.convention!r} is unknown", expected="standard or modified"
            )
        joints = tuple(self.joints)
        if not joints:
            raise InputError("the robot has no joints", expected="at least one joint")
        for i, j in enumerate(joints, 1):
            if not isinstance(j, Joint):
                raise InputError(f"joint {i} is a {type(j).__name__}", expected="a Joint")
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "base", _as_transform(self.base, "base"))
        object.__setattr__(self, "tool", _as_transform(self.tool, "tool"))
        home = np.array(self.home, dtype=float).reshape(-1)
        n = len(joints)
        if home.shape != (n,):
            raise InputError(
                f"home has {home.size} values for {n} joints", expected=f"{n} values, one per joint"
            )
        for i, (j, h) in enumerate(zip(joints, home, strict=True), 1):
            lo, hi = j.limits
            if not (math.isfinite(h) and lo < h < hi):
                raise InputError(
                    f"home of joint {i} = {float(h)!r} is not strictly inside its limits [{lo!r}, {hi!r}]",
                    expected="lo < home < hi",
                )
        home.setflags(write=False)
        object.__setattr__(self, "home", home)
        object.__setattr__(self, "task", _check_task(self.task, n))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints' names, ``q<i>`` (1-based) where a joint has none."""
        return tuple(j.name or f"q{i}" for i, j in enumerate(self.joints, 1))

    @property
    def revolute(self) -> np.ndarray:
        """(n,) bool: True where the joint is revolute."""
        return np.array([j.revolute for j in self.joints])

    @property
    def lower(self) -> np.ndarray:
        """(n,) lower joint limits [rad or m]."""
        return np.array([j.limits[0] for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        """(n,) upper joint limits [rad or m]."""
        return np.array([j.limits[1] for j in self.joints])

    @property
    def vmax(self) -> np.ndarray:
        """(n,) joint speed limits [rad/s or m/s]; inf where a joint has none."""
        return np.array([math.inf if j.vmax is None else j.vmax for j in self.joints])

    @property
    def amax(self) -> np.ndarray:
        """(n,) joint acceleration limits [rad/s^2 or m/s^2]; inf where none."""
        return np.array([math.inf if j.amax is None else j.amax for j in self.joints])

    @property
    def jmax(self) -> np.ndarray:
        """(n,) joint jerk limits [rad/s^3 or m/s^3]; inf where none."""
        return np.array([math.inf if j.jmax is None else j.jmax for j in self.joints])

    @property
    def reach_bound(self) -> float:
        """An upper bound [m] of the tool point's distance from the base origin.

        Sum of every fixed length of the chain plus the largest prismatic
        travel and the tool offset; used as the robot's length scale.
        """
        total = float(np.linalg.norm(self.tool[:3, 3]))
        for j in self.joints:
            total += abs(j.a)
            if j.revolute:
                total += abs(j.d)
            else:
                total += max(abs(j.limits[0] + j.offset), abs(j.limits[1] + j.offset))
        return max(total, 1e-3)


def _check_task(task, n: int) -> tuple[str, ...]:
    """The task as a tuple from TASKS (None: the default for n joints)."""
    if task is None:
        return POSE_TASK if n >= 6 else POSITION_TASK
    try:
        value = tuple(task)
    except TypeError:
        value = None
    if value not in TASKS:
        forms = ", ".join("[" + ", ".join(t) + "]" for t in TASKS)
        raise InputError(f"task {task!r} is unknown", expected=f"one of {forms}")
    if TASK_ROWS[value] > n:
        raise InputError(
            f"task [{', '.join(value)}] has {TASK_ROWS[value]} constraints for {n} joints",
            expected=f"a task of at most {n} constraints",
        )
    return value


# --------------------------------------------------------------------------
# Rotations and transforms


def rot_x(t: float) -> np.ndarray:
    """(3, 3) rotation about x by ``t`` [rad]."""
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(t: float) -> np.ndarray:
    """(3, 3) rotation about y by ``t`` [rad]."""
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(t: float) -> np.ndarray:
    """(3, 3) rotation about z by ``t`` [rad]."""
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform_from_xyz_rpy(xyz, rpy) -> np.ndarray:
    """(4, 4) transform from a translation [m] and URDF roll-pitch-yaw [rad].

    ``R = Rz(yaw) Ry(pitch) Rx(roll)`` with ``rpy = [roll, pitch, yaw]``.
    """
    t = np.eye(4)
    roll, pitch, yaw = (float(v) for v in rpy)
    t[:3, :3] = rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)
    t[:3, 3] = np.asarray(xyz, dtype=float)
    return t


def rpy_from_rotation(r: np.ndarray) -> np.ndarray:
    """(3,) URDF [roll, pitch, yaw] [rad] of a (3, 3) rotation, the inverse of
    :func:`transform_from_xyz_rpy` for pitch in (-pi/2, pi/2); at the gimbal
    lock (|pitch| = pi/2) roll is set to 0."""
    r = np.asarray(r, dtype=float)
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:
        return np.array([0.0, pitch, math.atan2(-r[0, 1], r[1, 1])])
    return np.array([math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])
