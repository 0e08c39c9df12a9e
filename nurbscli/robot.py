"""Serial-chain robot model and its Denavit-Hartenberg kinematics.

Conventions (exactly):

* standard D-H: ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``;
* modified D-H (Craig): ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``,
  where each row's ``a`` and ``alpha`` are those of the axis *before* the
  joint (as roboticstoolbox's ``RevoluteMDH``);
* joint variable: ``theta_i = q_i + offset`` (revolute), ``d_i = q_i + offset``
  (prismatic); the row's ``d`` (revolute) or ``theta`` (prismatic) is fixed;
* world pose ``T = base . A_1 ... A_n . tool``;
* ``rpy = [roll, pitch, yaw]`` means ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF).

All functions take joints with the sample axis first, ``q`` of shape (N, n),
in SI units (rad for revolute, m for prismatic joints), and are vectorized
across samples: the only Python loop is over the n <= 7 joints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from nurbscli.constants import RIGID_TRANSFORM_TOL
from nurbscli.errors import InputError

JOINT_TYPES = ("revolute", "prismatic")
CONVENTIONS = ("standard", "modified")


def _finite(value: object, what: str) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(
            f"{what} = {value!r} is not a number", expected="a finite number"
        ) from None
    if not math.isfinite(x):
        raise InputError(f"{what} = {value!r} is not finite", expected="a finite number")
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

    def __post_init__(self) -> None:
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
        for name in ("vmax", "amax"):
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
    """

    name: str
    convention: str
    joints: tuple[Joint, ...]
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    home: np.ndarray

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
                    f"home of joint {i} = {h!r} is not strictly inside its limits [{lo!r}, {hi!r}]",
                    expected="lo < home < hi",
                )
        home.setflags(write=False)
        object.__setattr__(self, "home", home)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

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


# --------------------------------------------------------------------------
# The vectorized chain: component-major, one (N,) array per vector component.


class Chain(NamedTuple):
    """The kinematic chain evaluated at N configurations (component-major).

    Vectors are 3-tuples of (N,) arrays (or floats where constant).

    Attributes
    ----------
    x, y, z : final frame n axes (world), before the tool transform (x, y are
        None when ``chain(..., full=False)`` did not need them)
    p : final frame origin [m]
    tip : tool point [m]
    axes : list of n joint axes (world, unit)
    origins : list of n points on the joint axes [m]
    trig : list of n (cos theta, sin theta) of the revolute joints (None for
        prismatic joints and skipped rotations)
    """

    x: tuple
    y: tuple
    z: tuple
    p: tuple
    tip: tuple
    axes: list
    origins: list
    trig: list


def _snap(v: float) -> float:
    # cos(pi/2) = 6e-17: make the exact table values exact, so the frame
    # updates can skip multiplications by 0 and +-1.
    for exact in (0.0, 1.0, -1.0):
        if abs(v - exact) < 1e-15:
            return exact
    return v


def _comb(c1, v1: tuple, c2, v2: tuple) -> tuple:
    """c1*v1 + c2*v2 for 3-vectors; c1, c2 floats or (N,) arrays."""
    if isinstance(c1, float) or isinstance(c2, float):
        return tuple(_term(c1, a) + _term(c2, b) for a, b in zip(v1, v2, strict=True))
    return (c1 * v1[0] + c2 * v2[0], c1 * v1[1] + c2 * v2[1], c1 * v1[2] + c2 * v2[2])


def _is(c, value: float) -> bool:
    return isinstance(c, float) and c == value


def _term(c, a):
    if isinstance(c, float):
        if c == 0.0:
            return 0.0
        if c == 1.0:
            return a
        if c == -1.0:
            return -a
    return c * a


def _add_scaled(p: tuple, c, v: tuple) -> tuple:
    """p + c*v."""
    if _is(c, 0.0):
        return p
    return tuple(pi + _term(c, vi) for pi, vi in zip(p, v, strict=True))


def _rot_x_frame(y: tuple, z: tuple, ca: float, sa: float) -> tuple[tuple, tuple]:
    """Frame axes after a rotation about the frame's own x by alpha."""
    if ca == 1.0 and sa == 0.0:
        return y, z
    return _comb(ca, y, sa, z), _comb(-sa, y, ca, z)


