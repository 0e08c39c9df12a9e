"""The orientation rows of the IK task, vectorized over points.

Every orientation constraint is written as a sum of dot products of
commanded vectors with the axes F_1, F_2, F_3 of the chain's last frame n
(world, unit):

    r_k(q) = sum_i u_ki . F_i(q),        u_ki fixed per point,

which gives the Jacobian and the exact second derivatives in closed form
(with z_b the axis of revolute joint b, dF_i/dq_b = z_b x F_i):

    dr_k/dq_b = z_b . g_k,               g_k = sum_i F_i x u_ki,
    sum_k lam_k d2r_k/dq_a dq_b = z_b . W z_a   (a <= b, both revolute),
    W = M - tr(M) I,                     M = sum_k lam_k sum_i u_ki F_i^T,

the last from u . (z_a x (z_b x F)) = (u . z_b)(F . z_a) - (u . F)(z_a . z_b);
prismatic joints do not turn the frame (their rows are 0). This is the same
structure as the position's d2p/dq_a dq_b = z_a x J_b.

The rows, with C~ = R_cmd T^T the commanded frame n (T the tool rotation,
columns c_i) and L the robot's reach (so the rows are lengths, like the
position's, and the KKT system is balanced):

* ``pose`` (roll, pitch, yaw): e = L/2 sum_i c_i x F_i, the vee of the skew
  part of R_fk R_cmd^T (world frame); |e| = L sin(theta) for the rotation
  angle theta between the reached and the commanded tool frame, zero exactly
  when they agree (for theta < pi), and de/dq = L J_omega there.
* ``yaw``: z_base . e, the rotation about the base z axis (a SCARA).
* ``pitch``: (C~ a) . e with a the last revolute joint's axis in frame n:
  the rotation about the arm's pitch axis (a planar arm such as ffsr4).
* ``axis``: the tool z held, spin about it free: the two components
  -c_2 . f_3 and c_1 . f_3 of c_3 x f_3 (f_3 = F t_3 the reached tool z,
  c_j = C~ t_j the commanded tool axes), L sin of the tilt.

The sensitivity needs the rows' explicit rate along the path: with the
commanded frame's angular velocity per unit arc length omega_s (world),
dc_i/ds = omega_s x c_i, so d u_ki/ds follows from the same formulas.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.robot.model import POSE_TASK, POSITION_TASK, Robot

# The orientation rows of each task (component list -> kind, rows).
_KINDS = {
    POSITION_TASK: ("position", 0),
    ("x", "y", "z", "yaw"): ("yaw", 1),
    ("x", "y", "z", "pitch"): ("pitch", 1),
    ("x", "y", "z", "axis"): ("axis", 2),
    POSE_TASK: ("pose", 3),
}


def _dot(u: tuple, v: tuple):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(a: tuple, b: tuple) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _scale(c, v: tuple) -> tuple:
    return (c * v[0], c * v[1], c * v[2])


def _matvec(cols: list, w) -> tuple:
    """sum_i w_i cols_i for the three columns of a frame and a constant 3-vector w."""
    out = None
    for i in range(3):
        if w[i] == 0.0:
            continue
        term = _scale(float(w[i]), cols[i])
        out = term if out is None else tuple(a + b for a, b in zip(out, term, strict=True))
    return out if out is not None else (0.0, 0.0, 0.0)


@dataclass(frozen=True, kw_only=True, eq=False)
class OrientationTask:
    """The orientation part of a robot's task (see the module docstring).

    Attributes
    ----------
    kind : {'position', 'yaw', 'pitch', 'axis', 'pose'}
    rows : int, orientation constraints (0 to 3)
    scale : float [m], L: the rows are L times their angles
    tool_rot : (3, 3) the tool rotation T (frame n <- tool)
    base_z : (3,) the base frame's z axis (world), for 'yaw'
    pitch_axis : (3,) the last revolute joint's axis in frame-n coordinates
    spin_free : bool, 'axis' with the tool z along the last joint's axis
        (that joint then moves neither the tool point nor the tool z)
    """

    kind: str
    rows: int
    scale: float
    tool_rot: np.ndarray
    base_z: np.ndarray
    pitch_axis: np.ndarray
    spin_free: bool

    @classmethod
    def of(cls, robot: Robot, task: tuple[str, ...], scale: float) -> OrientationTask:
        """The orientation rows of ``task`` (a Robot.task value) for ``robot``."""
        kind, rows = _KINDS[tuple(task)]
        tool_rot = np.array(robot.tool[:3, :3], dtype=float)
        axis_n = _last_axis_in_frame_n(robot)
        spin_free = (
            kind == "axis" and float(np.linalg.norm(np.cross(axis_n, tool_rot[:, 2]))) < 1e-12
        )
        return cls(
            kind=kind,
            rows=rows,
            scale=float(scale),
            tool_rot=tool_rot,
            base_z=np.array(robot.base[:3, 2], dtype=float),
            pitch_axis=axis_n,
            spin_free=spin_free,
        )

    @property
    def needs_frame(self) -> bool:
        """The rows use the last frame's x and y axes (a full chain)."""
        if self.kind == "position":
            return False
        return not (self.kind == "axis" and np.allclose(self.tool_rot[:, 2], (0.0, 0.0, 1.0)))

    def coefficients(self, cmd: list, rate: tuple | None = None) -> tuple[list, list | None]:
        """u_ki (and their rates d u_ki/ds with ``rate`` = omega_s).

        Parameters
        ----------
        cmd : the commanded frame n's columns c~_1..3, 3-tuples of (N,)
        rate : omega_s (3-tuple of (N,)), or None

        Returns
        -------
        u : rows lists of 3 (per frame axis i) 3-tuples (or None: no term)
        du : the same for d u/ds, or None
        """
        dcmd = None if rate is None else [_cross(rate, c) for c in cmd]
        half = 0.5 * self.scale
        if self.kind in ("pose", "yaw", "pitch"):
            if self.kind == "pose":
                units = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
                axes, daxes = units, [None] * 3
            elif self.kind == "yaw":
                axes, daxes = [tuple(float(v) for v in self.base_z)], [None]
            else:
                a = _matvec(cmd, self.pitch_axis)
                axes = [a]
                daxes = [None if dcmd is None else _matvec(dcmd, self.pitch_axis)]
            u = [[_scale(half, _cross(ax, c)) for c in cmd] for ax in axes]
            if dcmd is None:
                return u, None
            du = []
            for ax, dax in zip(axes, daxes, strict=True):
                row = []
                for c, dc in zip(cmd, dcmd, strict=True):
                    d = _cross(ax, dc)
                    if dax is not None:
                        d = tuple(p + q for p, q in zip(d, _cross(dax, c), strict=True))
                    row.append(_scale(half, d))
                du.append(row)
            return u, du
        return self._axis_coefficients(cmd, dcmd)

    def _axis_coefficients(self, cmd: list, dcmd: list | None) -> tuple[list, list | None]:
        """'axis': rows -c_2 . f_3 and c_1 . f_3, f_3 = sum_i t3_i F_i."""
        t = self.tool_rot
        t3 = t[:, 2]

        def rows_of(frame: list) -> list:
            c1, c2 = _matvec(frame, t[:, 0]), _matvec(frame, t[:, 1])
            out = []
            for c, sign in ((c2, -self.scale), (c1, self.scale)):
                out.append([None if t3[i] == 0.0 else _scale(sign * t3[i], c) for i in range(3)])
            return out

        return rows_of(cmd), (None if dcmd is None else rows_of(dcmd))

    def evaluate(self, cmd: list, frame: list):
        """The rows at the chain's last frame ``frame`` (its axes F_1..3,
        3-tuples of (N,); x, y may be None for a tool z along frame z) for
        the commanded frame n's columns ``cmd``: a :class:`PoseRows` for the
        full pose, else a :class:`VectorRows`."""
        if self.kind == "pose":
            return PoseRows(0.5 * self.scale, cmd, frame)
        return VectorRows(self, cmd, frame)


