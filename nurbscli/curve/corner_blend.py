"""Blended corners: the curvature-continuous transition of a corner (spec section 1 ``blend``).

A blended corner P with tolerance delta (the LinuxCNC ``G64 P`` sense: the
distance from P to the path) is replaced by a planar clamped cubic B-spline
of six control points on uniform knots [0,0,0,0,1/3,2/3,1,1,1,1]:

    A  = P - a d1,   A1 = P - a r1 d1,   A2 = P - a r2 d1,
    B2 = P + a r2 d2, B1 = P + a r1 d2,  B  = P + a d2,

d1, d2 the unit directions of the incoming and outgoing segments, a the
zone length. A, A1, A2 lie on the incoming segment, so C'(0) is along d1 and
C''(0) is parallel to it: zero curvature at A (likewise at B), which makes the
blend G2 with straight or zero-curvature neighbours; inside it is C2 (simple
knots). By symmetry the point nearest P is C(1/2), at distance

    |C(1/2) - P| = a (w1 r1 + w2 r2) |d2 - d1| = 2 a (w1 r1 + w2 r2) sin(theta/2),

w1 = N_1(1/2), w2 = N_2(1/2), theta the turn; so a = delta / that factor
gives the closest approach delta exactly (to round-off).

The spacings r1(theta), r2(theta) minimize the largest curvature at a given
delta (kappa_max * delta is scale-free), and among the minimizers (a flat
valley in r1) the one with the least peak curvature rate |dkappa/ds|; they
are tabulated by ``docs/blend_table.py`` and interpolated linearly in theta.
docs/fit_design.md compares this design with the 5-point [A, A', P, B', B] blend and
with other knot placements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from nurbscli.curve.bspline_basis import cubic_basis

BLEND_MAX_TURN = math.pi - 1e-3
"""A blend needs the corner's plane: above this turn [rad] (179.94 deg) the two
segments are too close to anti-parallel for a blend of bounded curvature."""

BLEND_SEGMENT_SHARE = 0.5
"""Spec sections 1 and 9: a blend's zone takes at most half a neighbouring
segment, so the blends of two consecutive corners never overlap."""

JOIN_GAP = 1e-9
"""Two blends whose zones leave less than this fraction of their common
segment between them share the joining point (no zero-length piece)."""

BLEND_KNOTS = (0.0, 0.0, 0.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0, 1.0, 1.0, 1.0)
"""The blend's knot vector on [0, 1]: uniform, so the curvature rises over a
third of the blend (knots nearer the ends lower kappa_max by 2-7 % at the
price of a faster-rising curvature, i.e. more jerk at a given feed)."""

BLEND_TABLE = (
    # (turn [deg], r1, r2), docs/blend_table.py: least kappa_max*delta, then
    # least max |dkappa/ds|*delta^2 within 1e-4 of it; smooth in the turn, so
    # linear interpolation stays within 1e-4 of the optimum between rows
    (0.50, 0.777778, 0.333335),
    (5.00, 0.777800, 0.333479),
    (10.00, 0.777866, 0.333916),
    (15.00, 0.777978, 0.334649),
    (20.00, 0.778127, 0.335678),
    (25.00, 0.778324, 0.337014),
    (30.00, 0.778538, 0.338652),
    (35.00, 0.778803, 0.340616),
    (40.00, 0.779096, 0.342911),
    (45.00, 0.779413, 0.345548),
    (50.00, 0.779804, 0.348567),
    (55.00, 0.780151, 0.351935),
    (60.00, 0.780514, 0.355702),
    (65.00, 0.780942, 0.359919),
    (70.00, 0.781409, 0.364602),
    (75.00, 0.781892, 0.369778),
    (80.00, 0.782382, 0.375479),
    (85.00, 0.782895, 0.381762),
    (90.00, 0.783634, 0.388776),
    (95.00, 0.784264, 0.396426),
    (100.00, 0.785195, 0.404978),
    (105.00, 0.786171, 0.414394),
    (110.00, 0.787193, 0.424780),
    (115.00, 0.788753, 0.436501),
    (120.00, 0.790957, 0.449781),
    (125.00, 0.793263, 0.464491),
    (130.00, 0.796171, 0.481128),
    (135.00, 0.800463, 0.500445),
    (140.00, 0.805409, 0.522317),
    (145.00, 0.812189, 0.547992),
    (150.00, 0.821219, 0.578340),
    (155.00, 0.833056, 0.614562),
    (160.00, 0.848643, 0.658422),
    (165.00, 0.869811, 0.712981),
    (170.00, 0.898895, 0.782457),
    (175.00, 0.939853, 0.873876),
    (179.00, 0.985908, 0.971079),
)


@cache
def _table() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.array(BLEND_TABLE)
    return np.radians(t[:, 0]), t[:, 1], t[:, 2]


@cache
def _middle_weights() -> tuple[float, float]:
    """(w1, w2) = (N_1, N_2) at t = 1/2 on :data:`BLEND_KNOTS` (N_3 = w2, N_4 = w1)."""
    first, values = cubic_basis(np.array(BLEND_KNOTS), np.array([0.5]))
    assert first[0] == 1
    return float(values[0, 0]), float(values[0, 1])


def blend_shape(turn) -> tuple[np.ndarray, np.ndarray]:
    """Control-point spacings (r1, r2) for turn angles ``turn`` [rad], each (J,)."""
    th, r1, r2 = _table()
    turn = np.asarray(turn, dtype=float)
    return np.interp(turn, th, r1), np.interp(turn, th, r2)


def closest_factor(turn) -> np.ndarray:
    """|C(1/2) - P| / a for turn angles ``turn`` [rad], (J,): delta = factor x zone."""
    r1, r2 = blend_shape(turn)
    w1, w2 = _middle_weights()
    return 2.0 * np.sin(0.5 * np.asarray(turn, dtype=float)) * (w1 * r1 + w2 * r2)


@dataclass(frozen=True, kw_only=True, eq=False)
class CornerBlends:
    """The blends of J corners.

    Attributes
    ----------
    turn : (J,) array [rad]
    zone : (J,) array [m]
        a = |A - P| = |B - P|.
    requested, used : (J,) arrays [m]
        Tolerances asked for and used (the closest approach to P).
    reduced : (J,) bool array
        Where the half-segment rule reduced the tolerance.
    control_points : (J, 6, 3) array [m]
        [A, A1, A2, B2, B1, B] of each blend, on :data:`BLEND_KNOTS`.
    """

    turn: np.ndarray
    zone: np.ndarray
    requested: np.ndarray
    used: np.ndarray
    reduced: np.ndarray
    control_points: np.ndarray


def design_blends(corner, d_in, d_out, requested, room) -> CornerBlends:
    """Blends of corners with tolerances ``requested``, reduced to fit ``room``.

    Parameters
    ----------
    corner : (J, 3) array [m]
        Corner points P.
    d_in, d_out : (J, 3) arrays
        Unit directions of the incoming and outgoing segments.
    requested : (J,) array [m]
        Tolerances delta > 0.
    room : (J,) array [m]
        The longest zone allowed: half the shorter neighbouring segment
        (spec section 9's warning when the tolerance must shrink to fit).

    Returns
    -------
    CornerBlends
    """
    turn = np.arctan2(
        np.linalg.norm(np.cross(d_in, d_out), axis=1), np.einsum("ij,ij->i", d_in, d_out)
    )
    factor = closest_factor(turn)
    zone_wanted = requested / factor
    reduced = zone_wanted > room
    zone = np.where(reduced, room, zone_wanted)
    used = np.where(reduced, zone * factor, requested)
    r1, r2 = blend_shape(turn)
    offsets = np.stack([-np.ones_like(r1), -r1, -r2, r2, r1, np.ones_like(r1)], axis=1)  # (J, 6)
    legs = np.where((offsets < 0)[:, :, None], d_in[:, None, :], d_out[:, None, :])
    cps = corner[:, None, :] + (zone[:, None] * offsets)[:, :, None] * legs
    return CornerBlends(
        turn=turn, zone=zone, requested=requested, used=used, reduced=reduced, control_points=cps
    )
