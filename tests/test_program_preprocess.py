"""Merging, Douglas-Peucker and classification of taught programs (spec section 1)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from program_helpers import MM, VERTICAL, fit, kinds, seam

from nurbscli.curve import (
    BLEND,
    SMOOTH,
    STOP,
    FitOptions,
    Merged,
    Reversal,
    TaughtProgram,
    classify,
    douglas_peucker,
    fit_program,
    merge_near_duplicates,
    segment_distances,
    turn_angles,
)
from nurbscli.errors import WaypointError


# -- merging ---------------------------------------------------------------------------------
def test_weld_seam_double_taught_point_is_merged_and_the_seam_straight():
    q = seam()
    twice = q[5] + np.array([0.04, 0.0447213595, 0.0]) * MM  # 0.06 mm from point 6
    pts = np.insert(q, 6, twice, axis=0)  # taught points 6 and 7 are the same place
    stop, feed, dwell = [None] * len(pts), [None] * len(pts), [None] * len(pts)
    stop[6], feed[5], feed[6], dwell[6] = True, 0.2, 0.1, 0.5
    result = fit(pts, stop=stop, feed=feed, dwell=dwell)
    rec = result.report.merged
    assert len(rec) == 1 and (rec[0].waypoint, rec[0].into) == (7, 6)
    assert rec[0].distance == pytest.approx(0.06 * MM, rel=1e-6)
    assert isinstance(result.report.warnings[0], Merged)
    assert result.waypoint_numbers == (1, 2, 3, 4, 5, 6, 8, 9, 10, 11, 12)
    np.testing.assert_array_equal(result.waypoints, q)  # the earlier position is kept
    # the merged point stops (point 7 did), dwells 0.5 s, limits the feed to 0.1 m/s
    assert [(s.waypoint, s.dwell) for s in result.stops] == [(6, 0.5)]
    assert [(s.waypoint, s.reason) for s in result.report.stops] == [(6, "dwell")]
    assert [(f.waypoint, f.vmax) for f in result.feeds] == [(6, 0.1)]
    assert result.feeds[0].u0 == result.params[4] and result.feeds[0].u1 == result.params[5]
    c = result.curve(np.linspace(0, 1, 20001))
    assert np.abs(c[:, 1:] - q[0, 1:]).max() <= 1e-9  # straight: y, z constant
    assert np.all(np.diff(c[:, 0]) >= 0)


def test_weld_seam_merge_without_attributes_keeps_the_seam_straight():
    q = seam()
    pts = np.insert(q, 6, q[5] + np.array([0.06, 0, 0]) * MM, axis=0)
    result = fit(pts)
    assert [(r.waypoint, r.into) for r in result.report.merged] == [(7, 6)]
    assert result.stops == () and result.feeds == ()
    c = result.curve(np.linspace(0, 1, 20001))
    assert np.abs(c[:, 1:] - q[0, 1:]).max() <= 1e-12


def test_merge_uses_the_other_neighbouring_segments():
    # segments 10 mm, 0.05 mm, 4 mm: 0.05 < 0.01 * min(10, 4) = 0.04? no -> kept
    pts = np.array([[0, 0, 0], [10, 0, 0], [10.05, 0, 0], [14.05, 0, 0]]) * MM
    assert merge_near_duplicates(TaughtProgram(points=pts)).merged == ()
    pts[2, 0] = 10.03 * MM  # 0.03 < 0.01 * min(10, 4.02) mm
    rec = merge_near_duplicates(TaughtProgram(points=pts)).merged
    assert [(r.waypoint, r.into) for r in rec] == [(3, 2)]
    # the first segment has only one other neighbour
    pts = np.array([[0, 0, 0], [0.005, 0, 0], [1, 0, 0]])
    merged = merge_near_duplicates(TaughtProgram(points=pts)).merged
    assert [(r.waypoint, r.into) for r in merged] == [(2, 1)]


def test_merge_absolute_rule_chains_and_two_points():
    p = np.array([0.3, 0.2, 0.1])
    pts = np.array([p, p + 4e-10, p + 8e-10, p + [0.1, 0, 0]])
    mp = merge_near_duplicates(TaughtProgram(points=pts))
    assert [(r.waypoint, r.into) for r in mp.merged] == [(2, 1), (3, 2)]
    np.testing.assert_array_equal(mp.numbers, [1, 4])
    np.testing.assert_array_equal(mp.group, [0, 0, 0, 1])
    # two points: no neighbouring segments, only the 1e-9 m rule
    assert merge_near_duplicates(TaughtProgram(points=[p, p + 1e-6])).merged == ()
    with pytest.raises(WaypointError) as err:
        merge_near_duplicates(TaughtProgram(points=[p, p + 1e-10]))
    assert err.value.waypoint == 1
    # a doubled point of a three-point program leaves the degree-1 line
    line = fit(np.array([p, p + [0.1, 0, 0], p + [0.1, 0, 0]]))
    assert line.curve.degree == 1 and line.waypoint_numbers == (1, 2)


def test_identical_consecutive_points_merge():
    pts = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0, 0], [0.2, 0.1, 0]])
    result = fit(pts)
    assert result.report.merged == (Merged(waypoint=3, into=2, distance=0.0),)
    np.testing.assert_allclose(result.curve(result.params), pts[[0, 1, 3]], atol=1e-15)


# -- Douglas-Peucker -------------------------------------------------------------------------
def reference_dp(q, tol, lo, hi, out):
    """Textbook recursion on segment distances."""
    out.add(lo)
    out.add(hi)
    if hi - lo < 2:
        return
    d = segment_distances(
        q[lo + 1 : hi],
        np.repeat(q[lo : lo + 1], hi - lo - 1, 0),
        np.repeat(q[hi : hi + 1], hi - lo - 1, 0),
    )
    k = int(np.argmax(d))
    if d[k] > tol:
        reference_dp(q, tol, lo, lo + 1 + k, out)
        reference_dp(q, tol, lo + 1 + k, hi, out)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_douglas_peucker_matches_the_recursion(seed):
    rng = np.random.default_rng(seed)
    q = np.cumsum(rng.normal(scale=1e-3, size=(3000, 3)), axis=0)
    ref: set[int] = set()
    reference_dp(q, 2e-3, 0, len(q) - 1, ref)
    np.testing.assert_array_equal(douglas_peucker(q, 2e-3), sorted(ref))


def test_douglas_peucker_keeps_reversals_and_forced_points():
    q = VERTICAL
    np.testing.assert_array_equal(douglas_peucker(q, 1 * MM), [0, 2, 3])
    line = seam()
    keep = np.zeros(len(line), dtype=bool)
    keep[4] = True
    np.testing.assert_array_equal(douglas_peucker(line, 1e-6, keep), [0, 4, len(line) - 1])


def test_douglas_peucker_a_million_points_is_fast():
    rng = np.random.default_rng(11)
    t = np.linspace(0, 1, 1_000_000)
    q = np.stack([np.cos(6 * t), np.sin(4 * t), 0.2 * t], axis=1) + rng.normal(
        scale=1e-5, size=(len(t), 3)
    )
    start = time.process_time()  # CPU time: the test machine is shared
    v = douglas_peucker(q, 5e-5)
    elapsed = time.process_time() - start
    assert elapsed < 3.0, elapsed
    assert v[0] == 0 and v[-1] == len(q) - 1 and len(v) < len(q) // 10


# -- classification --------------------------------------------------------------------------
def test_vertical_down_and_up_line_reverses_at_point_3():
    result = fit(VERTICAL)
    assert kinds(VERTICAL) == [STOP, SMOOTH, STOP, STOP]
    assert result.report.warnings == (Reversal(waypoint=3, turn=math.pi),)
    assert [(s.waypoint, s.dwell) for s in result.stops] == [(3, 0.0)]
    assert [s.reason for s in result.report.stops] == ["reversal"]
    knots = result.curve.knots
    u_stop = result.stops[0].u
    assert np.count_nonzero(knots == u_stop) == 3  # exactly the multiplicity-3 knot
    np.testing.assert_array_equal(result.curve([u_stop])[0], VERTICAL[2])  # z = 160 mm exactly
    np.testing.assert_allclose(result.curve(result.params), VERTICAL, rtol=0, atol=1e-15)
    c = result.curve(np.linspace(0, 1, 5001))
    assert np.abs(c[:, :2] - VERTICAL[0, :2]).max() <= 1e-12  # both pieces on the vertical
    assert c[:, 2].min() >= 160 * MM - 1e-12  # and never below the reversal point


def test_stop_false_keeps_a_reversal_smooth_and_stop_true_is_silent():
    result = fit(VERTICAL, stop=[None, None, False, None])
    assert kinds(VERTICAL, stop=[None, None, False, None]) == [STOP, SMOOTH, SMOOTH, STOP]
    assert result.report.warnings == () and result.stops == ()
    result = fit(VERTICAL, stop=[None, None, True, None])
    assert [s.waypoint for s in result.stops] == [3] and result.report.warnings == ()
    assert [s.reason for s in result.report.stops] == ["stop"]


def corner(turn_deg):
    """Three points turning by ``turn_deg`` at the middle, 50 mm legs."""
    t = math.radians(turn_deg)
    return np.array([[0, 0, 0], [50, 0, 0], [50 + 50 * math.cos(t), 50 * math.sin(t), 0]]) * MM


@pytest.mark.parametrize(
    ("turn", "corners", "attrs", "kind", "tol"),
    [
        (45, "smooth", {}, SMOOTH, None),
        (45, "stop", {}, STOP, None),
        (20, "stop", {}, SMOOTH, None),
        (45, "stop", {"stop": [None, False, None]}, SMOOTH, None),
        (45, "blend", {}, BLEND, 1e-3),
        (20, "blend", {}, SMOOTH, None),
        (20, "blend", {"blend": [None, 2e-4, None]}, BLEND, 2e-4),
        (45, "stop", {"blend": [None, 2e-4, None]}, BLEND, 2e-4),
        (0.01, "smooth", {"blend": [None, 1e-4, None]}, BLEND, 1e-4),
        (0.0, "smooth", {"blend": [None, 1e-4, None]}, SMOOTH, None),
        (160, "blend", {}, STOP, None),
        (160, "blend", {"stop": [None, False, None]}, BLEND, 1e-3),
        (45, "blend", {"stop": [None, True, None]}, STOP, None),
        (45, "blend", {"dwell": [None, 0.5, None]}, STOP, None),
    ],
)
def test_classification_rules(turn, corners, attrs, kind, tol):
    mp = merge_near_duplicates(TaughtProgram(points=corner(turn), **attrs))
    options = FitOptions(corners=corners).checked()
    cls = classify(
        mp, corners=options.corners, blend=1e-3, corner_angle=math.radians(30), fit_tol=None
    )
    assert cls.kind.tolist() == [STOP, kind, STOP]
    if tol is None:
        assert np.isnan(cls.tolerance[1])
    else:
        assert cls.tolerance[1] == tol
    assert cls.turn[1] == pytest.approx(math.radians(turn), abs=1e-12)


def test_turn_angles_are_accurate_for_tiny_and_full_turns():
    np.testing.assert_allclose(turn_angles(corner(1e-4))[1], math.radians(1e-4), rtol=1e-9)
    assert turn_angles(VERTICAL)[2] == math.pi


@pytest.mark.parametrize(
    ("attrs", "attribute", "waypoint", "text"),
    [
        ({"blend": [None, -1e-3, None]}, "blend", 2, "blend is -0.001 m"),
        ({"blend": [None, 0.0, None]}, "blend", 2, "blend is 0 m"),
        ({"feed": [None, None, 0.0]}, "feed", 3, "feed is 0 m/s"),
        ({"feed": [None, None, -0.1]}, "feed", 3, "feed is -0.1 m/s"),
        ({"feed": [0.1, None, None]}, "feed", 1, "feed on the first waypoint"),
        ({"dwell": [-1.0, None, None]}, "dwell", 1, "dwell is -1 s"),
        ({"dwell": [None, 0.0, None]}, "dwell", 2, "dwell is 0 s"),
        ({"dwell": [None, np.inf, None]}, "dwell", 2, "dwell is inf s"),
        ({"stop": [None, 2, None]}, "stop", 2, "stop is 2.0"),
        ({"dwell": [None, 1.0, None], "stop": [None, False, None]}, "dwell", 2, "stop: false"),
        ({"blend": [None, 1e-3, None], "stop": [None, True, None]}, "blend", 2, "with a stop"),
        ({"blend": [None, 1e-3, None], "dwell": [None, 1.0, None]}, "blend", 2, "with a stop"),
    ],
)
def test_bad_attributes_name_the_waypoint(attrs, attribute, waypoint, text):
    with pytest.raises(WaypointError) as err:
        TaughtProgram(points=corner(45), **attrs)
    assert err.value.attribute == attribute and err.value.waypoint == waypoint
    assert str(err.value).startswith(f"waypoint {waypoint}: ") and text in str(err.value)


def test_bad_points_and_columns():
    bad = corner(45)
    bad[1, 2] = np.nan
    with pytest.raises(WaypointError) as err:
        TaughtProgram(points=bad)
    assert err.value.waypoint == 2 and isinstance(err.value, ValueError)
    with pytest.raises(WaypointError, match="3 waypoints"):
        TaughtProgram(points=corner(45), blend=[1e-3, None])
    with pytest.raises(WaypointError, match="norm"):
        TaughtProgram(points=corner(45), orientation=[[1, 0, 0, 0], [np.nan] * 4, [2, 0, 0, 0]])


def test_a_single_taught_orientation_is_kept_and_fitted():
    """One oriented waypoint: the fit takes the taught mode and fills the others from it."""
    quat = [[np.nan] * 4, [1.0, 0, 0, 0], [np.nan] * 4]
    program = TaughtProgram(points=corner(45), orientation=quat)
    assert program.oriented.tolist() == [1]
    fitted = fit_program(program)
    assert fitted.orientation.value == "taught"
    np.testing.assert_allclose(np.abs(fitted.orientations[:, 0]), 1.0, atol=1e-12)
