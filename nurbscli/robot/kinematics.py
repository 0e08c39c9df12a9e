"""Denavit-Hartenberg kinematics of a Robot, vectorized across samples.

Conventions (exactly):

* standard D-H: ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``;
* modified D-H (Craig): ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``,
  where each row's ``a`` and ``alpha`` are those of the axis *before* the
  joint (as roboticstoolbox's ``RevoluteMDH``);
* joint variable: ``theta_i = q_i + offset`` (revolute), ``d_i = q_i + offset``
  (prismatic); the row's ``d`` (revolute) or ``theta`` (prismatic) is fixed;
* world pose ``T = base . A_1 ... A_n . tool``.

All functions take joints with the sample axis first, ``q`` of shape (N, n),
in SI units (rad for revolute, m for prismatic joints), and are vectorized
across samples: the only Python loop is over the n <= 7 joints.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from nurbscli.errors import InputError
from nurbscli.robot.model import Robot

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
    frame = _Frame(
        x=tuple(float(v) for v in base[:3, 0]),
        y=tuple(float(v) for v in base[:3, 1]),
        z=tuple(float(v) for v in base[:3, 2]),
        p=tuple(float(v) for v in base[:3, 3]),
    )
    axes: list = []
    origins: list = []
    t = robot.tool[:3, 3]
    tx, ty, tz = float(t[0]), float(t[1]), float(t[2])
    used: list = [None] * robot.n
    for i, jt in enumerate(robot.joints):
        # The last joint's rotation moves the tip only through x, y: it may be
        # skipped when nothing downstream uses them.
        skippable = not full and i == robot.n - 1 and tx == 0.0 and ty == 0.0
        given = None if trig is None else trig[i]
        used[i] = _joint_step(frame, jt, qc[i], robot.convention == "modified", skippable, given)
        axes.append(frame.axes_before)
        origins.append(frame.origin_before)
    tip = frame.p
    for coef, axis in ((tx, frame.x), (ty, frame.y), (tz, frame.z)):
        if coef != 0.0:
            tip = _add_scaled(tip, coef, axis)
    return Chain(
        x=frame.x, y=frame.y, z=frame.z, p=frame.p, tip=tip, axes=axes, origins=origins, trig=used
    )


class _Frame:
    """The running frame of :func:`chain` (3-tuples of (N,) arrays or floats),
    and the joint axis and origin of the last joint stepped through."""

    __slots__ = ("x", "y", "z", "p", "axes_before", "origin_before")

    def __init__(self, *, x, y, z, p):
        self.x, self.y, self.z, self.p = x, y, z, p
        self.axes_before = self.origin_before = None


def _joint_step(fr: _Frame, jt, q, modified: bool, skippable: bool, given):
    """Advance the frame through one joint's transform at joint values q (N,).

    Returns the (cos, sin) of theta used for a revolute joint, or None (a
    prismatic joint, or a skipped last rotation)."""
    ca, sa = _snap(math.cos(jt.alpha)), _snap(math.sin(jt.alpha))
    if modified:  # Rx(alpha_{i-1}) Tx(a_{i-1}) = Tx(a) Rx(alpha)
        fr.p = _add_scaled(fr.p, jt.a, fr.x)
        fr.y, fr.z = _rot_x_frame(fr.y, fr.z, ca, sa)
    fr.axes_before, fr.origin_before = fr.z, fr.p
    used = None
    if jt.revolute:
        th = q + jt.offset if jt.offset else q
        dd = jt.d
        if skippable and (modified or (jt.a == 0.0 and sa == 0.0)):
            c = s = None
        elif given is not None:
            c, s = given
        else:
            c, s = np.cos(th), np.sin(th)
        used = None if c is None else (c, s)
    else:
        c, s = _snap(math.cos(jt.theta)), _snap(math.sin(jt.theta))
        dd = q + jt.offset if jt.offset else q
    # Rz(theta) Tz(d): translation along the (unchanged) z, then rotate x, y.
    fr.p = _add_scaled(fr.p, dd, fr.z)
    if c is not None and not (_is(c, 1.0) and _is(s, 0.0)):
        fr.x, fr.y = _comb(c, fr.x, s, fr.y), _comb(-s, fr.x, c, fr.y)
    if not modified:  # Tx(a) Rx(alpha)
        fr.p = _add_scaled(fr.p, jt.a, fr.x)
        if c is None:  # skipped: a = 0 and sin(alpha) = 0, so z' = cos(alpha) z
            fr.z = tuple(_term(ca, zi) for zi in fr.z)
        else:
            fr.y, fr.z = _rot_x_frame(fr.y, fr.z, ca, sa)
    if c is None:
        fr.x = fr.y = None  # not computed (full=False)
    return used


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
