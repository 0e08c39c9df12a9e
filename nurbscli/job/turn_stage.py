"""Rest-to-rest reorientation at a stop: its joint path, its timing, its rows.

Where the orientation arriving at a stop differs from the one leaving it
(merged waypoints with different orientations; the tangent frame's jump
at a corner stop), :func:`stop_turn` inserts a turn in place: the position
held, the tool turning about the fixed axis of the relative rotation
R_a^T R_d (the geodesic) from R_a to R_d, timed by
:func:`nurbscli.plan.reorientation.rest_to_rest`.

Limits of the turn: ``wmax``/``alphamax`` where given; with a robot, also
the joints' vmax/amax along the turn's joint path q(theta) (|q_theta|
theta' <= vmax, |q_theta| theta'' + |q_theta theta| theta'^2 <= amax);
where neither gives a bound, :data:`DEFAULT_WMAX` and
:data:`DEFAULT_ALPHAMAX`. The joint path is solved by the pose IK with
the angle as its parameter (scaled by :data:`TURN_LENGTH` into the IK's
metres), from the arriving joints, so the next piece continues from its
end: the joints move continuously through the turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from nurbscli.curve.taught_orientation import from_scipy
from nurbscli.plan.angular_limits import AngularLimits
from nurbscli.plan.reorientation import (
    DEFAULT_ALPHAMAX,
    DEFAULT_WMAX,
    TurnProfile,
    rest_to_rest,
    trapezoid_time,
)

TURN_LENGTH = 0.1
"""[m/rad] the turn's joint path is solved in s = TURN_LENGTH * theta (the IK's scale)."""

TURN_STEP = 1e-3
"""[m] the turn's IK grid spacing in that s (0.57 deg)."""

TURN_MIN_ANGLE = 1e-9
"""[rad] a smaller change of orientation at a stop is no turn (the IK's orientation tolerance)."""

# Share of amax left for theta'' after the speed's centripetal term.
_ACCEL_SHARE = 0.5


@dataclass(frozen=True, kw_only=True, eq=False)
class Turn:
    """One rest-to-rest turn at the stop ending piece ``after``.

    Attributes
    ----------
    after : int, the piece whose end stop it is at: -1 before the first piece
        (a turn at the first waypoint), the last piece after the path
    profile : TurnProfile, theta(t) on N + 1 periods (its first row is the
        stop's, its last the next piece's first)
    min_time : float [s], the unrounded optimum under the turn's limits
    quat : (N+1, 4) [w, x, y, z] the tool's orientation
    omega : (N+1,) [rad/s] its angular speed
    q, dq, ddq : (N+1, n) joints [rad or m] and their rates, or None without a robot
    end_q : (n,) the joints at its end (the next piece's start), or None
    start_distance : float [m] or None, how far the tool at the IK's start
        (home, or the start joints) is from the turn's position (a robot's)
    """

    after: int
    profile: TurnProfile
    min_time: float
    quat: np.ndarray
    omega: np.ndarray
    q: np.ndarray | None = None
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None
    end_q: np.ndarray | None = None
    start_distance: float | None = None

    @property
    def rows(self) -> int:
        """The rows it inserts between the stop's and the next piece's first: N - 1."""
        return self.profile.periods - 1


