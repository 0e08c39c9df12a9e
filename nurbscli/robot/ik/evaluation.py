"""The chain and the IK criterion evaluated at points, vectorized: the task
residual and Jacobian (position and orientation rows), the criterion's
terms, the residuals and the KKT step with the free joint's rows.

Component-major throughout, (n, N) and (n, m, N); :class:`PointEval` is what
one iteration of :func:`~nurbscli.robot.ik.newton.newton_solve` evaluates.
"""

from __future__ import annotations

import numpy as np

from nurbscli.robot.ik.jacobian import jacobian_array, lsq_multiplier
from nurbscli.robot.ik.kkt import chain_hessian, kkt_pinv_step, kkt_step
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.targets import frame_of
from nurbscli.robot.kinematics import chain


def take_points(v, idx: np.ndarray):
    """Points ``idx`` of an array (along its last axis), or of nested tuples
    and lists of (N,) arrays, floats and None (3-vectors, (cos, sin) pairs)."""
    if isinstance(v, np.ndarray):
        return v if v.ndim == 0 else v.take(idx, axis=-1)
    if isinstance(v, tuple):
        return tuple(take_points(c, idx) for c in v)
    if isinstance(v, list):
        return [take_points(c, idx) for c in v]
    return v


class _Orientation:
    """The orientation rows at the active points (a
    :class:`~nurbscli.robot.ik.orientation.PoseRows` or ``VectorRows``) and
    the joint axes as an (n, 3, N) array (0 for prismatic joints)."""

    __slots__ = ("rows", "zs")

    def take(self, idx: np.ndarray) -> _Orientation:
        out = _Orientation.__new__(_Orientation)
        out.rows, out.zs = self.rows.take(idx), self.zs.take(idx, axis=-1)
        return out


