"""Cubic NURBS interpolation of waypoints (paper section 2.2), and the Fit value.

Parameters by cumulative chord length (eq. 6), a clamped knot vector with the
waypoints' parameters as interior knots (eq. 5), and the collocation system
(eqs. 7-8) closed by two end conditions, solved as a banded system.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import solve_banded

from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.errors import InputError
from nurbscli.modes import EndCondition, Parametrization


@dataclass(frozen=True, kw_only=True)
class Stop:
    """An exact stop of the path: the feed is 0 at the parameter u, where the tool rests.

    Attributes
    ----------
    u : float, the curve parameter (a knot of multiplicity ``degree`` inside the path)
    dwell : float [s], how long the tool rests there (0: it leaves at once)
    waypoint : int or None, the taught waypoint (1-based, file order) it is at
    """

    u: float
    dwell: float = 0.0
    waypoint: int | None = None


@dataclass(frozen=True, kw_only=True)
class SegmentFeed:
    """A speed limit on the stretch [u0, u1] of the path (a taught segment's ``feed``).

    Attributes
    ----------
    u0, u1 : float, the parameters of the segment's ends (u0 < u1)
    vmax : float [m/s]
    waypoint : int or None, the taught waypoint (1-based) whose ``feed`` it is
    """

    u0: float
    u1: float
    vmax: float
    waypoint: int | None = None


@dataclass(frozen=True, kw_only=True, eq=False)
class Fit:
    """A fitted curve with what it was fitted from.

    Attributes
    ----------
    curve : NurbsCurve
    waypoints : (m, 3) array [m]
    params : (m,) array, the waypoints' parameters on [0, 1]
    parametrization : Parametrization
    end : EndCondition
    name : the job's name, carried through pipes (plots' titles)
    stops : the path's stops in increasing u, its two ends included when they
        carry a dwell (the ends always end a piece: the planner adds them)
    feeds : segment speed limits
    source : the waypoint file, for messages that name a waypoint
    waypoint_lines : each waypoint's line in ``source`` (None where unknown)
    waypoint_numbers : each waypoint's number in the taught file (1-based;
        merged points are missing), default 1..m
    """

    curve: NurbsCurve
    waypoints: np.ndarray
    params: np.ndarray
    parametrization: Parametrization
    end: EndCondition
    name: str | None = None
    stops: tuple[Stop, ...] = ()
    feeds: tuple[SegmentFeed, ...] = ()
    source: str | None = None
    waypoint_lines: tuple[int | None, ...] = ()
    waypoint_numbers: tuple[int, ...] = ()

    @property
    def interior_stops(self) -> tuple[Stop, ...]:
        """The stops strictly inside the path's domain."""
        lo, hi = self.curve.domain
        return tuple(s for s in self.stops if lo < s.u < hi)


def waypoint_params(
    points: np.ndarray, method: Parametrization | str = Parametrization.CHORD
) -> np.ndarray:
    """Parameters of the waypoints on [0, 1], (m,).

    ``chord`` is eq. (6): u_i - u_{i-1} proportional to |q_i - q_{i-1}|;
    ``centripetal`` uses its square root (Lee 1989); ``uniform`` equal steps.
    """
    method = Parametrization.parse(method, "param")
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if method is Parametrization.CENTRIPETAL:
        steps = np.sqrt(chords)
    elif method is Parametrization.UNIFORM:
        steps = np.ones_like(chords)
    else:
        steps = chords
    u = np.concatenate([[0.0], np.cumsum(steps)])
    u /= u[-1]
    u[-1] = 1.0
    return u


def clamped_knots(params: np.ndarray, degree: int = 3) -> np.ndarray:
    """Eq. (5): degree+1 knots at 0 and at 1, the interior params between."""
    return np.concatenate([np.zeros(degree + 1), params[1:-1], np.ones(degree + 1)])