class PoseRows:
    """The full pose's rows from P = sum_i F_i c_i^T (= R_fk R_cmd^T, frame n):

    e = h vee(P - P^T) (h = L/2), dr/dq_b = h (tr P z_b - P z_b),
    M = h [lam]x P^T (so W = M - (lam . e) I), and the explicit rate along
    the path de/ds = h (P^T omega - tr P omega) -- the general formulas of
    the module docstring with u_ki = h e_k x c_i, in closed form.
    """

    __slots__ = ("h", "cmd", "frame", "p", "tr", "res")

    def __init__(self, h: float, cmd: list, frame: list):
        self.h, self.cmd, self.frame = h, cmd, frame
        f0, f1, f2 = frame
        c0, c1, c2 = cmd
        self.p = p = [
            [f0[a] * c0[b] + f1[a] * c1[b] + f2[a] * c2[b] for b in range(3)] for a in range(3)
        ]
        self.tr = p[0][0] + p[1][1] + p[2][2]
        self.res = [h * (p[2][1] - p[1][2]), h * (p[0][2] - p[2][0]), h * (p[1][0] - p[0][1])]

    def jacobian(self, zs: np.ndarray, out: np.ndarray) -> None:
        """out (nb, 3, N) = the rows' Jacobian columns for the joint axes
        zs (nb, 3, N) (0 for prismatic joints)."""
        p, h, tr = self.p, self.h, self.tr
        for k in range(3):
            o = out[:, k]
            np.multiply(zs[:, 0], p[k][0], out=o)
            o += zs[:, 1] * p[k][1]
            o += zs[:, 2] * p[k][2]
            np.subtract(zs[:, k] * tr, o, out=o)
            o *= h

    def curvature(self, lam: np.ndarray) -> list:
        """W = M - (sum_k lam_k r_k) I, rows W[a][b] (N,)."""
        p, h = self.p, self.h
        l0, l1, l2 = lam[0], lam[1], lam[2]
        tr = l0 * self.res[0] + l1 * self.res[1] + l2 * self.res[2]
        w = [
            [h * (l1 * p[b][2] - l2 * p[b][1]) for b in range(3)],
            [h * (l2 * p[b][0] - l0 * p[b][2]) for b in range(3)],
            [h * (l0 * p[b][1] - l1 * p[b][0]) for b in range(3)],
        ]
        for a in range(3):
            w[a][a] = w[a][a] - tr
        return w

    def rates(self, omega: tuple) -> list:
        """-de/ds (the sensitivity's right-hand side) at omega_s (3-tuple)."""
        p, h, tr = self.p, self.h, self.tr
        return [
            h * (tr * omega[k] - (p[0][k] * omega[0] + p[1][k] * omega[1] + p[2][k] * omega[2]))
            for k in range(3)
        ]

    def take(self, idx: np.ndarray) -> PoseRows:
        out = PoseRows.__new__(PoseRows)
        out.h = self.h
        out.cmd, out.frame = _take(self.cmd, idx), _take(self.frame, idx)
        out.p = _take(self.p, idx)
        out.tr, out.res = self.tr.take(idx), _take(self.res, idx)
        return out


