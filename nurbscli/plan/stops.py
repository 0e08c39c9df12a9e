"""Where the path must stop: the program's stops, sharp corners and turn-backs of the curve.

A curve file may hold geometry a servo cannot follow at speed: a knot where
the tangent jumps (a C0 corner), a cusp where C'(u) vanishes, or a
turn-back where the tangent turns by more than TURN_BACK within a grid step
(a reversal at a pick). The planner stops there: the feed reaches 0, a
setpoint lands on the point, and no curvature or chord bound ever divides by
a vanishing |C'|. The pieces between stops are planned one by one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.nurbs import NurbsCurve, row_norms

# A turn of more than this within one grid step is a turn-back (the spec's
# reversal angle for taught programs, 150 deg).
TURN_BACK = np.deg2rad(150.0)

# A knot where the tangent's direction jumps by more than this is a corner:
# a step of 1 mm across it would miss the corner by 1 mm * sin(angle/2) > 0.5 nm.
CORNER_ANGLE = 1e-6

# Tangent probes per knot span for the turn-back test, and bisection steps
# locating the reversal within a flagged stretch (2^-60 of it: round-off).
PROBES_PER_SPAN = 65
LOCATE_STEPS = 60


@dataclass(frozen=True, kw_only=True)
class Piece:
    """A stretch of the path between two stops (or ends).

    Attributes
    ----------
    u0, u1 : the curve parameters of its ends
    rest_start, rest_end : whether the feed is 0 at each end (a stop)
    dwell : float [s] the rest at its end before the next piece starts
    """

    u0: float
    u1: float
    rest_start: bool
    rest_end: bool
    dwell: float = 0.0


def corner_knots(curve: NurbsCurve) -> np.ndarray:
    """Interior knots where the tangent direction jumps (C0 corners), (K,) u."""
    inner = curve.breakpoints[1:-1]
    if inner.size == 0:
        return inner
    left = curve.derivatives(np.nextafter(inner, -np.inf), 1)[1]
    right = curve.derivatives(inner, 1)[1]
    cos = np.einsum("ij,ij->i", left, right) / np.maximum(
        row_norms(left) * row_norms(right), 1e-300
    )
    return inner[cos < np.cos(CORNER_ANGLE)]


def turn_backs(curve: NurbsCurve, window: float) -> np.ndarray:
    """Parameters where the curve turns by more than TURN_BACK within ``window`` [m], (K,).

    Tangents are probed densely in every knot span; a probe whose tangent
    and the tangent one window of arc further on make more than TURN_BACK
    flags the stretch between them. Each flagged stretch stops where the
    motion along its main direction reverses: the root of C'(u).d with d the
    difference of the stretch's end tangents (the cusp itself, where C'
    vanishes; at a tight turn, its apex).
    """
    bp = curve.breakpoints
    frac = np.linspace(0.0, 1.0, PROBES_PER_SPAN)[:-1]
    u = np.append((bp[:-1, None] + np.diff(bp)[:, None] * frac).ravel(), bp[-1])
    pts, d1 = curve.derivatives(u, 1)
    speed = row_norms(d1)
    tangent = d1 / np.maximum(speed, 1e-300)[:, None]
    s = np.concatenate([[0.0], np.cumsum(row_norms(np.diff(pts, axis=0)))])
    far = np.minimum(np.searchsorted(s, s + window, side="left"), len(s) - 1)
    cos = np.einsum("ij,ij->i", tangent, tangent[far])
    flagged = np.flatnonzero((cos < np.cos(TURN_BACK)) & (far > np.arange(len(s))))
    if flagged.size == 0:
        return np.zeros(0)
    # stretches of overlapping flags, each from its first probe to the last one's far end
    ends = far[flagged]
    new = np.concatenate([[True], flagged[1:] > np.maximum.accumulate(ends)[:-1]])
    first = flagged[new]
    last = np.maximum.reduceat(ends, np.flatnonzero(new))
    stops = _reversal(curve, u[first], u[last], tangent[first] - tangent[last])
    lo, hi = curve.domain
    span = hi - lo
    # a reversal at a knot (a taught stop, a C0 corner) is that knot, not a point
    # a rounding error beside it (which would leave a sliver of span)
    k = np.clip(np.searchsorted(bp, stops), 1, len(bp) - 1)
    nearest = np.where(bp[k] - stops < stops - bp[k - 1], bp[k], bp[k - 1])
    stops = np.where(np.abs(nearest - stops) <= 1e-9 * span, nearest, stops)
    return stops[(stops > lo + 1e-12 * span) & (stops < hi - 1e-12 * span)]


def _reversal(curve: NurbsCurve, a: np.ndarray, b: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The root of C'(u).d on each [a, b] by bisection, (K,): C'.d > 0 at a, < 0 at b."""
    lo, hi = a.copy(), b.copy()
    for _ in range(LOCATE_STEPS):
        mid = 0.5 * (lo + hi)
        ahead = np.einsum("ij,ij->i", curve.derivatives(mid, 1)[1], d) > 0
        lo = np.where(ahead, mid, lo)
        hi = np.where(ahead, hi, mid)
    return 0.5 * (lo + hi)


def path_pieces(curve: NurbsCurve, stops, detected: np.ndarray) -> tuple[list[Piece], float]:
    """The pieces between the program's stops and the detected ones.

    Parameters
    ----------
    curve : NurbsCurve
    stops : the program's Stops (u, dwell), the path's ends possibly among them
    detected : (K,) parameters of corners and turn-backs

    Returns
    -------
    pieces : in path order (rest_start/rest_end mark the stops, not the path's ends)
    start_dwell : float [s] the rest at the path's start
    """
    lo, hi = curve.domain
    span = hi - lo
    near = 1e-12 * span
    dwell: dict[float, float] = {}
    for stop in stops:
        dwell[float(stop.u)] = max(dwell.get(float(stop.u), 0.0), float(stop.dwell))
    cuts: list[float] = []
    for u in sorted({u for u in dwell if lo < u < hi} | {float(u) for u in detected}):
        if lo + near < u < hi - near and not (cuts and u - cuts[-1] <= near):
            cuts.append(u)
    ends = [lo, *cuts, hi]

    def dwell_at(u: float) -> float:
        return max((d for v, d in dwell.items() if abs(v - u) <= near), default=0.0)

    pieces = [
        Piece(
            u0=ends[i],
            u1=ends[i + 1],
            rest_start=i > 0,
            rest_end=i + 1 < len(ends) - 1,
            dwell=dwell_at(ends[i + 1]),
        )
        for i in range(len(ends) - 1)
    ]
    return pieces, dwell_at(lo)