def bessel_end_tangents(points: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """End derivatives of the parabolas through the first and last three points."""

    def parabola_slope(x, q, at):
        x0, x1, x2 = x
        return (
            q[0] * (2 * at - x1 - x2) / ((x0 - x1) * (x0 - x2))
            + q[1] * (2 * at - x0 - x2) / ((x1 - x0) * (x1 - x2))
            + q[2] * (2 * at - x0 - x1) / ((x2 - x0) * (x2 - x1))
        )

    if len(points) < 3:
        d = points[-1] - points[0]
        return d, d
    start = parabola_slope(params[:3], points[:3], params[0])
    end = parabola_slope(params[-3:], points[-3:], params[-1])
    return start, end


def _direction(vec, field: str) -> np.ndarray:
    v = np.asarray(vec, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{{{field}}} {vec!r} is not a 3-vector", expected="X,Y,Z", fields=field)
    norm = np.linalg.norm(v)
    if not norm > 0:
        raise InputError(
            f"{{{field}}} is the zero vector", expected="a non-zero direction", fields=field
        )
    return v / norm


def fit_waypoints(
    points,
    *,
    param: Parametrization | str = Parametrization.CHORD,
    end: EndCondition | str = EndCondition.NATURAL,
    start_tangent=None,
    end_tangent=None,
) -> Fit:
    """Interpolate waypoints with a cubic B-spline (unit weights).

    Parameters
    ----------
    points : (m, 3) array [m]
        Waypoints, m >= 2, no two consecutive ones equal.
    param : Parametrization
    end : EndCondition
        ``natural``: C''(0) = C''(1) = 0. ``tangent``: C'(0), C'(1) along the
        given directions (or Bessel estimates), with |C'| equal to the total
        chord length, the natural speed of a parameter on [0, 1].
    start_tangent, end_tangent : (3,) array, optional
        Directions for ``end="tangent"``.

    Returns
    -------
    Fit
        Two waypoints give a straight line of degree 1.
    """
    q = np.asarray(points, dtype=float)
    if q.ndim != 2 or q.shape[1] != 3 or len(q) < 2:
        raise InputError(
            f"waypoints have shape {q.shape}", expected="at least 2 points of 3 coordinates"
        )
    param = Parametrization.parse(param, "param")
    end = EndCondition.parse(end, "end")
    tangents_given = start_tangent is not None or end_tangent is not None
    if end is not EndCondition.TANGENT and tangents_given:
        raise InputError(
            "{start_tangent}/{end_tangent} given without {end} tangent",
            expected="{end} tangent",
            fields=("start_tangent", "end_tangent", "end"),
        )
    chords = np.linalg.norm(np.diff(q, axis=0), axis=1)
    same = np.flatnonzero(chords <= 1e-12 * max(1.0, float(np.abs(q).max())))
    if same.size:
        i = int(same[0])
        raise InputError(
            f"waypoints #{i + 1} and #{i + 2} (counting from 1) are the same point",
            expected="distinct consecutive waypoints",
        )
    u = waypoint_params(q, param)
    if len(q) == 2:
        if tangents_given:
            raise InputError(
                "end tangents given for two waypoints, whose fit is the straight line between them",
                expected="at least 3 waypoints for {start_tangent}/{end_tangent}",
                fields=("start_tangent", "end_tangent"),
            )
        curve = NurbsCurve(
            degree=1, knots=np.array([0.0, 0.0, 1.0, 1.0]), control_points=q, weights=np.ones(2)
        )
        return Fit(curve=curve, waypoints=q, params=u, parametrization=param, end=end)
    ctrl = _solve_cubic(q, u, _end_values(q, u, end, start_tangent, end_tangent), end)
    curve = NurbsCurve(
        degree=3, knots=clamped_knots(u, 3), control_points=ctrl, weights=np.ones(len(ctrl))
    )
    return Fit(curve=curve, waypoints=q, params=u, parametrization=param, end=end)


def _end_values(q, u, end: EndCondition, start_tangent, end_tangent) -> np.ndarray:
    """Right-hand sides of the two end conditions, (2, 3)."""
    if end is EndCondition.NATURAL:
        return np.zeros((2, 3))
    total = float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum())
    est_start, est_end = bessel_end_tangents(q, u)
    t0 = _direction(est_start if start_tangent is None else start_tangent, "start_tangent")
    t1 = _direction(est_end if end_tangent is None else end_tangent, "end_tangent")
    return np.vstack([t0, t1]) * total


def _solve_cubic(q, u, rhs_ends, end: EndCondition) -> np.ndarray:
    """Control points of the cubic through q at u with the two end conditions, (m+2, 3)."""
    p = 3
    knots = clamped_knots(u, p)
    n_ctrl = len(q) + 2
    basis = BSpline(knots, np.eye(n_ctrl), p, extrapolate=False)
    values = BSpline.design_matrix(u, knots, p).toarray()  # (m, n_ctrl), three non-zeros a row
    order = 2 if end is EndCondition.NATURAL else 1
    deriv = basis(np.array([0.0, 1.0]), nu=order)  # (2, n_ctrl)
    # Rows: C(0), end condition at 0, C(u_1..u_{m-2}), end condition at 1, C(1);
    # in this order every row's non-zeros sit on the three central diagonals.
    dense = np.vstack([values[:1], deriv[:1], values[1:-1], deriv[1:], values[-1:]])
    rhs = np.vstack([q[:1], rhs_ends[:1], q[1:-1], rhs_ends[1:], q[-1:]])
    band = np.zeros((3, n_ctrl))
    for k, off in enumerate((1, 0, -1)):
        diag = np.diagonal(dense, offset=off)
        if off >= 0:
            band[k, off:] = diag
        else:
            band[k, :off] = diag
    return solve_banded((1, 1), band, rhs)