def _check_q(robot: Robot, q) -> tuple[np.ndarray, tuple[int, ...]]:
    arr = np.asarray(q, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
        lead: tuple[int, ...] = ()
    elif arr.ndim == 2:
        lead = (arr.shape[0],)
    else:
        raise InputError(
            f"joint array has shape {arr.shape}", expected=f"(N, {robot.n}) or ({robot.n},)"
        )
    if arr.shape[1] != robot.n:
        raise InputError(
            f"joint array has {arr.shape[1]} columns for {robot.n} joints",
            expected=f"(N, {robot.n})",
        )
    if not np.all(np.isfinite(arr)):
        raise InputError("joint array has non-finite values", expected="finite joint values")
    return np.ascontiguousarray(arr.T), lead


def chain(robot: Robot, qc: np.ndarray, *, full: bool = True, trig: list | None = None) -> Chain:
    """Evaluate the chain at joints ``qc`` of shape (n, N) (component-major).

    This is the kernel under :func:`fk` and the IK; it does no input checks.
    With ``full=False`` the final frame's x, y axes are left out where the
    tool point does not need them (the IK needs only the tip and the axes).
    ``trig`` gives (cos, sin) of each revolute joint's theta (None entries are
    computed); the values used are returned in ``Chain.trig``.
    """
    base = robot.base
    x = tuple(float(v) for v in base[:3, 0])
    y = tuple(float(v) for v in base[:3, 1])
    z = tuple(float(v) for v in base[:3, 2])
    p = tuple(float(v) for v in base[:3, 3])
    axes: list = []
    origins: list = []
    modified = robot.convention == "modified"
    t = robot.tool[:3, 3]
    tx, ty, tz = float(t[0]), float(t[1]), float(t[2])
    last = robot.n - 1
    used: list = [None] * robot.n
    for i, jt in enumerate(robot.joints):
        ca, sa = _snap(math.cos(jt.alpha)), _snap(math.sin(jt.alpha))
        if modified:  # Rx(alpha_{i-1}) Tx(a_{i-1}) = Tx(a) Rx(alpha)
            p = _add_scaled(p, jt.a, x)
            y, z = _rot_x_frame(y, z, ca, sa)
        axes.append(z)
        origins.append(p)
        if jt.revolute:
            th = qc[i] + jt.offset if jt.offset else qc[i]
            dd = jt.d
            # The last joint's rotation moves the tip only through x, y: skip it
            # when nothing downstream uses them.
            skip = (
                not full
                and i == last
                and tx == 0.0
                and ty == 0.0
                and (modified or (jt.a == 0.0 and sa == 0.0))
            )
            if skip:
                c = s = None
            elif trig is not None and trig[i] is not None:
                c, s = trig[i]
            else:
                c, s = np.cos(th), np.sin(th)
            used[i] = None if c is None else (c, s)
        else:
            c, s = _snap(math.cos(jt.theta)), _snap(math.sin(jt.theta))
            dd = qc[i] + jt.offset if jt.offset else qc[i]
        # Rz(theta) Tz(d): translation along the (unchanged) z, then rotate x, y.
        p = _add_scaled(p, dd, z)
        if c is not None and not (_is(c, 1.0) and _is(s, 0.0)):
            x, y = _comb(c, x, s, y), _comb(-s, x, c, y)
        if not modified:  # Tx(a) Rx(alpha)
            p = _add_scaled(p, jt.a, x)
            if c is None:  # skipped: a = 0 and sin(alpha) = 0, so z' = cos(alpha) z
                z = tuple(_term(ca, zi) for zi in z)
            else:
                y, z = _rot_x_frame(y, z, ca, sa)
        if c is None:
            x = y = None  # not computed (full=False)
    tip = p
    for coef, axis in ((tx, x), (ty, y), (tz, z)):
        if coef != 0.0:
            tip = _add_scaled(tip, coef, axis)
    return Chain(x=x, y=y, z=z, p=p, tip=tip, axes=axes, origins=origins, trig=used)


def _cross(a: tuple, b: tuple) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def jacobian_columns(robot: Robot, ch: Chain) -> list[tuple]:
    """Linear-velocity Jacobian columns of the tool point (component-major).

    Returns a list of n 3-tuples: ``z_i x (tip - o_i)`` (revolute) or ``z_i``.
    """
    cols = []
    for jt, zi, oi in zip(robot.joints, ch.axes, ch.origins, strict=True):
        if jt.revolute:
            cols.append(_cross(zi, tuple(t - o for t, o in zip(ch.tip, oi, strict=True))))
        else:
            cols.append(zi)
    return cols


def _stack3(v: tuple, n_samples: int) -> np.ndarray:
    out = np.empty((n_samples, 3))
    for k in range(3):
        out[:, k] = v[k]
    return out


def _shape_out(arr: np.ndarray, lead: tuple[int, ...]) -> np.ndarray:
    return arr if lead else arr[0]


def fk(robot: Robot, q) -> np.ndarray:
    """World pose of the tool frame.

    Parameters
    ----------
    robot : Robot
    q : (N, n) or (n,) joint values [rad or m]

    Returns
    -------
    (N, 4, 4) or (4, 4) homogeneous transforms ``base . A_1 ... A_n . tool`` [m]
    """
    qc, lead = _check_q(robot, q)
    n_samples = qc.shape[1]
    ch = chain(robot, qc)
    out = np.zeros((n_samples, 4, 4))
    out[:, 3, 3] = 1.0
    rt = robot.tool[:3, :3]
    for col in range(3):
        # tool axis col = sum_k rt[k, col] * (x, y, z)[k]
        v = (0.0, 0.0, 0.0)
        for k, frame_axis in enumerate((ch.x, ch.y, ch.z)):
            v = _add_scaled(v, float(rt[k, col]), frame_axis)
        for r in range(3):
            out[:, r, col] = v[r]
    for r in range(3):
        out[:, r, 3] = ch.tip[r]
    return _shape_out(out, lead)


def tool_positions(robot: Robot, q) -> np.ndarray:
    """Tool-point positions.

    Parameters
    ----------
    q : (N, n) or (n,) joint values [rad or m]

    Returns
    -------
    (N, 3) or (3,) positions in the world frame [m]
    """
    qc, lead = _check_q(robot, q)
    ch = chain(robot, qc)
    return _shape_out(_stack3(ch.tip, qc.shape[1]), lead)


def position_jacobian(robot: Robot, q) -> np.ndarray:
    """Tool-point position Jacobian ``d tip / d q``.

    Parameters
    ----------
    q : (N, n) or (n,) joint values [rad or m]

    Returns
    -------
    (N, 3, n) or (3, n) [m/rad or m/m]
    """
    qc, lead = _check_q(robot, q)
    n_samples = qc.shape[1]
    ch = chain(robot, qc)
    cols = jacobian_columns(robot, ch)
    out = np.empty((n_samples, 3, robot.n))
    for j, col in enumerate(cols):
        for k in range(3):
            out[:, k, j] = col[k]
    return _shape_out(out, lead)


def jacobian(robot: Robot, q) -> np.ndarray:
    """Geometric Jacobian of the tool frame in the world frame.

    Rows 0-2: linear velocity of the tool point; rows 3-5: angular velocity.

    Parameters
    ----------
    q : (N, n) or (n,) joint values [rad or m]

    Returns
    -------
    (N, 6, n) or (6, n): columns ``[z_i x (tip - o_i); z_i]`` (revolute) or
    ``[z_i; 0]`` (prismatic) [m/rad, 1 or m/m, 0]
    """
    qc, lead = _check_q(robot, q)
    n_samples = qc.shape[1]
    ch = chain(robot, qc)
    cols = jacobian_columns(robot, ch)
    out = np.zeros((n_samples, 6, robot.n))
    for j, (jt, col) in enumerate(zip(robot.joints, cols, strict=True)):
        for k in range(3):
            out[:, k, j] = col[k]
            if jt.revolute:
                out[:, 3 + k, j] = ch.axes[j][k]
    return _shape_out(out, lead)
