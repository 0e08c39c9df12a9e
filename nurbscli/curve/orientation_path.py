"""The tool's orientation along the path, R(s), per orientation mode.

* ``fixed``: one rotation throughout.
* ``taught``: a C2 rotation spline (``scipy.spatial.transform.RotationSpline``)
  through the taught orientations with the waypoints' arc lengths as its
  times; split where merged waypoints reorient at a stop (the two sides
  meet there with different rotations: a rest-to-rest turn at the stop).
  Where consecutive taught orientations are equal and each turn between
  them spans one segment, held exactly there and turned by a C2 quintic
  geodesic on the turning segments (a spline would overshoot the holds).
* ``tangent``: R(s) = F(s) G, F = [t, r, t x r] the rotation-minimizing
  frame (:mod:`~nurbscli.curve.rmf`) and G = F(0)^T R_0 constant, so the
  tool keeps its angles to the tangent exactly. The frame is computed on a
  piece's nodes and evaluated anywhere by the cubic Hermite of r with the
  RMF's own slope r_s = -(r . C_ss) t, made perpendicular to the exact
  tangent there.

Every evaluation gives (N, 3, 3) rotations (world <- tool) and the world
angular velocity per unit arc length omega_s (N, 3) [rad/m] with its
derivative omega_ss (N, 3) [rad/m^2]: the tool's angular velocity is
omega_s s' and its angular acceleration omega_s s'' + omega_ss s'^2.
Arc lengths s are the path's, from its start [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline

from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.curve.rmf import minimal_turn, perpendicular, rotation_minimizing
from nurbscli.curve.taught_orientation import to_scipy

TIME_GAP = 1e-12
"""Waypoints closer than this [m] in arc length share one spline time (an
approximating fit's dropped points sit on their corner's parameter)."""


@dataclass(frozen=True, kw_only=True, eq=False)
class Frames:
    """Rotations (N, 3, 3), omega_s (N, 3) [rad/m] and omega_ss (N, 3) [rad/m^2]."""

    rot: np.ndarray
    omega_s: np.ndarray
    omega_ss: np.ndarray


@dataclass(frozen=True, kw_only=True, eq=False)
class SplineOrientation:
    """A constant rotation (one time) or a RotationSpline through (times, rotations)."""

    times: np.ndarray
    quat: np.ndarray  # (k, 4) scipy order [x, y, z, w]

    def at(self, s: np.ndarray, u: np.ndarray | None = None) -> Frames:
        s = np.asarray(s, dtype=float).reshape(-1)
        n = s.size
        if len(self.times) < 2:
            rot = np.broadcast_to(Rotation.from_quat(self.quat[0]).as_matrix(), (n, 3, 3)).copy()
            return Frames(rot=rot, omega_s=np.zeros((n, 3)), omega_ss=np.zeros((n, 3)))
        if _holds(self.quat):
            return _held_frames(self.times, self.quat, s)
        spline = _spline(self.times, self.quat)
        sc = np.clip(s, self.times[0], self.times[-1])
        rot = spline(sc).as_matrix()
        inside = ((s >= self.times[0]) & (s <= self.times[-1]))[:, None]
        w_b = np.where(inside, spline(sc, 1), 0.0)
        a_b = np.where(inside, spline(sc, 2), 0.0)
        return Frames(
            rot=rot,
            omega_s=np.einsum("nij,nj->ni", rot, w_b),
            omega_ss=np.einsum("nij,nj->ni", rot, a_b),
        )


def _spline(times: np.ndarray, quat: np.ndarray) -> RotationSpline:
    return RotationSpline(times, Rotation.from_quat(quat))


HOLD_ANGLE = 1e-9
"""[rad] consecutive taught orientations this close are one held orientation."""


def _steps(quat: np.ndarray) -> np.ndarray:
    """The angle between consecutive rotations (k-1,) [rad] (scipy order quaternions)."""
    rot = Rotation.from_quat(quat)
    return (rot[:-1].inv() * rot[1:]).magnitude()


def _holds(quat: np.ndarray) -> bool:
    """Whether the orientation is held between some waypoints and every turn
    between holds spans one segment: then R(s) is held exactly where the
    taught orientations are equal (a C2 spline through them would overshoot
    next to the turn) and turns by the quintic of :func:`_held_frames`.
    A turn over several segments keeps the spline through all of them."""
    moving = _steps(quat) >= HOLD_ANGLE
    if moving.all():
        return False
    return not (moving[1:] & moving[:-1]).any()


def _held_frames(times: np.ndarray, quat: np.ndarray, s: np.ndarray) -> Frames:
    """R(s) held on the segments between equal orientations and, on each
    segment between different ones, the geodesic R_a Exp(theta(sigma) k) with
    theta = Theta (10 sigma^3 - 15 sigma^4 + 6 sigma^5), sigma = (s - s_a)/L:
    its rate and acceleration vanish at both ends, so R is C2 in arc length
    where it meets a hold. omega_s = R_a k theta', omega_ss = R_a k theta''."""
    rot = Rotation.from_quat(quat)
    j = np.clip(np.searchsorted(times, s, side="right") - 1, 0, len(times) - 2)
    length = times[j + 1] - times[j]
    sigma = np.clip((s - times[j]) / length, 0.0, 1.0)
    rel = (rot[:-1].inv() * rot[1:]).as_rotvec()[j]  # Theta k per segment
    p = sigma**3 * (10.0 + sigma * (-15.0 + 6.0 * sigma))
    dp = 30.0 * sigma**2 * (1.0 - sigma) ** 2
    ddp = 60.0 * sigma * (1.0 - sigma) * (1.0 - 2.0 * sigma)
    inside = ((s > times[0]) & (s < times[-1]))[:, None]
    start = rot[j]
    out = (start * Rotation.from_rotvec(rel * p[:, None])).as_matrix()
    axis_world = start.apply(rel)  # Theta (R_a k)
    return Frames(
        rot=out,
        omega_s=np.where(inside, axis_world * (dp / length)[:, None], 0.0),
        omega_ss=np.where(inside, axis_world * (ddp / length**2)[:, None], 0.0),
    )


