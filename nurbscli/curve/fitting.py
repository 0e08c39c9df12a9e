"""Cubic NURBS interpolation of waypoints (paper section 2.2), and the Fit value.

Parameters by cumulative chord length (eq. 6), a clamped knot vector with the
waypoints' parameters as interior knots (eq. 5), and the collocation system
(eqs. 7-8) closed by two end conditions, solved as a banded system in O(m)
(:mod:`nurbscli.curve.banded_fit`, the solver of taught programs, of which a
plain fit is the program of one piece).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.banded_fit import interpolate_layout
from nurbscli.curve.fit_layout import build_layout, smooth_program
from nurbscli.curve.fit_records import FitReport
from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.curve.waypoint_parameters import (
    bessel_end_tangents,
    check_tangent_options,
    unit_direction,
    waypoint_params,
)
from nurbscli.errors import InputError
from nurbscli.modes import EndCondition, Orientation, Parametrization

__all__ = [
    "Fit",
    "SegmentFeed",
    "Stop",
    "bessel_end_tangents",
    "clamped_knots",
    "fit_waypoints",
    "line_fit",
    "unit_direction",
    "waypoint_params",
]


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
    report : what the fit of a taught program reports (the curve file's
        ``fit`` block and the warnings' records); None for a plain fit
    orientation : Orientation, how the tool's orientation follows the path
    orientations : (m, 4) array or None, each waypoint's tool orientation as
        a unit quaternion [w, x, y, z] (scalar first, signs continuous); None
        when no waypoint carries one
    departures : (m, 4) array or None, the orientation each waypoint leaves
        with: its own, except where two taught points merged into one stop
        with different orientations (a rest-to-rest reorientation there)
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
    report: FitReport | None = None
    orientation: Orientation = Orientation.FREE
    orientations: np.ndarray | None = None
    departures: np.ndarray | None = None

    @property
    def interior_stops(self) -> tuple[Stop, ...]:
        """The stops strictly inside the path's domain."""
        lo, hi = self.curve.domain
        return tuple(s for s in self.stops if lo < s.u < hi)


def clamped_knots(params: np.ndarray, degree: int = 3) -> np.ndarray:
    """Eq. (5): degree+1 knots at 0 and at 1, the interior params between."""
    return np.concatenate([np.zeros(degree + 1), params[1:-1], np.ones(degree + 1)])


def fit_waypoints(
    points,
    *,
    param: Parametrization | str = Parametrization.CHORD,
    end: EndCondition | str = EndCondition.NATURAL,
    start_tangent=None,
    end_tangent=None,
) -> Fit:
    """Interpolate waypoints with a cubic B-spline (unit weights), in O(m).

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
    check_tangent_options(end, start_tangent, end_tangent)
    chords = np.linalg.norm(np.diff(q, axis=0), axis=1)
    same = np.flatnonzero(chords <= 1e-12 * max(1.0, float(np.abs(q).max())))
    if same.size:
        i = int(same[0])
        raise InputError(
            f"waypoints #{i + 1} and #{i + 2} (counting from 1) are the same point",
            expected="distinct consecutive waypoints",
        )
    if len(q) == 2:
        return line_fit(
            q, param=param, end=end, start_tangent=start_tangent, end_tangent=end_tangent
        )
    merged, cls = smooth_program(q)
    layout = build_layout(
        merged, cls, param=param, end=end, start_tangent=start_tangent, end_tangent=end_tangent
    )
    curve = interpolate_layout(layout)
    return Fit(curve=curve, waypoints=q, params=layout.u, parametrization=param, end=end)


def line_fit(
    q: np.ndarray,
    *,
    param: Parametrization,
    end: EndCondition,
    start_tangent=None,
    end_tangent=None,
) -> Fit:
    """The fit of two waypoints: the straight line between them, of degree 1."""
    check_tangent_options(end, start_tangent, end_tangent)
    if start_tangent is not None or end_tangent is not None:
        raise InputError(
            "end tangents given for two waypoints, whose fit is the straight line between them",
            expected="at least 3 waypoints for {start_tangent}/{end_tangent}",
            fields=("start_tangent", "end_tangent"),
        )
    curve = NurbsCurve(
        degree=1, knots=np.array([0.0, 0.0, 1.0, 1.0]), control_points=q, weights=np.ones(2)
    )
    u = waypoint_params(q, param)
    return Fit(curve=curve, waypoints=q, params=u, parametrization=param, end=end)