class PointEval:
    """The chain and the criterion at the active points (component-major).

    ``nr`` is the number of joints that move the task: n - 1 when the last
    joint is revolute and the tool point lies on its axis (the chain skips
    its rotation) and the task has no orientation rows, or holds only the
    tool z along that axis ('axis', spin free); n otherwise. The last joint
    then decouples from the KKT system (its Jacobian column and its
    curvature terms vanish), so jac holds only the first nr columns and the
    linear algebra is on nr joints; that joint's Newton step is -g / hd and
    its q_s is 0.

    ``p`` is the position residual [m], ``a`` the orientation residual (the
    orientation rows' norm over their scale L, ~ the angle [rad]; None
    without orientation rows), ``o`` the optimality residual.
    """

    __slots__ = ("axes", "trig", "nr", "jac", "res", "g", "hd", "p", "o", "a", "ori")

    def __init__(self, pb: Problem, qa, la, xa, trig):
        robot, crit, task = pb.robot, pb.crit, pb.task
        ch = chain(robot, qa, full=task.needs_frame, trig=trig)
        self.axes, self.trig = ch.axes, ch.trig
        n, npts = robot.n, qa.shape[1]
        free = n > 1 and robot.joints[-1].revolute and ch.trig[-1] is None
        self.nr = n - 1 if free else n
        m = pb.m
        self.jac = jacobian_array(robot, ch, npts, self.nr, rows=m)
        self.res = res = np.empty((m, npts))
        for k in range(3):
            np.subtract(ch.tip[k], xa[k], out=res[k])
        self.g, self.hd = crit.terms(qa)
        self.p = np.sqrt(res[0] * res[0] + res[1] * res[1] + res[2] * res[2])
        self.a = self.ori = None
        if m > 3:
            self._orientation_rows(pb, ch, xa)
        self.o = None if la is None else self.optimality(crit, la)

    def _orientation_rows(self, pb: Problem, ch, xa) -> None:
        """Rows 3.. of res and jac, and the orientation residual."""
        robot = pb.robot
        ori = self.ori = _Orientation()
        ori.rows = rows = pb.task.evaluate(frame_of(xa), [ch.x, ch.y, ch.z])
        npts = xa.shape[1]
        ori.zs = zs = np.zeros((robot.n, 3, npts))
        for j, jt in enumerate(robot.joints):
            if jt.revolute:
                for c in range(3):
                    zs[j, c] = ch.axes[j][c]
        a2 = np.zeros(npts)
        for k, r in enumerate(rows.res):
            self.res[3 + k] = r
            a2 += self.res[3 + k] * self.res[3 + k]
        rows.jacobian(zs[: self.nr], self.jac[:, 3:])
        self.a = np.sqrt(a2) / pb.task.scale

    def optimality(self, crit, la) -> np.ndarray:
        """max_j r_j |grad f + J^T lam|_j per point."""
        jac, nr = self.jac, self.nr
        if self.g.shape[1] == 0:
            return np.zeros(0)
        gl = self.g[:nr] + jac[:, 0] * la[0]
        for k in range(1, jac.shape[1]):
            gl += jac[:, k] * la[k]
        np.abs(gl, out=gl)
        gl *= crit.r[:nr, None]
        o = gl.max(axis=0)
        if nr < self.g.shape[0]:  # the free joint: J^T lam is 0 there
            np.maximum(o, np.abs(self.g[nr]) * crit.r[nr], out=o)
        return o

    def multiplier(self) -> np.ndarray:
        """The least-squares multiplier at the evaluated joints."""
        return lsq_multiplier(self.jac, self.g[: self.nr])

    def sensitivity_rows(self, pb: Problem, tangent):
        """The task rows' rate along the path (m, N) for the sensitivity
        system J q_s = rate: dx/ds (tangent[:3]) and, for the orientation
        rows, -sum_i (d u_ki/ds) . F_i with d c_i/ds = omega_s x c_i
        (omega_s = tangent[3:6])."""
        if self.ori is None or tangent is None:
            return tangent
        out = np.empty((pb.m, tangent.shape[1]))
        out[:3] = tangent[:3]
        out[3:] = self.ori.rows.rates((tangent[3], tangent[4], tangent[5]))
        return out

    def curvature(self, pb: Problem, lam):
        """(W, Z) of the orientation rows for the KKT step, or None."""
        if self.ori is None:
            return None
        return self.ori.rows.curvature(lam[3:]), self.ori.zs[: self.nr]

    def kkt(self, pb: Problem, lam, tangent, step: bool = True):
        """The Newton step (and q_s with ``tangent``; only that without
        ``step``), see :func:`~nurbscli.robot.ik.kkt.kkt_step`, with the
        free joint's rows."""
        robot, nr, g, hd = pb.robot, self.nr, self.g, self.hd
        tangent = self.sensitivity_rows(pb, tangent)
        curv = self.curvature(pb, lam)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            # a singular KKT system gives inf/NaN rows here; they are caught as bad
            dq, lnew, bad, qs = kkt_step(
                robot, self.axes, self.jac, hd[:nr], g[:nr], lam, self.res, tangent, step, curv
            )
        if bad.any():
            # Not positive definite even augmented (a saddle of the criterion, or
            # a singular J): the full system by pseudo-inverse.
            b = np.nonzero(bad)[0]
            ab = [take_points(z, b) for z in self.axes]
            jb, gb = self.jac[:, :, b], g[:nr, b]
            hb = chain_hessian(robot, ab, jb, hd[:nr, b], lam[:, b], take_points(curv, b))
            if step:
                dq[:, b], lnew[:, b] = kkt_pinv_step(hb, jb, gb, self.res[:, b])
            if qs is not None:
                qs[:, b] = kkt_pinv_step(hb, jb, np.zeros_like(gb), -tangent[:, b])[0]
        if nr < g.shape[0]:
            if step:
                dq = np.concatenate([dq, -g[nr:] / hd[nr:]])
            if qs is not None:
                qs = np.concatenate([qs, np.zeros((g.shape[0] - nr, qs.shape[1]))])
        return dq, lnew, qs

    def take(self, idx: np.ndarray) -> PointEval:
        """The evaluation at the active points ``idx`` only."""
        out = PointEval.__new__(PointEval)
        out.axes = [take_points(z, idx) for z in self.axes]
        out.trig = take_points(self.trig, idx)
        out.nr = self.nr
        for name in ("jac", "res", "g", "hd", "p", "o"):
            setattr(out, name, getattr(self, name).take(idx, axis=-1))
        out.a = None if self.a is None else self.a.take(idx)
        out.ori = None if self.ori is None else self.ori.take(idx)
        return out


def task_terms(pb: Problem, q: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The task residual and Jacobian at joints q (n, N) for targets x (k, N).

    Returns res (m, N) (position [m], orientation rows scaled by the task's
    L) and jac (n, m, N), with a zero column for a decoupled last joint.
    """
    ev = PointEval(pb, np.asarray(q, dtype=float), None, x, None)
    jac = ev.jac
    if ev.nr < pb.robot.n:
        jac = np.concatenate([jac, np.zeros((pb.robot.n - ev.nr,) + jac.shape[1:])])
    return ev.res, jac


def task_hessian(pb: Problem, q: np.ndarray, x: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """sum_k lam_k d2r_k/dq2 (n, n, N) at joints q (n, N) for targets x (k, N)
    and multipliers lam (m, N): the task's curvature as the KKT step uses it
    (position and orientation rows; for the tests). A decoupled last joint
    has zero rows and columns."""
    q = np.asarray(q, dtype=float)
    ev = PointEval(pb, q, None, x, None)
    nr, n = ev.nr, pb.robot.n
    zero = np.zeros((nr, q.shape[1]))
    h = chain_hessian(pb.robot, ev.axes, ev.jac, zero, lam, ev.curvature(pb, lam))
    out = np.zeros((n, n, q.shape[1]))
    out[:nr, :nr] = h
    return out
