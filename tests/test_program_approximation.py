"""The approximating fit (``--fit-tol``): NURBS Book sec. 9.4.1 on a banded solve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from program_helpers import MM, fit, kinds, noisy_curve
from scipy.interpolate import BSpline

from nurbscli.curve import (
    BLEND,
    G2_END,
    NATURAL_END,
    SMOOTH,
    TANGENT_END,
    FitOptions,
    TaughtProgram,
    approximate_layout,
    approximation_knots,
    build_layout,
    classify,
    fit_program,
    fixed_control_points,
    interpolate_layout,
    least_squares_piece,
    merge_near_duplicates,
    search_piece,
    waypoint_params,
)
from nurbscli.modes import Corners, EndCondition, Parametrization


def test_knots_by_averaging_eqs_9_68_9_69_by_hand():
    u = np.array([0.0, 0.1, 0.3, 0.6, 0.8, 1.0])  # m = 5
    np.testing.assert_array_equal(approximation_knots(u, 5), [0, 0, 0, 0, 0.3, 1, 1, 1, 1])
    np.testing.assert_array_equal(approximation_knots(u, 6), [0, 0, 0, 0, 0.1, 0.6, 1, 1, 1, 1])
    u7 = np.array([0.0, 0.1, 0.3, 0.6, 0.8, 0.9, 1.0])  # m = 6: d = 3.5, alpha = 1/2
    np.testing.assert_allclose(
        approximation_knots(u7, 5), [0, 0, 0, 0, 0.45, 1, 1, 1, 1], rtol=1e-15
    )


@pytest.mark.parametrize(
    ("start", "end"),
    [(NATURAL_END, NATURAL_END), (G2_END, NATURAL_END), (TANGENT_END, G2_END), (G2_END, G2_END)],
)
@pytest.mark.parametrize("n_ctrl", [8, 40])
def test_least_squares_equals_a_dense_solve(start, end, n_ctrl):
    q = noisy_curve(3, 500, sigma=1e-3, clip=1.0)
    u = waypoint_params(q)
    sv, ev = np.array([0.5, -1.0, 2.0]), np.array([1.0, 0.3, -0.2])
    piece = least_squares_piece(q, u, n_ctrl, start, end, sv, ev)
    knots = approximation_knots(u, n_ctrl)
    np.testing.assert_array_equal(piece.knots, knots)
    fixed, n_s, n_e = fixed_control_points(q, knots, n_ctrl, start, end, sv, ev)
    dense = BSpline.design_matrix(u, knots, 3).toarray()
    free = slice(n_s, n_ctrl - n_e)
    rhs = q[1:-1] - dense[1:-1] @ fixed
    ref = np.linalg.lstsq(dense[1:-1, free], rhs, rcond=None)[0]
    np.testing.assert_allclose(
        piece.control_points[free], ref, rtol=0, atol=1e-9 * np.abs(ref).max()
    )
    np.testing.assert_array_equal(piece.control_points[:n_s], fixed[:n_s])
    np.testing.assert_array_equal(piece.control_points[n_ctrl - n_e :], fixed[n_ctrl - n_e :])
    # the fixed control points realize the end conditions
    spl = BSpline(knots, piece.control_points, 3)
    np.testing.assert_allclose(spl(u[[0, -1]]), q[[0, -1]], atol=1e-15)
    if start in (TANGENT_END, G2_END):
        np.testing.assert_allclose(spl(u[0], 1), sv, rtol=1e-12)
    if start == G2_END:
        assert np.abs(spl(u[0], 2)).max() <= 1e-9 * np.abs(spl(u, 2)).max()
    if end == G2_END:
        np.testing.assert_allclose(spl(u[-1], 1), ev, rtol=1e-12)
        assert np.abs(spl(u[-1], 2)).max() <= 1e-9 * np.abs(spl(u, 2)).max()


def test_search_finds_a_passing_count_whose_predecessor_fails():
    q = noisy_curve(4, 3000)
    u = waypoint_params(q)
    piece, trials = search_piece(q, u, 5e-5)
    n = len(piece.control_points)
    assert piece.deviation <= 5e-5
    below = least_squares_piece(q, u, n - 1)
    assert below is None or below.deviation > 5e-5
    assert trials <= 2 * math.ceil(math.log2(n)) + 2


def test_2e4_noisy_points_within_tolerance_few_control_points_no_spurious_stops():
    q = noisy_curve(5, 20_000)
    tol = 0.05 * MM
    for corners in ("smooth", "stop", "blend"):
        result = fit(q, fit_tol=tol, corners=corners)
        off = np.linalg.norm(result.curve(result.params) - q, axis=1)
        assert off.max() <= tol
        assert result.report.waypoint_deviation == pytest.approx(off.max(), rel=1e-12)
        assert result.report.n_control_points < len(q) / 10
        assert kinds(q, fit_tol=tol, corners=corners)[1:-1] == [SMOOTH] * (len(q) - 2)
        assert result.stops == () and len(result.report.blends) == 0
        assert result.report.warnings == ()
        assert result.report.polyline_deviation < 2 * tol  # noise + tolerance
    # the raw polyline, without Douglas-Peucker, would be full of false reversals
    raw = classify(
        merge_near_duplicates(TaughtProgram(points=q)),
        corners=Corners.BLEND,
        blend=1e-3,
        corner_angle=math.radians(30),
        fit_tol=None,
    )
    assert np.count_nonzero(raw.kind[1:-1] != SMOOTH) > 100


def test_approximation_with_stops_interpolates_every_piece_end():
    q = noisy_curve(6, 4000)
    stop = [None] * len(q)
    for k in (1000, 2500):
        stop[k] = True
    result = fit(q, stop=stop, fit_tol=0.05 * MM)
    np.testing.assert_array_equal(result.curve(result.params[[1000, 2500]]), q[[1000, 2500]])
    ends = result.curve(result.params[[0, -1]])  # the last through the last piece's polynomial
    np.testing.assert_allclose(ends, q[[0, -1]], rtol=0, atol=1e-15)
    assert [s.waypoint for s in result.stops] == [1001, 2501]
    for s in result.stops:
        assert np.count_nonzero(result.curve.knots == s.u) == 3
    assert result.report.waypoint_deviation <= 0.05 * MM


def test_noisy_rectangle_blends_approximated():
    rng = np.random.default_rng(7)
    corners = np.array([[0, 0, 0], [100, 0, 0], [100, 200, 0], [0, 200, 0], [0, 0, 0]]) * MM
    sides = [
        np.linspace(
            corners[k],
            corners[k + 1],
            int(np.linalg.norm(corners[k + 1] - corners[k]) / MM),
            endpoint=False,
        )
        for k in range(4)
    ]
    q = np.vstack(sides + [corners[-1:]])
    q[1:-1] += rng.normal(scale=5e-6, size=(len(q) - 2, 3))
    result = fit(q, fit_tol=0.05 * MM, corners="blend", blend=1 * MM)
    k = np.array(kinds(q, fit_tol=0.05 * MM, corners="blend"))
    assert np.flatnonzero(k == BLEND).tolist() == [100, 300, 400]
    assert result.report.waypoint_deviation <= 0.05 * MM
    assert result.report.n_control_points < 60
    c = result.curve
    for b in result.report.blends:
        corner = q[b.waypoint - 1]
        u = np.linspace(b.u_start, b.u_end, 20001)
        assert np.linalg.norm(c(u) - corner, axis=1).min() == pytest.approx(b.used, rel=1e-6)
        kmax = c.curvature(u).max()
        for at in (b.u_start, b.u_end):
            left, right = c.derivatives([at], 2, "left"), c.derivatives([at], 2, "right")
            np.testing.assert_allclose(left[0], right[0], atol=1e-15)
            tl, tr = (x[1][0] / np.linalg.norm(x[1][0]) for x in (left, right))
            assert np.linalg.norm(tl - tr) <= 1e-9
            assert abs(c.curvature([at], "left")[0] - c.curvature([at], "right")[0]) <= 1e-6 * kmax


def test_tiny_tolerance_meets_every_point_and_falls_back_where_it_must():
    # smooth points between two blended corners: a FIT piece with G2 ends fixes
    # three control points at each end, so least squares cannot pass every
    # point; that piece is interpolated instead
    pts = (
        np.array([[0, 0, 0], [60, 0, 0], [80, 30, 5], [95, 70, 0], [100, 120, 0], [40, 150, 0]])
        * MM
    )
    program = TaughtProgram(points=pts, blend=[None, 1 * MM, None, None, 1 * MM, None])
    mp = merge_near_duplicates(program)
    cls = classify(mp, corners=Corners.SMOOTH, blend=1e-3, corner_angle=0.5, fit_tol=1e-12)
    layout = build_layout(mp, cls, param=Parametrization.CHORD, end=EndCondition.NATURAL)
    curve, trials, interpolated = approximate_layout(layout, 1e-12)
    assert interpolated.tolist() == [False, False, True, False, False]  # line, blend, FIT, ...
    ref = interpolate_layout(layout)
    np.testing.assert_allclose(curve.control_points, ref.control_points, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(curve.knots, ref.knots)
    assert trials == 0  # four points: fewer than the six control points two G2 ends fix
    result = fit_program(program, FitOptions(fit_tol=1e-12))
    assert result.report.waypoint_deviation <= 1e-12


def test_approximation_of_1e5_points_is_linear_cost():
    import time
    import tracemalloc

    q = noisy_curve(9, 100_000, scale=5.0)  # ~14 m of path, 0.14 mm between points
    program = TaughtProgram(points=q)
    options = FitOptions(fit_tol=0.05 * MM, corners="blend")
    start = time.process_time()  # CPU time: the test machine is shared
    result = fit_program(program, options)
    elapsed = time.process_time() - start
    tracemalloc.start()
    fit_program(program, options)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert elapsed < 2.0, elapsed
    assert peak < 250e6, peak
    assert result.report.waypoint_deviation <= 0.05 * MM
    assert result.report.n_control_points < len(q) / 20
