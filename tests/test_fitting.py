"""Cubic interpolation against references built here: a dense collocation solve
and scipy's make_interp_spline, plus eq. (5) worked by hand and property tests."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.interpolate import BSpline, make_interp_spline

from nurbscli.curve import bessel_end_tangents, clamped_knots, fit_waypoints, waypoint_params
from nurbscli.errors import InputError
from nurbscli.modes import EndCondition, Parametrization

PARAMETRIZATIONS = [m.value for m in Parametrization]
END_CONDITIONS = [m.value for m in EndCondition]

HAND = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [3.0, 4.0, 12.0]])  # chords 5 and 12


def taught_points(seed: int, m: int = 9) -> np.ndarray:
    """A wandering path in mm-sized steps, in metres."""
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.02, 0.3, size=(m - 1, 1)) * rng.normal(size=(m - 1, 3))
    start = np.array([0.4, -0.1, 0.3])
    return np.vstack([start, start + np.cumsum(steps, axis=0)])


def dense_reference(q, u, knots, end, t0=None, t1=None) -> np.ndarray:
    """Control points from np.linalg.solve of the full collocation system."""
    n = len(q) + 2
    rows = [BSpline.design_matrix(u, knots, 3).toarray()]
    order = 2 if end == "natural" else 1
    eye = BSpline(knots, np.eye(n), 3)
    rows.append(eye(np.array([0.0, 1.0]), nu=order))
    rhs_end = np.zeros((2, 3)) if end == "natural" else np.vstack([t0, t1])
    return np.linalg.solve(np.vstack(rows), np.vstack([q, rhs_end]))


# -- eq. (5) and the parameters, by hand -----------------------------------------------
def test_knots_eq5_hand_worked():
    fit = fit_waypoints(HAND)
    np.testing.assert_allclose(fit.params, [0.0, 5 / 17, 1.0], rtol=1e-15)
    np.testing.assert_allclose(
        fit.curve.knots, [0, 0, 0, 0, 5 / 17, 1, 1, 1, 1], rtol=1e-15, atol=0
    )
    assert fit.curve.degree == 3 and len(fit.curve.control_points) == 5
    np.testing.assert_array_equal(
        clamped_knots(np.array([0.0, 0.25, 0.5, 1.0]), 3), [0, 0, 0, 0, 0.25, 0.5, 1, 1, 1, 1]
    )


def test_parametrizations_by_hand():
    np.testing.assert_allclose(waypoint_params(HAND, "chord"), [0, 5 / 17, 1], rtol=1e-15)
    s5, s12 = np.sqrt(5), np.sqrt(12)
    np.testing.assert_allclose(
        waypoint_params(HAND, "centripetal"), [0, s5 / (s5 + s12), 1], rtol=1e-15
    )
    np.testing.assert_array_equal(waypoint_params(HAND, "uniform"), [0, 0.5, 1])
    with pytest.raises(InputError, match="parametrization"):
        waypoint_params(HAND, "foley")


def test_hand_example_closed_form():
    # Natural ends on two spans: the solution satisfies every row of the system.
    fit = fit_waypoints(HAND)
    c = fit.curve
    np.testing.assert_allclose(c(fit.params), HAND, atol=1e-14 * 17)
    np.testing.assert_allclose(c.derivatives([0.0, 1.0], 2)[2], 0.0, atol=1e-12 * 17)
    # The first and last control points are the end waypoints (clamped knots).
    np.testing.assert_allclose(c.control_points[[0, -1]], HAND[[0, -1]], atol=1e-14 * 17)


# -- against independent references ---------------------------------------------------
@pytest.mark.parametrize("param", PARAMETRIZATIONS)
def test_natural_matches_dense_solve_and_make_interp_spline(param):
    q = taught_points(101)
    fit = fit_waypoints(q, param=param, end="natural")
    u, knots = fit.params, fit.curve.knots
    size = np.ptp(q, axis=0).max()
    np.testing.assert_allclose(fit.curve(u), q, rtol=0, atol=1e-12 * size)
    np.testing.assert_array_equal(
        knots, np.r_[0, 0, 0, 0, waypoint_params(q, param)[1:-1], 1, 1, 1, 1]
    )
    ref = dense_reference(q, u, knots, "natural")
    scipy_ref = make_interp_spline(
        u, q, k=3, t=knots, bc_type=([(2, np.zeros(3))], [(2, np.zeros(3))])
    )
    cps = fit.curve.control_points
    scale = np.abs(ref).max()
    np.testing.assert_allclose(cps, ref, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(cps, scipy_ref.c, rtol=0, atol=1e-12 * scale)
    np.testing.assert_array_equal(fit.curve.weights, 1.0)
    # The same curve everywhere, not only at the control points.
    uu = np.linspace(0, 1, 301)
    np.testing.assert_allclose(fit.curve(uu), scipy_ref(uu), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(
        fit.curve.derivatives(uu, 2)[2],
        scipy_ref(uu, nu=2),
        rtol=0,
        atol=1e-9 * np.abs(scipy_ref(uu, nu=2)).max(),
    )


@pytest.mark.parametrize("param", PARAMETRIZATIONS)
def test_tangent_ends_match_make_interp_spline(param):
    q = taught_points(202, m=7)
    d0, d1 = np.array([1.0, 2.0, -0.5]), np.array([0.0, -1.0, 1.0])
    fit = fit_waypoints(q, param=param, end="tangent", start_tangent=d0, end_tangent=d1)
    total = np.linalg.norm(np.diff(q, axis=0), axis=1).sum()
    t0, t1 = d0 / np.linalg.norm(d0) * total, d1 / np.linalg.norm(d1) * total
    u, knots = fit.params, fit.curve.knots
    ref = make_interp_spline(u, q, k=3, t=knots, bc_type=([(1, t0)], [(1, t1)]))
    dense = dense_reference(q, u, knots, "tangent", t0, t1)
    scale = np.abs(ref.c).max()
    np.testing.assert_allclose(fit.curve.control_points, ref.c, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(fit.curve.control_points, dense, rtol=0, atol=1e-12 * scale)
    ends = fit.curve.derivatives([0.0, 1.0], 1)[1]
    # the end derivative is evaluated from the last span's Taylor coefficients
    np.testing.assert_allclose(ends, [t0, t1], rtol=1e-12, atol=1e-12 * total)
    np.testing.assert_allclose(np.linalg.norm(ends, axis=1), total, rtol=1e-12)


def test_tangent_without_directions_uses_bessel_parabolas():
    q = taught_points(303, m=6)
    fit = fit_waypoints(q, end="tangent")
    u = fit.params
    total = np.linalg.norm(np.diff(q, axis=0), axis=1).sum()
    # The parabola through the first (last) three waypoints, by np.polyfit here.
    start = np.array(
        [np.polyval(np.polyder(np.polyfit(u[:3], q[:3, k], 2)), 0.0) for k in range(3)]
    )
    end = np.array(
        [np.polyval(np.polyder(np.polyfit(u[-3:], q[-3:, k], 2)), 1.0) for k in range(3)]
    )
    np.testing.assert_allclose(bessel_end_tangents(q, u)[0], start, rtol=1e-9)
    np.testing.assert_allclose(bessel_end_tangents(q, u)[1], end, rtol=1e-9)
    got = fit.curve.derivatives([0.0, 1.0], 1)[1]
    np.testing.assert_allclose(got[0], start / np.linalg.norm(start) * total, rtol=1e-12)
    np.testing.assert_allclose(got[1], end / np.linalg.norm(end) * total, rtol=1e-12)
    np.testing.assert_allclose(fit.curve(u), q, rtol=0, atol=1e-12 * np.ptp(q))


def test_reversed_waypoints_give_the_reversed_curve():
    q = taught_points(404)
    fwd = fit_waypoints(q)
    rev = fit_waypoints(q[::-1])
    uu = np.linspace(0, 1, 201)
    np.testing.assert_allclose(rev.curve(1 - uu), fwd.curve(uu), rtol=0, atol=1e-12 * np.ptp(q))


def test_fit_commutes_with_rigid_motion_and_scale():
    q = taught_points(505)
    rng = np.random.default_rng(505)
    rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    shift = rng.normal(size=3)
    moved = fit_waypoints(3.0 * q @ rot.T + shift)
    base = fit_waypoints(q)
    np.testing.assert_allclose(moved.params, base.params, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(
        moved.curve.control_points,
        3.0 * base.curve.control_points @ rot.T + shift,
        atol=1e-12 * 3 * np.ptp(q),
    )


def test_convergence_order_on_a_circle():
    # Chordal cubic interpolation is fourth-order accurate with exact end
    # directions (Floater 2006); natural ends (C'' = 0 on a curved path) cost
    # two orders. Doubling the points must cut the radial error by 2**4 resp. 2**2.
    def radial_error(n: int, end: str) -> float:
        th = np.linspace(0.0, 1.5 * np.pi, n)
        q = np.c_[np.cos(th), np.sin(th), np.zeros(n)]
        tangent = lambda a: [-np.sin(a), np.cos(a), 0.0]  # noqa: E731
        kw = (
            {"start_tangent": tangent(th[0]), "end_tangent": tangent(th[-1])}
            if end == "tangent"
            else {}
        )
        c = fit_waypoints(q, end=end, **kw).curve
        return float(np.abs(np.linalg.norm(c(np.linspace(0, 1, 2001)), axis=1) - 1.0).max())

    for end, order in [("tangent", 4), ("natural", 2)]:
        errors = [radial_error(n, end) for n in (9, 17, 33)]
        ratios = np.array(errors[:-1]) / np.array(errors[1:])
        np.testing.assert_allclose(np.log2(ratios), order, atol=0.15, err_msg=end)
    assert radial_error(33, "tangent") < 3e-6


# -- small cases and errors ---------------------------------------------------------------
def test_two_points_give_a_straight_line_of_degree_one():
    q = np.array([[0.1, 0.2, 0.3], [0.4, -0.2, 0.9]])
    fit = fit_waypoints(q)
    c = fit.curve
    assert c.degree == 1
    np.testing.assert_array_equal(c.knots, [0, 0, 1, 1])
    np.testing.assert_array_equal(c.control_points, q)
    np.testing.assert_array_equal(fit.params, [0, 1])
    uu = np.linspace(0, 1, 11)
    np.testing.assert_allclose(c(uu), q[0] + uu[:, None] * (q[1] - q[0]), atol=1e-15)
    np.testing.assert_array_equal(c.curvature(uu), 0.0)
    assert c.length == pytest.approx(np.linalg.norm(q[1] - q[0]), rel=1e-14)


def test_three_points_give_a_valid_cubic():
    q = np.array([[0.0, 0.0, 0.0], [0.1, 0.05, 0.0], [0.2, 0.0, 0.02]])
    for end in END_CONDITIONS:
        fit = fit_waypoints(q, end=end)
        c = fit.curve
        assert c.degree == 3 and len(c.control_points) == 5 and len(c.knots) == 9
        np.testing.assert_allclose(c(fit.params), q, atol=1e-15)
        assert np.all(np.isfinite(c.curvature(np.linspace(0, 1, 50))))


def test_tangent_speed_is_total_chord_along_direction():
    q = HAND
    fit = fit_waypoints(q, end="tangent", start_tangent=[0, 0, 2], end_tangent=[1, 1, 0])
    d = fit.curve.derivatives([0.0, 1.0], 1)[1]
    np.testing.assert_allclose(d[0], [0, 0, 17], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(d[1], np.array([1, 1, 0]) / np.sqrt(2) * 17, rtol=1e-13, atol=1e-13)


def test_tangent_directions_without_tangent_end_are_an_error():
    with pytest.raises(InputError, match="--end tangent"):
        fit_waypoints(HAND, start_tangent=[1, 0, 0])
    with pytest.raises(InputError, match="--end tangent"):
        fit_waypoints(HAND, end="natural", end_tangent=[1, 0, 0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"points": [[0, 0, 0]]}, "at least 2"),
        ({"points": [[0, 0], [1, 1]]}, "at least 2 points of 3"),
        (
            {"points": [[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]]},
            "waypoints #2 and #3",
        ),
        ({"points": HAND, "end": "clamped"}, "end condition"),
        ({"points": HAND, "param": "foley"}, "parametrization"),
        ({"points": HAND, "end": "tangent", "start_tangent": [0, 0, 0]}, "zero vector"),
        ({"points": HAND, "end": "tangent", "end_tangent": [1, 0]}, "3-vector"),
        ({"points": HAND, "end": "tangent", "end_tangent": [1, np.nan, 0]}, "3-vector"),
    ],
)
def test_bad_fits_are_input_errors(kwargs, match):
    points = kwargs.pop("points")
    with pytest.raises(InputError, match=match):
        fit_waypoints(points, **kwargs)


# -- properties on random waypoint sets -------------------------------------------------------
@st.composite
def waypoint_sets(draw):
    """Random paths: m points joined by steps of random direction and length."""
    m = draw(st.integers(min_value=2, max_value=12))
    size = draw(st.sampled_from([1e-3, 1.0, 500.0]))
    unit = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False, allow_infinity=False)
    dirs = draw(hnp.arrays(np.float64, (m - 1, 3), elements=unit, fill=st.nothing()))
    shape = draw(st.sampled_from(["spatial", "planar", "straight"]))
    if shape == "planar":
        dirs[:, 2] = 0.0
    elif shape == "straight":
        dirs[:] = dirs[0]
    norms = np.linalg.norm(dirs, axis=1)
    assume(norms.min() > 0.1)
    # Step lengths within a factor 100 of each other: very short chords next
    # to long ones make any interpolating spline wild.
    lengths = draw(hnp.arrays(np.float64, m - 1, elements=st.floats(0.01, 1.0), fill=st.nothing()))
    offset = draw(hnp.arrays(np.float64, 3, elements=unit, fill=st.nothing()))
    steps = dirs / norms[:, None] * lengths[:, None] * size
    return (offset * 2 * size) + np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    q=waypoint_sets(), param=st.sampled_from(PARAMETRIZATIONS), end=st.sampled_from(END_CONDITIONS)
)
def test_property_fit_interpolates_with_valid_knots(q, param, end):
    fit = fit_waypoints(q, param=param, end=end)
    c = fit.curve
    m = len(q)
    size = np.ptp(q, axis=0).max()
    # Control points far outside the waypoints (uniform parameters on uneven
    # chords) mean a worse-conditioned system: allow round-off in proportion.
    growth = max(1.0, np.abs(c.control_points).max() / np.abs(q).max())
    np.testing.assert_allclose(c(fit.params), q, rtol=0, atol=1e-12 * size * growth)
    k = c.knots
    p = c.degree
    assert p == (1 if m == 2 else 3)
    assert len(k) == len(c.control_points) + p + 1
    assert len(c.control_points) == (2 if m == 2 else m + 2)
    assert np.all(np.diff(k) >= 0)
    np.testing.assert_array_equal(k[: p + 1], 0.0)
    np.testing.assert_array_equal(k[-p - 1 :], 1.0)
    assert np.all(np.diff(fit.params) > 0) and fit.params[0] == 0.0 and fit.params[-1] == 1.0
    polygon = np.linalg.norm(np.diff(q, axis=0), axis=1).sum()
    if m > 2:
        np.testing.assert_array_equal(k[p + 1 : -p - 1], fit.params[1:-1])
        d = c.derivatives([0.0, 1.0], 2)
        if end == "natural":
            # C'' scales like the path length for a parameter on [0, 1].
            d2_scale = np.abs(c.derivatives(np.linspace(0, 1, 50), 2)[2]).max() + polygon
            assert np.abs(d[2]).max() <= 1e-9 * d2_scale
        else:
            np.testing.assert_allclose(np.linalg.norm(d[1], axis=1), polygon, rtol=1e-9)
    # A path through the waypoints in order is no shorter than their polygon.
    assert np.isfinite(c.length) and c.length >= polygon * (1 - 1e-12)


def test_two_points_refuse_end_tangents():
    line = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    assert fit_waypoints(line, end="tangent").curve.degree == 1
    with pytest.raises(InputError, match="two waypoints"):
        fit_waypoints(line, end="tangent", start_tangent=[0, 1, 0])
