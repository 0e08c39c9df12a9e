"""Blended corners: G2 transitions whose closest approach to the corner is the tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from program_helpers import MM, RECTANGLE, fit, kinds, rectangle_distance
from scipy.interpolate import BSpline
from scipy.optimize import minimize, minimize_scalar

from nurbscli.curve import (
    BLEND,
    BLEND_KNOTS,
    BLEND_TABLE,
    BlendReduced,
    blend_shape,
    closest_factor,
    design_blends,
    segment_distances,
)


def closest_approach(curve, blend, corner):
    """min over the blend of |C(u) - P|, by dense sampling and a bounded polish."""
    u = np.linspace(blend.u_start, blend.u_end, 20001)
    d = np.linalg.norm(curve(u) - corner, axis=1)
    k = int(np.argmin(d))
    lo, hi = u[max(k - 1, 0)], u[min(k + 1, len(u) - 1)]
    res = minimize_scalar(
        lambda x: np.linalg.norm(curve([x])[0] - corner),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-15},
    )
    return min(res.fun, d.min()), res.x


def check_joint(curve, at, kappa_max):
    """G2 at a joining knot: same point, unit tangent and curvature on both sides."""
    left = curve.derivatives([at], 2, side="left")
    right = curve.derivatives([at], 2, side="right")
    np.testing.assert_allclose(left[0], right[0], rtol=0, atol=1e-15)
    t_l = left[1][0] / np.linalg.norm(left[1][0])
    t_r = right[1][0] / np.linalg.norm(right[1][0])
    assert np.linalg.norm(t_l - t_r) <= 1e-9
    k_l = curve.curvature([at], side="left")[0]
    k_r = curve.curvature([at], side="right")[0]
    assert abs(k_l - k_r) <= 1e-6 * kappa_max


def blend_kappa_max(curve, blend):
    u = np.linspace(blend.u_start, blend.u_end, 4001)
    return curve.curvature(u).max()


def side_deviation(points, pts, i):
    """Distance of ``points`` from the nearer of the two taught segments at corner i."""
    n = len(points)
    d_in = segment_distances(
        points, np.repeat(pts[i - 1 : i], n, 0), np.repeat(pts[i : i + 1], n, 0)
    )
    d_out = segment_distances(
        points, np.repeat(pts[i : i + 1], n, 0), np.repeat(pts[i + 1 : i + 2], n, 0)
    )
    return np.minimum(d_in, d_out)


# -- the rectangle -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rectangle_fit():
    return fit(RECTANGLE, corners="blend", blend=1 * MM)


def test_rectangle_blends_are_within_1mm_of_the_edges_and_hit_it(rectangle_fit):
    result = rectangle_fit
    c = result.curve
    assert kinds(RECTANGLE, corners="blend")[1:4] == [BLEND] * 3  # the 4th corner is an end
    assert rectangle_distance(c(np.linspace(0, 1, 200001))).max() <= 1 * MM * (1 + 1e-12)
    for b in result.report.blends:
        corner = RECTANGLE[b.waypoint - 1]
        assert b.used == b.requested == 1 * MM
        d, at = closest_approach(c, b, corner)
        assert d == pytest.approx(1 * MM, rel=1e-9)
        assert at == pytest.approx(b.u, abs=1e-9)
        assert np.linalg.norm(c([b.u])[0] - corner) == pytest.approx(1 * MM, rel=1e-12)
        pts = c(np.linspace(b.u_start, b.u_end, 5001))
        assert side_deviation(pts, RECTANGLE, b.waypoint - 1).max() <= 1 * MM
    assert result.report.polyline_deviation == pytest.approx(
        1 * MM * math.cos(math.pi / 4), rel=1e-9
    )
    assert result.report.warnings == () and result.stops == ()


def test_rectangle_sides_are_straight(rectangle_fit):
    result = rectangle_fit
    b = result.report.blends
    spans = [
        (0.0, b[0].u_start, 0),
        (b[0].u_end, b[1].u_start, 1),
        (b[1].u_end, b[2].u_start, 2),
        (b[2].u_end, 1.0, 3),
    ]
    for u0, u1, side in spans:
        pts = result.curve(np.linspace(u0, u1, 2001))
        a, e = RECTANGLE[side], RECTANGLE[side + 1] - RECTANGLE[side]
        e = e / np.linalg.norm(e)
        off = (pts - a) - np.outer((pts - a) @ e, e)
        assert np.linalg.norm(off, axis=1).max() <= 1e-12  # exactly straight


def test_rectangle_is_g2_at_every_transition(rectangle_fit):
    result = rectangle_fit
    for b in result.report.blends:
        kmax = blend_kappa_max(result.curve, b)
        assert kmax * b.used == pytest.approx(0.4588815677, rel=1e-6)  # the 90 deg design figure
        for at in (b.u_start, b.u_end):
            assert np.count_nonzero(result.curve.knots == at) == 3
            check_joint(result.curve, at, kmax)
        # C2 inside the blend: second derivatives agree across its two simple knots
        w = b.u_end - b.u_start
        for at in (b.u_start + w * BLEND_KNOTS[4], b.u_start + w * BLEND_KNOTS[5]):
            d2l = result.curve.derivatives([at], 2, side="left")[2]
            d2r = result.curve.derivatives([at], 2, side="right")[2]
            np.testing.assert_allclose(d2l, d2r, rtol=1e-9, atol=1e-9 * np.abs(d2l).max())


def test_collinear_points_between_corners_make_an_exact_line():
    pts = (
        np.array([[0, 0, 0], [100, 0, 0], [100, 35, 0], [100, 120, 0], [100, 200, 0], [0, 200, 0]])
        * MM
    )
    result = fit(pts, corners="blend", blend=2 * MM)
    b1, b4 = result.report.blends
    assert (b1.waypoint, b4.waypoint) == (2, 5)
    np.testing.assert_allclose(
        result.curve(result.params[[0, 2, 3, 5]]), pts[[0, 2, 3, 5]], rtol=0, atol=1e-16
    )
    line = result.curve(np.linspace(b1.u_end, b4.u_start, 5001))
    assert np.abs(line[:, 0] - 0.1).max() <= 1e-12 and np.abs(line[:, 2]).max() <= 1e-15
    for b in (b1, b4):
        for at in (b.u_start, b.u_end):
            check_joint(result.curve, at, blend_kappa_max(result.curve, b))


# -- reduction and shared joins -----------------------------------------------------------------
def test_blend_reduced_to_fit_half_a_short_segment():
    pts = np.array([[0, 0, 0], [50, 0, 0], [50, 2, 0], [80, 2, 0]]) * MM  # a 2 mm segment
    result = fit(pts, blend=[None, 1 * MM, None, None], stop=[None, None, True, None])
    (b,) = result.report.blends
    assert b.zone == pytest.approx(1 * MM, rel=1e-15)  # half of the 2 mm segment
    assert b.used == pytest.approx(1 * MM * closest_factor(math.pi / 2), rel=1e-12)
    assert b.used < 0.3 * MM
    assert result.report.warnings == (BlendReduced(waypoint=2, requested=1 * MM, used=b.used),)
    d, _ = closest_approach(result.curve, b, pts[1])
    assert d == pytest.approx(b.used, rel=1e-9)


def test_two_blends_meeting_on_a_short_segment_share_their_joint():
    pts = np.array([[0, 0, 0], [30, 0, 0], [30, 1, 0], [60, 1, 0]]) * MM
    result = fit(pts, corners="blend", blend=1 * MM)
    b1, b2 = result.report.blends
    assert b1.u_end == b2.u_start  # no piece between them
    assert np.count_nonzero(result.curve.knots == b1.u_end) == 3
    np.testing.assert_allclose(result.curve([b1.u_end])[0], [30 * MM, 0.5 * MM, 0], atol=1e-15)
    for b, corner in ((b1, pts[1]), (b2, pts[2])):
        assert closest_approach(result.curve, b, corner)[0] == pytest.approx(b.used, rel=1e-9)
        for at in (b.u_start, b.u_end):
            check_joint(result.curve, at, blend_kappa_max(result.curve, b))
    warnings = result.report.warnings
    assert len(warnings) == 2 and all(isinstance(w, BlendReduced) for w in warnings)


def test_a_full_reversal_cannot_be_blended():
    from nurbscli.errors import WaypointError

    pts = np.array([[0, 0, 0], [50, 0, 0], [0, 1e-3, 0]]) * MM  # turns back by ~180 deg
    with pytest.raises(WaypointError) as err:
        fit(pts, stop=[None, False, None], blend=[None, 1 * MM, None])
    assert err.value.waypoint == 2 and "too sharp to blend" in str(err.value)
    assert str(err.value).startswith("waypoint 2: ")


def test_blend_record_fields():
    pts = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0]]) * MM
    result = fit(pts, corners="blend", blend=0.5 * MM)
    (b,) = result.report.blends
    assert b.waypoint == 2 and b.turn == pytest.approx(math.pi / 2)
    assert b.u_start < b.u < b.u_end and result.params[1] == b.u
    assert b.zone == pytest.approx(b.used * 3.42048069, rel=1e-8)


# -- the design ----------------------------------------------------------------------------------
def design_curve(turn, r1, r2, knots=BLEND_KNOTS):
    d1 = np.array([1.0, 0.0, 0.0])
    d2 = np.array([math.cos(turn), math.sin(turn), 0.0])
    offs = [-1, -r1, -r2, r2, r1, 1] if len(knots) == 10 else [-1, -r1, 0, r1, 1]
    cps = np.array([o * (d2 if o > 0 else d1) for o in offs])
    return BSpline(np.array(knots), cps, 3)


def kappa_delta(spl, n=6001):
    t = np.linspace(0, 1, n)
    c, d1, d2 = spl(t), spl(t, 1), spl(t, 2)
    kappa = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    dist = np.linalg.norm(c, axis=1)
    return kappa.max() * dist.min(), t[np.argmin(dist)], dist


@pytest.mark.parametrize("deg", [0.5, 3, 17.3, 30, 45, 60, 90, 91.7, 120, 135, 150, 165, 179])
def test_design_nearest_point_is_the_middle_and_beats_the_five_point_blend(deg):
    turn = math.radians(deg)
    r1, r2 = blend_shape(turn)
    kd, t_min, dist = kappa_delta(design_curve(turn, r1, r2))
    assert t_min == pytest.approx(0.5, abs=1e-3)
    assert dist.min() == pytest.approx(closest_factor(turn), rel=1e-12)  # the closed form
    half = (math.pi - turn) / 2
    arc = (1 - math.sin(half)) / math.sin(half)  # G1 circular arc: a lower bound
    five = kappa_delta(design_curve(turn, 0.6, 0, (0, 0, 0, 0, 0.5, 1, 1, 1, 1)))[0]
    assert arc < kd < 1.25 * arc
    assert kd < five


@pytest.mark.parametrize("deg", [67.5, 142.5])
def test_interpolated_table_is_near_the_optimum(deg):
    turn = math.radians(deg)
    mine = kappa_delta(design_curve(turn, *blend_shape(turn)), 3001)[0]
    best = minimize(
        lambda x: kappa_delta(design_curve(turn, *x), 3001)[0] if 0 < x[1] < x[0] < 1 else 1e9,
        np.array(blend_shape(turn)) * [0.95, 1.05],
        method="Nelder-Mead",
        options={"xatol": 1e-6, "fatol": 1e-12},
    ).fun
    assert mine <= best * (1 + 1e-3)


def test_design_blends_reduces_and_scales():
    d_in = np.array([[1.0, 0, 0]] * 2)
    d_out = np.array([[0, 1.0, 0]] * 2)
    got = design_blends(
        np.zeros((2, 3)), d_in, d_out, np.array([1e-3, 1e-3]), np.array([1.0, 1e-3])
    )
    f = closest_factor(math.pi / 2)
    np.testing.assert_allclose(got.zone, [1e-3 / f, 1e-3])
    np.testing.assert_array_equal(got.reduced, [False, True])
    np.testing.assert_allclose(got.used, [1e-3, 1e-3 * f])
    assert len(BLEND_TABLE) > 30


# -- random polylines ------------------------------------------------------------------------
def random_polyline(rng, n_pts):
    """Points with random segment lengths [m] and turns [rad] in random planes."""
    pts = [np.zeros(3)]
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    for _ in range(n_pts - 1):
        pts.append(pts[-1] + d * rng.uniform(5, 200) * MM)
        axis = np.cross(d, rng.normal(size=3))
        axis /= np.linalg.norm(axis)
        turn = rng.uniform(math.radians(5), math.radians(150))
        d = d * math.cos(turn) + np.cross(axis, d) * math.sin(turn)
    return np.array(pts)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), n_pts=st.integers(3, 9))
def test_random_polylines_blend_within_tolerance_g2_and_exact_elsewhere(seed, n_pts):
    rng = np.random.default_rng(seed)
    pts = random_polyline(rng, n_pts)
    inner = [
        float(rng.uniform(0.05, 5)) * MM if rng.random() < 0.7 else None for _ in range(n_pts - 2)
    ]
    blend = [None, *inner, None]
    result = fit(pts, blend=blend)
    c = result.curve
    is_corner = np.array(kinds(pts, blend=blend)) == BLEND
    scale = np.ptp(pts, axis=0).max()
    np.testing.assert_allclose(
        c(result.params[~is_corner]), pts[~is_corner], rtol=0, atol=1e-12 * scale
    )
    reduced = {w.waypoint for w in result.report.warnings if isinstance(w, BlendReduced)}
    for b in result.report.blends:
        i = b.waypoint - 1
        assert b.requested == blend[i] and b.used <= b.requested
        assert (b.waypoint in reduced) == (b.used < b.requested)
        d, _ = closest_approach(c, b, pts[i])
        assert d == pytest.approx(b.used, rel=1e-9)
        dev = side_deviation(c(np.linspace(b.u_start, b.u_end, 3001)), pts, i)
        assert dev.max() <= b.used * (1 + 1e-9)
        kmax = blend_kappa_max(c, b)
        for at in (b.u_start, b.u_end):
            check_joint(c, at, kmax)
