"""The orientation part of the interpolation stage: R(s) per piece, its columns, its summary.

:func:`orientation_job` turns a fit's orientation mode and taught
orientations (and the robot's at home, for ``fixed``/``tangent`` without
any) into an :class:`OrientationJob`; :meth:`OrientationJob.piece` gives
each piece's frames as a callable of the piece's arc length and the curve
parameter, which the IK, the joints' check and the angular limits share.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from nurbscli.curve.fitting import Fit
from nurbscli.curve.orientation_path import (
    SplineOrientation,
    carried_reference,
    spline_segments,
    tangent_piece,
    tangent_reference,
    unit_derivatives,
)
from nurbscli.curve.program_preprocess import reorients
from nurbscli.curve.taught_orientation import continuous_signs, from_scipy, to_scipy
from nurbscli.errors import InputError
from nurbscli.modes import Orientation
from nurbscli.plan.angular_limits import AngularLimits


@dataclass(frozen=True, kw_only=True, eq=False)
class PieceFrames:
    """One piece's orientation: ``frames(s, u)`` with s from the piece's start [m]."""

    source: object
    s0: float

    def __call__(self, s, u):
        return self.source.at(self.s0 + np.asarray(s, dtype=float), u)


@dataclass(frozen=True, kw_only=True, eq=False)
class OrientationJob:
    """How the tool's orientation follows the path in this interpolation.

    Attributes
    ----------
    mode : Orientation (never free)
    angular : AngularLimits
    rot0 : (3, 3) the orientation at the path's start (world <- tool)
    breaks, segments : the fixed/taught orientation's splines and where they meet [m]
    curve : the fit's curve
    start_turn : (3, 3) or None, the orientation the tool has at the first
        waypoint before it turns in place to the path's (taught: the first
        waypoint's two orientations differ)
    end_turn : (3, 3) or None, the orientation it turns to in place at the
        last waypoint after arriving (taught: the last waypoint's differ)
    """

    mode: Orientation
    angular: AngularLimits
    rot0: np.ndarray
    curve: object
    breaks: np.ndarray = field(default_factory=lambda: np.zeros(1))
    segments: tuple = ()
    start_turn: np.ndarray | None = None
    end_turn: np.ndarray | None = None

    def meta_keys(self) -> dict:
        """The setpoint metadata's orientation keys."""
        return {
            "orientation": str(self.mode),
            "wmax": self.angular.wmax,
            "alphamax": self.angular.alphamax,
        }

    def piece(self, piece, grid, previous: PieceFrames | None) -> PieceFrames:
        """The frames of ``piece`` (planned on ``grid``), after ``previous``'s."""
        s0 = float(self.curve.arc_length(np.array([piece.u0]))[0])
        if self.mode is not Orientation.TANGENT:
            j = int(np.clip(np.searchsorted(self.breaks, s0 + 0.5 * grid.length) - 1, 0, None))
            return PieceFrames(source=self.segments[min(j, len(self.segments) - 1)], s0=s0)
        u_range = (piece.u0, piece.u1)
        if previous is None:
            r0, g = tangent_reference(self.curve, piece.u0, self.rot0)
        else:
            t0 = unit_derivatives(self.curve, np.array([piece.u0]), u_range)[0][0]
            r0, g = carried_reference(previous.source, t0), previous.source.g
        src = tangent_piece(self.curve, s0 + grid.s, grid.u, u_range, r0, g)
        return PieceFrames(source=src, s0=s0)


def orientation_job(
    fit: Fit, robot, angular: AngularLimits, mode: Orientation | str | None = None
) -> OrientationJob | None:
    """The orientation of an interpolation (None: free, position only).

    ``mode`` (the interpolate command's ``--orientation``) overrides the
    curve's own. Without taught orientations, ``fixed`` and ``tangent``
    start from the robot's orientation at home.
    """
    mode = fit.orientation if mode is None else Orientation.parse(mode, "orientation")
    if mode is Orientation.FREE:
        return None
    quat = fit.orientations
    if quat is None:
        if mode is Orientation.TAUGHT:
            raise InputError(
                "{orientation} taught, but the curve holds no orientations",
                expected="a curve fitted from waypoints with rpy or quat",
                fields="orientation",
            )
        if robot is None:
            raise InputError(
                f"{{orientation}} {mode} without orientations or a robot",
                expected="rpy or quat on the first waypoint, or a robot (its orientation at home)",
                fields="orientation",
            )
        from nurbscli.robot import fk

        rot0 = fk(robot, robot.home)[:3, :3]
        quat = np.tile(from_scipy(Rotation.from_matrix(rot0).as_quat()), (len(fit.waypoints), 1))
    rot0 = Rotation.from_quat(to_scipy(quat[0])[0]).as_matrix()
    curve = fit.curve
    s_way = curve.arc_length(np.asarray(fit.params, dtype=float))
    ends: dict = {}
    if mode is Orientation.FIXED:
        segments = (SplineOrientation(times=s_way[:1], quat=to_scipy(quat[:1])),)
        breaks = np.array([s_way[0], s_way[-1]])
    else:
        departures = quat if fit.departures is None else fit.departures
        turns = np.flatnonzero(reorients(quat, departures))
        breaks, segments = spline_segments(s_way, quat, departures, turns)
        if mode is Orientation.TAUGHT:
            ends = _end_turns(quat, departures, turns)
    return OrientationJob(
        mode=mode,
        angular=angular,
        rot0=rot0,
        curve=curve,
        breaks=breaks,
        segments=segments,
        **ends,
    )


def _end_turns(arrival, departure, turns) -> dict:
    """``start_turn`` and ``end_turn`` of a taught orientation (those that turn):
    the first waypoint's arriving orientation, the last's departing one (3, 3)."""
    out = {}
    if 0 in turns:
        out["start_turn"] = Rotation.from_quat(to_scipy(arrival[0])[0]).as_matrix()
    if len(arrival) - 1 in turns:
        out["end_turn"] = Rotation.from_quat(to_scipy(departure[-1])[0]).as_matrix()
    return out


def orientation_columns(frames: PieceFrames, sp) -> tuple[np.ndarray, np.ndarray]:
    """A piece's quaternions [w, x, y, z] (N, 4) and scheduled angular speed (N,) [rad/s]."""
    f = frames(sp.s, sp.u)
    quat = from_scipy(Rotation.from_matrix(f.rot).as_quat())
    return quat, np.linalg.norm(f.omega_s, axis=1) * sp.feed


def with_orientation(sp, path_plan, pieces_frames) -> object:
    """The joined setpoints with their quat and omega columns (dwell rows at rest)."""
    cols = [
        orientation_columns(f, p.setpoints)
        for f, p in zip(pieces_frames, path_plan.plans, strict=True)
    ]
    turns = path_plan.turns
    quat = path_plan.fill_turns(path_plan.gather([c[0] for c in cols]), [t.quat for t in turns])
    quat = continuous_signs(quat)
    omega = path_plan.gather([c[1] for c in cols], rest=0.0)
    omega = path_plan.fill_turns(omega, [t.omega for t in turns])
    return sp.with_orientation(quat, omega)


def check_orientation_options(
    ori: OrientationJob | None, angular: AngularLimits, scheduler
) -> None:
    """Angular limits belong to an orientation; the paper's scheduler has neither (exit 2)."""
    from nurbscli.modes import Scheduler

    if ori is None and angular.any:
        given = tuple(k for k in ("wmax", "alphamax") if getattr(angular, k) is not None)
        raise InputError(
            " and ".join("{" + k + "}" for k in given) + " given, but the orientation is free",
            expected="{orientation} fixed, taught or tangent, for the angular limits to act on",
            fields=(*given, "orientation"),
        )
    if ori is not None and scheduler is Scheduler.PAPER:
        raise InputError(
            f"{{scheduler}} paper with {{orientation}} {ori.mode}",
            expected="the look-ahead scheduler: the paper's method plans the position only",
            fields=("scheduler", "orientation"),
        )


def angular_sources(ori: OrientationJob, frames: PieceFrames, limits, settings) -> tuple:
    """The piece's angular limits as a PathLimit (none without wmax/alphamax)."""
    if not ori.angular.any:
        return ()
    from nurbscli.plan.angular_limits import OrientationLimit

    return (
        OrientationLimit(
            limits=ori.angular,
            frames=frames,
            period=limits.period,
            margin=settings.joint_check_margin,
            edges=settings.accel_polygon_edges,
        ),
    )


def orientation_masks(sp, angular: AngularLimits, period: float) -> dict[str, np.ndarray]:
    """Where wmax and alphamax bind, on the servo's finite differences of the quaternions."""
    from nurbscli.constants import BIND_FRACTION
    from nurbscli.plan.angular_limits import fd_rates

    near = 1.0 - BIND_FRACTION
    speed, accel = fd_rates(sp.quat, period)
    out = {}
    if angular.wmax is not None:
        out["wmax"] = np.concatenate([[False], speed >= near * angular.wmax])
    if angular.alphamax is not None:
        out["alphamax"] = np.concatenate([[False], accel >= near * angular.alphamax, [False]])
    return out


def orientation_summary(summary, sp, joints, period: float):
    """The summary with the orientation's keys (formats-2 section 10)."""
    from dataclasses import replace

    from nurbscli.plan.angular_limits import fd_rates

    speed, _ = fd_rates(sp.quat, period)
    fd = float(speed.max(initial=0.0))
    residual = None
    if joints is not None:
        paths = joints[0]
        on_grid = max(getattr(p, "orientation_residual", 0.0) for p in paths)
        residual = float(max(on_grid, joints[2] if len(joints) > 2 else 0.0))
    return replace(
        summary,
        max_orientation_residual=residual,
        max_omega=max(float(sp.omega.max()), fd),
        fd_omega_max=fd,
    )
