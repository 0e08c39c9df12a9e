"""Waypoint parameters (paper eq. 6 and its variants) and the end directions of a fit."""

from __future__ import annotations

import numpy as np

from nurbscli.errors import InputError
from nurbscli.modes import EndCondition, Parametrization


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


def unit_direction(vec, field: str) -> np.ndarray:
    """A direction given as X,Y,Z (any length but zero) as a unit 3-vector."""
    v = np.asarray(vec, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{{{field}}} {vec!r} is not a 3-vector", expected="X,Y,Z", fields=field)
    norm = np.linalg.norm(v)
    if not norm > 0:
        raise InputError(
            f"{{{field}}} is the zero vector", expected="a non-zero direction", fields=field
        )
    return v / norm


def check_tangent_options(end: EndCondition, start_tangent, end_tangent) -> None:
    """Directions belong to tangent ends: an InputError naming the fields otherwise."""
    if end is not EndCondition.TANGENT and (start_tangent is not None or end_tangent is not None):
        raise InputError(
            "{start_tangent}/{end_tangent} given without {end} tangent",
            expected="{end} tangent",
            fields=("start_tangent", "end_tangent", "end"),
        )