def spline_segments(s_way: np.ndarray, arrival: np.ndarray, departure: np.ndarray, turns):
    """The taught orientation as splines, one per stretch between reorienting
    waypoints: ``turns`` (indices) start a new spline with their departure
    (a turn at the first waypoint: the first spline; one at the last is the
    end turn's, after the path).

    s_way (k,) [m] the waypoints' arc lengths; arrival, departure (k, 4) [w, x, y, z].
    Returns (breaks (J+1,) [m], segments (J,) of SplineOrientation).
    """
    turning = {int(i) for i in turns}
    cuts = [0, *sorted(i for i in turning if 0 < i < len(s_way) - 1), len(s_way) - 1]
    segments, breaks = [], [float(s_way[0])]
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        q = np.array(arrival[a : b + 1], dtype=float)
        if a in turning:  # (the first waypoint too: the path leaves after its turn)
            q[0] = departure[a]
        times = np.asarray(s_way[a : b + 1], dtype=float)
        keep = np.concatenate([[True], np.diff(times) > TIME_GAP])
        segments.append(SplineOrientation(times=times[keep], quat=to_scipy(q[keep])))
        breaks.append(float(s_way[b]))
    return np.array(breaks), tuple(segments)


@dataclass(frozen=True, kw_only=True, eq=False)
class TangentOrientation:
    """R = F(s) G on one piece: the RMF's reference vectors r at the piece's nodes."""

    curve: NurbsCurve
    s: np.ndarray  # (M,) [m] nodes, the path's arc length
    r: np.ndarray  # (M, 3)
    r_s: np.ndarray  # (M, 3) [1/m]
    g: np.ndarray  # (3, 3)
    u_range: tuple[float, float]

    def at(self, s: np.ndarray, u: np.ndarray) -> Frames:
        s = np.asarray(s, dtype=float).reshape(-1)
        t, c_ss, c_sss = unit_derivatives(self.curve, np.asarray(u, dtype=float), self.u_range)
        r = _cubic_hermite(self.s, self.r, self.r_s, np.clip(s, self.s[0], self.s[-1]))
        r = r - np.einsum("ij,ij->i", r, t)[:, None] * t
        r /= np.linalg.norm(r, axis=1)[:, None]
        frame = np.stack([t, r, np.cross(t, r)], axis=2)
        return Frames(rot=frame @ self.g, omega_s=np.cross(t, c_ss), omega_ss=np.cross(t, c_sss))