class VectorRows:
    """Rows r_k = sum_i u_ki . F_i for general coefficients u (yaw, pitch, axis)."""

    __slots__ = ("task", "cmd", "frame", "u", "res", "grads")

    def __init__(self, task: OrientationTask, cmd: list, frame: list):
        self.task, self.cmd, self.frame = task, cmd, frame
        self.u, _ = task.coefficients(cmd)
        self.res = [_sum_dots(row, frame) for row in self.u]
        self.grads = []
        for row in self.u:  # g_k = sum_i F_i x u_ki
            g = None
            for ui, fi in zip(row, frame, strict=True):
                if ui is None:
                    continue
                term = _cross(fi, ui)
                g = term if g is None else tuple(a + b for a, b in zip(g, term, strict=True))
            self.grads.append(g)

    def jacobian(self, zs: np.ndarray, out: np.ndarray) -> None:
        """out (nb, rows, N): column b row k = z_b . g_k."""
        for k, gk in enumerate(self.grads):
            o = out[:, k]
            np.multiply(zs[:, 0], gk[0], out=o)
            o += zs[:, 1] * gk[1]
            o += zs[:, 2] * gk[2]

    def curvature(self, lam: np.ndarray) -> list:
        """W = M - tr(M) I with M = sum_k lam_k sum_i u_ki F_i^T (tr M =
        sum_k lam_k r_k), rows W[a][b] (N,)."""
        v = []
        for i in range(3):
            vi = None
            for k, row in enumerate(self.u):
                if row[i] is None:
                    continue
                term = _scale(lam[k], row[i])
                vi = term if vi is None else tuple(a + b for a, b in zip(vi, term, strict=True))
            v.append(vi)
        tr = lam[0] * self.res[0]
        for k in range(1, len(self.res)):
            tr = tr + lam[k] * self.res[k]
        w = [[None] * 3 for _ in range(3)]
        for a in range(3):
            for b in range(3):
                m_ab = 0.0
                for vi, fi in zip(v, self.frame, strict=True):
                    if vi is not None:
                        m_ab = m_ab + vi[a] * fi[b]
                w[a][b] = m_ab - tr if a == b else m_ab
        return w

    def rates(self, omega: tuple) -> list:
        """-dr/ds explicit: -sum_i (d u_ki/ds) . F_i with d c_i/ds = omega x c_i."""
        _, du = self.task.coefficients(self.cmd, rate=omega)
        return [-_sum_dots(row, self.frame) for row in du]

    def take(self, idx: np.ndarray) -> VectorRows:
        out = VectorRows.__new__(VectorRows)
        out.task = self.task
        for name in ("cmd", "frame", "u", "res", "grads"):
            setattr(out, name, _take(getattr(self, name), idx))
        return out


def _take(v, idx: np.ndarray):
    """Points ``idx`` of nested tuples and lists of (N,) arrays, floats and None."""
    if isinstance(v, np.ndarray):
        return v if v.ndim == 0 else v.take(idx, axis=-1)
    if isinstance(v, tuple):
        return tuple(_take(c, idx) for c in v)
    if isinstance(v, list):
        return [_take(c, idx) for c in v]
    return v


def _sum_dots(row: list, frame: list):
    total = None
    for ui, fi in zip(row, frame, strict=True):
        if ui is None:
            continue
        d = _dot(ui, fi)
        total = d if total is None else total + d
    return total


def _last_axis_in_frame_n(robot: Robot) -> np.ndarray:
    """(3,) the last revolute joint's axis in frame-n coordinates (the same
    at every configuration: the joint turns the links after it about it)."""
    from nurbscli.robot.kinematics import chain

    revolute = [j for j, jt in enumerate(robot.joints) if jt.revolute]
    if not revolute:
        return np.array([0.0, 0.0, 1.0])
    ch = chain(robot, np.asarray(robot.home, dtype=float)[:, None])
    frame = np.array([[float(np.asarray(c).reshape(-1)[0]) for c in v] for v in (ch.x, ch.y, ch.z)])
    z = np.array([float(np.asarray(c).reshape(-1)[0]) for c in ch.axes[revolute[-1]]])
    return frame @ z  # frame rows are the axes: their dots with z
