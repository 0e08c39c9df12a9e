"""Pieces between stops: one cubic, multiplicity-3 knots, every waypoint exact; the
banded solver against dense references; a fit linear in the point count."""

from __future__ import annotations

import numpy as np
import pytest
from program_helpers import RECTANGLE, fit, taught_points
from scipy.interpolate import BSpline, make_interp_spline

from nurbscli.curve import basis_values, cubic_basis, derivative_rows, fit_waypoints


def test_rectangle_with_corner_stops_passes_every_corner_with_straight_sides():
    result = fit(RECTANGLE, corners="stop")
    knots = result.curve.knots
    stops = result.stops
    assert [s.waypoint for s in stops] == [2, 3, 4]
    assert [s.reason for s in result.report.stops] == ["corner"] * 3
    # chord parameters: sides 100, 200, 100, 200 mm of 600
    np.testing.assert_allclose([s.u for s in stops], [1 / 6, 1 / 2, 2 / 3], rtol=1e-15)
    for s in stops:
        assert np.count_nonzero(knots == s.u) == 3
    np.testing.assert_array_equal(result.curve([s.u for s in stops]), RECTANGLE[1:4])  # exact
    np.testing.assert_allclose(result.curve(result.params), RECTANGLE, rtol=0, atol=1e-15)
    # every side exactly straight, at uniform speed (a two-point piece is a line)
    ends = [0.0, *(s.u for s in stops), 1.0]
    for k in range(4):
        u = np.linspace(ends[k], ends[k + 1], 1001)
        frac = (u - u[0]) / (u[-1] - u[0])
        line = RECTANGLE[k] + frac[:, None] * (RECTANGLE[k + 1] - RECTANGLE[k])
        assert np.abs(result.curve(u) - line).max() <= 1e-12  # 1e-9 m asked, with margin
    assert result.report.polyline_deviation <= 1e-15
    assert result.report.waypoint_deviation == 0.0 and result.report.strays == ()


@pytest.mark.parametrize("param", ["chord", "centripetal", "uniform"])
def test_each_piece_is_its_own_natural_fit(param):
    q = taught_points(41, 14)
    stop = [None] * len(q)
    stop[5] = stop[9] = True
    result = fit(q, stop=stop, param=param)
    steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
    steps = {"chord": steps, "centripetal": np.sqrt(steps), "uniform": np.ones_like(steps)}[param]
    u = np.concatenate([[0.0], np.cumsum(steps)]) / steps.sum()
    np.testing.assert_allclose(result.params, u, rtol=0, atol=1e-15)
    scale = np.ptp(q, axis=0).max()
    np.testing.assert_allclose(result.curve(result.params), q, rtol=0, atol=1e-12 * scale)
    for lo, hi in ((0, 5), (5, 9), (9, 13)):
        ref = make_interp_spline(
            u[lo : hi + 1], q[lo : hi + 1], k=3, bc_type=([(2, np.zeros(3))], [(2, np.zeros(3))])
        )
        uu = np.linspace(u[lo], u[hi], 301)
        np.testing.assert_allclose(result.curve(uu), ref(uu), rtol=0, atol=1e-12 * scale)
    for s in result.stops:
        assert np.count_nonzero(result.curve.knots == s.u) == 3
        assert s.u in (result.params[5], result.params[9])


def test_tangent_program_ends_apply_to_the_first_and_last_pieces_only():
    q = taught_points(43, 10)
    stop = [None] * len(q)
    stop[4] = True
    t0, t1 = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    result = fit(q, stop=stop, end="tangent", start_tangent=t0, end_tangent=t1)
    c = result.curve
    d_start = c.derivatives([0.0], 2)[1][0]
    d_end = c.derivatives([1.0], 2, side="left")[1][0]
    np.testing.assert_allclose(d_start / np.linalg.norm(d_start), t0, atol=1e-12)
    np.testing.assert_allclose(d_end / np.linalg.norm(d_end), t1, atol=1e-12)
    u_stop = result.params[4]
    c2_left = c.derivatives([u_stop], 2, side="left")[2][0]
    c2_right = c.derivatives([u_stop], 2, side="right")[2][0]
    scale = np.abs(c.derivatives(np.linspace(0, 1, 101), 2)[2]).max()
    assert np.abs(c2_left).max() <= 1e-9 * scale and np.abs(c2_right).max() <= 1e-9 * scale
    total = np.linalg.norm(np.diff(q, axis=0), axis=1).sum()
    assert np.linalg.norm(d_start) == pytest.approx(total, rel=1e-12)  # |C'| = chord length