def unit_derivatives(curve: NurbsCurve, u: np.ndarray, u_range) -> tuple[np.ndarray, ...]:
    """The unit tangent, C_ss and the part of C_sss across the tangent at u (N, 3) each;
    at the stretch's ends the one-sided derivatives from inside it."""
    u = u.reshape(-1)
    d = curve.derivatives(u, 3)
    left = u >= u_range[1]
    if left.any():
        dl = curve.derivatives(u[left], 3, side="left")
        for k in range(4):
            d[k][left] = dl[k]
    speed = np.linalg.norm(d[1], axis=1)
    u_s = 1.0 / speed
    u_ss = -np.einsum("ij,ij->i", d[1], d[2]) * u_s**4
    t = d[1] * u_s[:, None]
    c_ss = d[2] * (u_s**2)[:, None] + d[1] * u_ss[:, None]
    c_sss = d[3] * (u_s**3)[:, None] + 3.0 * d[2] * (u_s * u_ss)[:, None]
    return t, c_ss, c_sss


def _cubic_hermite(x: np.ndarray, y: np.ndarray, dy: np.ndarray, xq: np.ndarray) -> np.ndarray:
    j = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, len(x) - 2)
    h = x[j + 1] - x[j]
    tau = ((xq - x[j]) / h)[:, None]
    h00 = (1 + 2 * tau) * (1 - tau) ** 2
    h10 = tau * (1 - tau) ** 2
    h01 = tau**2 * (3 - 2 * tau)
    h11 = tau**2 * (tau - 1)
    hh = h[:, None]
    return h00 * y[j] + h10 * hh * dy[j] + h01 * y[j + 1] + h11 * hh * dy[j + 1]


def tangent_piece(
    curve: NurbsCurve, s: np.ndarray, u: np.ndarray, u_range, r0: np.ndarray, g: np.ndarray
) -> TangentOrientation:
    """The RMF of one piece on its nodes (s (M,) the path's arc length, u (M,)),
    starting from r0 (3,) (made perpendicular to the first tangent)."""
    t, c_ss, _ = unit_derivatives(curve, u, u_range)
    x = curve(u)
    r = rotation_minimizing(x, t, perpendicular(t[0], r0))
    r_s = -np.einsum("ij,ij->i", r, c_ss)[:, None] * t
    return TangentOrientation(curve=curve, s=s, r=r, r_s=r_s, g=g, u_range=tuple(u_range))


def tangent_reference(
    curve: NurbsCurve, u0: float, rot0: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(r0 (3,), G (3, 3)) of the tangent mode: r0 across the start tangent (from
    the tool's own axes), G = F(0)^T R_0 the tool in the start frame."""
    t0 = unit_derivatives(curve, np.array([u0]), (u0, np.inf))[0][0]
    r0 = perpendicular(t0, rot0[:, 2] if abs(np.dot(rot0[:, 2], t0)) < 0.99 else rot0[:, 0])
    frame = np.column_stack([t0, r0, np.cross(t0, r0)])
    return r0, frame.T @ rot0


def carried_reference(prev: TangentOrientation, t_next: np.ndarray) -> np.ndarray:
    """The next piece's r0 after a corner: the previous end's r turned with the
    tangent by the smallest rotation (the tool turns with it at the stop)."""
    t_end = unit_derivatives(prev.curve, np.array([prev.u_range[1]]), prev.u_range)[0][0]
    return minimal_turn(t_end, t_next) @ prev.r[-1]