def stop_turn(
    after,
    arriving,
    leaving,
    position,
    angular: AngularLimits,
    period,
    robot,
    start_q,
    *,
    joints_time: bool = True,
):
    """The turn at a stop from ``arriving`` to ``leaving`` (3, 3), or None (no turn).

    ``position`` (3,) [m] is the stop's; with ``robot``, ``start_q`` (n,)
    the arriving joints (None at the path's start: the IK's start branch).
    ``joints_time``: the joints' vmax/amax time the turn too (``--joint-limits
    slow``); without it (``error``) only the angular limits do, and the
    joints' check of the whole run reports a joint over its limit. Raises
    the IK's PathPointError (its ``s`` the turn's pseudo arc length
    TURN_LENGTH * theta) where the turn is singular.
    """
    rotvec = Rotation.from_matrix(arriving.T @ leaving).as_rotvec()
    angle = float(np.linalg.norm(rotvec))
    if angle <= TURN_MIN_ANGLE:
        return None
    axis = rotvec / angle  # in the tool frame: R(theta) = R_a exp(theta axis)
    path = None if robot is None else turn_path(robot, arriving, axis, angle, position, start_q)
    rates = None if path is None or not joints_time else _joint_rates(path)
    wmax, alphamax = turn_limits(angular, robot if joints_time else None, rates)
    profile = rest_to_rest(angle, wmax, alphamax, period)
    rot = _rotations(arriving, axis, profile.theta)
    fields = {}
    if path is not None:
        fields = _turn_joints(robot, path, profile, rot, position)
        slow = _over(robot, fields["dq"], fields["ddq"]) if joints_time else 1.0
        if slow > 1.0:  # the Hermite between the grid's nodes: stretch, once
            profile = rest_to_rest(angle, wmax / slow, alphamax / slow**2, period)
            rot = _rotations(arriving, axis, profile.theta)
            fields = _turn_joints(robot, path, profile, rot, position)
        fields["end_q"] = path.q[-1]
        fields["start_distance"] = float(path.start_distance)
    return Turn(
        after=after,
        profile=profile,
        min_time=trapezoid_time(angle, wmax, alphamax),
        quat=from_scipy(Rotation.from_matrix(rot).as_quat()),
        omega=np.abs(profile.rate),
        **fields,
    )


def turn_path(robot, arriving, axis, angle: float, position, start_q):
    """The pose IK's joint path over the turn, s = TURN_LENGTH * theta (M,) [m]."""
    from nurbscli.robot.ik import solve_path

    m = max(3, math.ceil(angle * TURN_LENGTH / TURN_STEP) + 1)
    theta = np.linspace(0.0, angle, m)
    world_axis = arriving @ axis
    return solve_path(
        robot,
        TURN_LENGTH * theta,
        np.tile(np.asarray(position, dtype=float), (m, 1)),
        _rotations(arriving, axis, theta),
        omega_s=np.tile(world_axis / TURN_LENGTH, (m, 1)),
        start_q=start_q,
    )


def _rotations(arriving, axis, theta) -> np.ndarray:
    """(N, 3, 3) R_a exp(theta axis)."""
    turn = Rotation.from_rotvec(np.outer(theta, axis))
    return (Rotation.from_matrix(arriving) * turn).as_matrix()


def _joint_rates(path) -> tuple[np.ndarray, np.ndarray]:
    """(max |q_theta|, max |q_theta theta|) (n,) each over the turn's nodes."""
    q_t = np.abs(path.q_s).max(axis=0) * TURN_LENGTH
    q_tt = np.abs(path.q_ss).max(axis=0) * TURN_LENGTH**2
    return q_t, q_tt