def test_two_point_pieces_are_lines_at_uniform_speed():
    q = np.array([[0.0, 0, 0], [0.1, 0, 0], [0.1, 0.05, 0], [0.13, 0.09, 0.0]])
    result = fit(q, stop=[None, True, True, None])
    cps = result.curve.control_points
    assert len(cps) == 10
    for k in range(3):
        seg = cps[3 * k : 3 * k + 4]
        np.testing.assert_allclose(
            seg, q[k] + np.outer([0, 1 / 3, 2 / 3, 1], q[k + 1] - q[k]), atol=1e-17
        )


def test_a_program_of_one_piece_is_bitwise_the_plain_fit():
    t = np.linspace(0, 4, 30) ** 1.2
    q = np.stack([0.4 + 0.2 * np.cos(t), 0.2 * np.sin(t), 0.3 + 0.01 * t], axis=1)
    for end in ("natural", "tangent"):
        plain = fit_waypoints(q, end=end)
        program = fit(q, end=end)
        np.testing.assert_array_equal(program.curve.knots, plain.curve.knots)
        np.testing.assert_array_equal(program.curve.control_points, plain.curve.control_points)
        assert program.stops == () and program.report.warnings == ()


def test_two_taught_points_stay_a_line_of_degree_one():
    q = np.array([[0.1, 0.2, 0.3], [0.4, -0.2, 0.9]])
    result = fit(q, feed=[None, 0.05], dwell=[0.5, None])
    assert result.curve.degree == 1
    assert [(s.u, s.dwell) for s in result.stops] == [(0.0, 0.5)]
    assert [(f.u0, f.u1, f.vmax, f.waypoint) for f in result.feeds] == [(0.0, 1.0, 0.05, 2)]


# -- the basis and the banded solve ------------------------------------------------------
def test_basis_is_bitwise_scipys_design_matrix_and_derivatives():
    rng = np.random.default_rng(5)
    knots = np.r_[0, 0, 0, 0, np.sort(rng.random(30)), 1, 1, 1, 1]
    u = np.r_[0.0, rng.random(500), knots[4:-4], 1.0]
    first, vals = cubic_basis(knots, u)
    dense = BSpline.design_matrix(u, knots, 3).toarray()
    mine = np.zeros_like(dense)
    rows = np.repeat(np.arange(len(u)), 4)
    mine[rows, (first[:, None] + np.arange(4)).ravel()] = vals.ravel()
    np.testing.assert_array_equal(mine, dense)
    n = len(knots) - 4
    eye = BSpline(knots, np.eye(n), 3, extrapolate=False)
    for nu in (1, 2):
        got = basis_values(knots, u, first + 3, nu)
        ref = eye(u, nu=nu)
        mine = np.zeros_like(ref)
        mine[rows, (first[:, None] + np.arange(4)).ravel()] = got.ravel()
        np.testing.assert_array_equal(mine, ref)


def test_derivative_rows_on_both_sides_of_a_joint():
    rng = np.random.default_rng(6)
    # a knot vector with an interior joint (multiplicity 3) at 0.4
    knots = np.r_[0, 0, 0, 0, 0.1, 0.25, 0.4, 0.4, 0.4, 0.55, 0.8, 1, 1, 1, 1]
    n = len(knots) - 4
    d1, d2 = derivative_rows(knots, np.array([0, 5]), at_start=True)
    for k, j in enumerate([0, 5]):
        at = knots[j + 3]
        for nu, rows in ((1, d1), (2, d2)):
            ref = BSpline(knots, np.eye(n), 3)(at, nu=nu)  # right-sided at a knot
            np.testing.assert_allclose(rows[k], ref[j : j + 3], rtol=1e-12)
    e1, e2 = derivative_rows(knots, np.array([5, n - 1]), at_start=False)
    cps = rng.normal(size=(n, 3))
    for k, j in enumerate([5, n - 1]):
        at = knots[j + 1]
        left = BSpline(knots[: j + 5], cps[: j + 1], 3)  # the piece ending at `at`
        for nu, rows in ((1, e1), (2, e2)):
            np.testing.assert_allclose(rows[k] @ cps[j - 2 : j + 1], left(at, nu=nu), rtol=1e-11)


def test_linear_cost_memory_no_dense_matrix():
    # 2e5 points: a dense n x n would be 320 GB; here it is a few MB
    import tracemalloc

    t = np.linspace(0, 60 * np.pi, 200_000)
    q = np.stack([0.3 * np.cos(t), 0.3 * np.sin(t), 1e-3 * t], axis=1)
    tracemalloc.start()
    result = fit_waypoints(q)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 200e6
    np.testing.assert_allclose(result.curve(result.params), q, rtol=0, atol=1e-12)