def turn_limits(angular: AngularLimits, robot, rates) -> tuple[float, float]:
    """(W [rad/s], A [rad/s^2]) of the turn: the angular limits, the joints', the defaults."""
    w = math.inf if angular.wmax is None else angular.wmax
    a = math.inf if angular.alphamax is None else angular.alphamax
    if rates is not None:
        q_t, q_tt = rates
        vmax, amax = np.asarray(robot.vmax, float), np.asarray(robot.amax, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = min(w, float(np.min(np.where(q_t > 0, vmax / q_t, np.inf))))
            w = min(
                w, float(np.min(np.where(q_tt > 0, np.sqrt(_ACCEL_SHARE * amax / q_tt), np.inf)))
            )
            if not math.isfinite(w):
                w = min(DEFAULT_WMAX, w)
            room = np.where(np.isfinite(amax), amax - q_tt * w * w, np.inf)
            a = min(a, float(np.min(np.where(q_t > 0, room / q_t, np.inf))))
    return (w if math.isfinite(w) else DEFAULT_WMAX), (a if math.isfinite(a) else DEFAULT_ALPHAMAX)


def _turn_joints(robot, path, profile: TurnProfile, rot, position) -> dict:
    """q, dq, ddq (N+1, n) at the turn's rows."""
    from nurbscli.robot.ik import joints_at
    from nurbscli.robot.joint_limits import joint_rates_at

    s = TURN_LENGTH * profile.theta
    x = np.tile(np.asarray(position, dtype=float), (len(s), 1))
    q, _ = joints_at(robot, path, s, x, rot)
    q_s, q_ss = joint_rates_at(path, s)
    q_t, q_tt = q_s * TURN_LENGTH, q_ss * TURN_LENGTH**2
    rate, accel = profile.rate[:, None], profile.accel[:, None]
    return {"q": q, "dq": q_t * rate, "ddq": q_t * accel + q_tt * rate**2}


def _over(robot, dq, ddq) -> float:
    """The largest of |dq| / vmax and sqrt(|ddq| / amax) over the rows (1: within)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.abs(dq).max(axis=0) / np.asarray(robot.vmax, float)
        a = np.sqrt(np.abs(ddq).max(axis=0) / np.asarray(robot.amax, float))
    ratios = np.nan_to_num(np.concatenate([v, a]), nan=0.0)
    return max(1.0, float(ratios.max()))


def piece_turn(
    ori, frames, previous, piece, robot, start_q, period: float, joints_time: bool = True
) -> Turn | None:
    """The turn at the stop before ``piece``, or None.

    ``frames`` are (the previous piece's, this piece's) PieceFrames;
    ``previous`` (index, Setpoints) the previous piece and setpoints of it
    whose last row is the stop (its last chunk will do: the piece's s);
    ``start_q`` the joints there. A singular turn is an error at the stop
    (its ``s`` 0: the start of ``piece``).
    """
    after, sp = previous
    arriving = frames[0](sp.s[-1:], sp.u[-1:]).rot[0]
    leaving = frames[1](np.zeros(1), np.array([piece.u0])).rot[0]
    args = (after, arriving, leaving, sp.xyz[-1], ori.angular, period, robot, start_q)
    return _at(0.0, *args, joints_time=joints_time)


def start_turn(ori, frames, piece, position, robot, start_q, period: float, joints_time=True):
    """The turn in place at the first waypoint before the path moves (``after``
    -1), from ``ori.start_turn`` to the first piece's orientation (``frames``,
    its PieceFrames) at ``position`` (3,) [m], or None. With a robot its
    joints start on the IK's start branch (``start_q``, or home: None)."""
    if ori.start_turn is None:
        return None
    leaving = frames(np.zeros(1), np.array([piece.u0])).rot[0]
    args = (-1, ori.start_turn, leaving, position, ori.angular, period, robot, start_q)
    return _at(0.0, *args, joints_time=joints_time)


def end_turn(ori, frames, last, robot, end_q, period: float, joints_time=True):
    """The turn in place at the last waypoint after the path arrives (``after``
    the last piece), to ``ori.end_turn``, or None. ``last`` (index,
    Setpoints) is the last piece and its last rows (piece-local s),
    ``end_q`` the joints there; a singular turn is an error at the path's end."""
    if ori.end_turn is None:
        return None
    after, sp = last
    arriving = frames(sp.s[-1:], sp.u[-1:]).rot[0]
    args = (after, arriving, ori.end_turn, sp.xyz[-1], ori.angular, period, robot, end_q)
    return _at(float(sp.s[-1]), *args, joints_time=joints_time)


def _at(s: float, *args, joints_time: bool) -> Turn | None:
    """:func:`stop_turn`, a singular turn's PathPointError placed at the
    piece's arc length ``s`` [m] (where the turn is)."""
    from nurbscli.robot.ik import PathPointError

    try:
        return stop_turn(*args, joints_time=joints_time)
    except PathPointError as exc:
        exc.s = s
        raise


def turn_before(ori, frames, where, robot, start, period: float, slow: bool):
    """The rest-to-rest turn before ``piece`` (its PieceFrames ``frames``),
    from the joints ``start``, or None: at the stop ending the previous piece
    (``where``: the previous frames (one or none), the plans so far, the
    piece and its first point), or at the first waypoint before the path;
    ``slow``: the joints' limits time the turn."""
    previous, plans, piece, point = where
    if not previous:
        return start_turn(ori, frames, piece, point, robot, start, period, slow)
    stop = plans[-1].rows.last  # the stop's row (never the whole piece)
    pair = (previous[0], frames)
    return piece_turn(ori, pair, (len(plans) - 1, stop), piece, robot, start, period, slow)
