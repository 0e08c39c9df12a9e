"""The look-ahead interpolator against closed forms (circle, straight-line
trapezoid / S-curve / triangle, the friction-circle optimum on a circle) and
property tests of every per-sample guarantee on random fitted curves."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from interp_helpers import (
    AMAX,
    JMAX,
    SLACK,
    TOL,
    VMAX,
    T,
    check_fluctuation,
    check_lookahead_contract,
    circle_curve,
    fine_arc_lengths,
    line_fit,
    random_waypoints,
    servo_fd,
    true_chord_errors,
)

from nurbscli.curve import fit_waypoints
from nurbscli.errors import InputError
from nurbscli.job import SchedulerOptions, check_scheduler_options, interpolate
from nurbscli.modes import Scheduler
from nurbscli.plan import DEFAULT_PLANNER, Limits, interpolate_lookahead, time_optimal_bound

LIMIT_SETS = {
    "vmax": dict(period=T, tol=TOL, vmax=VMAX),
    "vmax+amax": dict(period=T, tol=TOL, vmax=VMAX, amax=AMAX),
    "vmax+amax+jmax": dict(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX),
}


def within_one_period_or_percent(t_end: float, optimum: float, period: float) -> bool:
    return t_end - optimum <= max(0.01 * optimum, period)


# -- the circle: chord error in closed form ------------------------------------------------


def test_circle_constant_feed_chord_error_closed_form():
    """vmax binds, tol generous: every step is V*T, error R*(1 - cos(V*T/(2R)))."""
    n_steps = 314
    R = n_steps * VMAX * T / (2 * np.pi)  # an integer number of servo steps around
    curve = circle_curve(R, center=(0.3, -0.1, 0.2))
    lim = Limits(period=T, tol=1e-4, vmax=VMAX)
    plan = interpolate_lookahead(curve, lim)
    sp = plan.setpoints
    assert sp.count == n_steps + 1
    assert plan.time_scale == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(np.diff(sp.s), VMAX * T, rtol=1e-9)
    np.testing.assert_allclose(sp.feed, VMAX, rtol=1e-9)
    np.testing.assert_allclose(sp.accel_normal, VMAX**2 / R, rtol=1e-9)
    expected = R * (1 - np.cos(VMAX * T / (2 * R)))
    assert sp.chord_error[0] == 0.0
    np.testing.assert_allclose(sp.chord_error[1:], expected, rtol=1e-3)
    np.testing.assert_allclose(true_chord_errors(curve, sp.u)[1:], expected, rtol=1e-3)
    # every point is on the circle
    np.testing.assert_allclose(np.linalg.norm(sp.xyz - [0.3, -0.1, 0.2], axis=1), R, rtol=1e-12)
    check_lookahead_contract(sp, curve, lim, fluctuation=True)


def test_circle_chord_limit_binds_between_09_and_1_tol():
    R = 0.05  # (V*T)^2/(8*tol) = 62.5 mm > R: the chord limit binds everywhere
    curve = circle_curve(R)
    lim = Limits(period=T, tol=TOL, vmax=VMAX)
    sp = interpolate_lookahead(curve, lim).setpoints
    err = sp.chord_error
    assert 0.9 * TOL <= err.max() <= TOL
    assert true_chord_errors(curve, sp.u).max() <= TOL * (1 + 1e-6)
    # the feed is the circle's chord speed, 4*R*asin(sqrt(tol/(2R)))/T, to within the margins
    v_chord = 4 * R * np.arcsin(np.sqrt(TOL / (2 * R))) / T
    assert sp.feed.max() <= v_chord and np.median(sp.feed) >= 0.99 * v_chord
    # the bulk of the segments sit at the tolerance, not far below it
    assert np.median(err[1:]) >= 0.9 * TOL
    check_lookahead_contract(sp, curve, lim, fluctuation=False)


def test_circle_feed_fluctuation_at_double_knots():
    R = 0.02
    curve = circle_curve(R)
    lim = Limits(period=T, tol=1e-3 * R, vmax=VMAX, amax=5.0)
    sp = interpolate_lookahead(curve, lim).setpoints
    theta = np.unwrap(np.arctan2(sp.xyz[:, 1], sp.xyz[:, 0]))
    exact = R * np.diff(theta)  # the true arc of every servo step
    np.testing.assert_allclose(fine_arc_lengths(curve, sp.u), exact, rtol=0, atol=1e-13)
    ds = np.diff(sp.s)
    assert np.all(np.abs(exact - ds) <= 1e-6 * np.maximum(ds, VMAX * T))


# -- straight lines: trapezoid, S-curve, triangle --------------------------------------------


def test_line_vmax_only_runs_at_vmax():
    L = 0.2
    fit = line_fit(L)
    lim = Limits(period=T, tol=TOL, vmax=VMAX)
    sp = interpolate_lookahead(fit.curve, lim).setpoints
    assert fit.curve.degree == 1
    assert 0.0 <= sp.t[-1] - L / VMAX <= T
    np.testing.assert_allclose(sp.feed[:-1], sp.feed[0], rtol=1e-12)
    np.testing.assert_allclose(np.diff(sp.s), sp.feed[0] * T, rtol=1e-9)
    check_lookahead_contract(sp, fit.curve, lim, fit.waypoints[-1])


def test_line_vmax_only_last_row_feed_has_no_jump():
    lim = Limits(period=T, tol=TOL, vmax=VMAX)
    sp = interpolate_lookahead(line_fit(0.1013).curve, lim).setpoints
    assert sp.feed[-1] == pytest.approx(sp.feed[-2], rel=1e-12)


def test_line_trapezoid_time():
    L = 0.2  # > vmax^2/amax = 50 mm: vmax is reached
    fit = line_fit(L)
    lim = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX)
    plan = interpolate_lookahead(fit.curve, lim)
    sp = plan.setpoints
    expected = L / VMAX + VMAX / AMAX
    assert 0.0 <= sp.t[-1] - expected <= T + 1e-12
    assert 0.99 * VMAX <= sp.feed.max() <= VMAX * (1 + 1e-12)
    assert np.abs(sp.accel).max() == pytest.approx(AMAX, rel=0.01)
    np.testing.assert_array_equal(sp.accel_normal, np.zeros(sp.count))
    check_lookahead_contract(sp, fit.curve, lim, fit.waypoints[-1])
    # the bound's circumscribed polygon relaxes a pure tangential amax by 1/cos(pi/32)
    bound = time_optimal_bound(fit.curve, lim)
    assert bound == pytest.approx(L / VMAX + VMAX * math.cos(math.pi / 32) / AMAX, rel=1e-5)
    assert bound <= expected


def test_the_bound_in_windows_stays_a_lower_bound_within_a_fraction_of_a_percent():
    """A long piece is bounded window by window (free speeds where windows
    meet): a relaxation of the whole-piece bound, so never above it, and
    looser only near the joints."""
    rng = np.random.default_rng(61)
    pts = np.cumsum(rng.uniform(-0.04, 0.04, (40, 3)), axis=0)
    curve = fit_waypoints(pts).curve
    lim = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX)
    whole = time_optimal_bound(curve, lim)
    windows = replace(DEFAULT_PLANNER, bound_window_nodes=500)
    windowed = time_optimal_bound(curve, lim, settings=windows)
    assert windowed <= whole * (1 + 1e-9)
    assert windowed >= 0.995 * whole
    plan = interpolate_lookahead(curve, lim)
    assert windowed <= plan.setpoints.t[-1]


def test_line_s_curve_time():
    L = 0.2  # > vmax*(vmax/amax + amax/jmax) = 62.5 mm: amax and vmax are both reached
    fit = line_fit(L)
    lim = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX)
    plan = interpolate_lookahead(fit.curve, lim)
    sp = plan.setpoints
    expected = L / VMAX + VMAX / AMAX + AMAX / JMAX
    assert 0.0 <= sp.t[-1] - expected <= T + 1e-12
    assert plan.profile.tj == pytest.approx(AMAX / JMAX, rel=1e-12)
    assert np.abs(sp.jerk).max() <= JMAX * (1 + 1e-9)
    assert np.abs(sp.jerk).max() >= 0.95 * JMAX
    assert np.abs(sp.accel).max() >= 0.95 * AMAX
    check_lookahead_contract(sp, fit.curve, lim, fit.waypoints[-1])


def test_line_triangle_time_when_vmax_is_not_reached():
    L = 0.02  # < vmax^2/amax = 50 mm
    fit = line_fit(L)
    lim = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX)
    sp = interpolate_lookahead(fit.curve, lim).setpoints
    expected = 2 * math.sqrt(L / AMAX)
    assert 0.0 <= sp.t[-1] - expected <= T + 1e-12
    v_peak = math.sqrt(AMAX * L)
    assert sp.feed.max() <= v_peak * (1 + 1e-9) and sp.feed.max() >= 0.97 * v_peak
    check_lookahead_contract(sp, fit.curve, lim, fit.waypoints[-1])


def double_s_minimum_time(L, vmax, amax, jmax, n=1201):
    """Rest-to-rest minimum time on a line under vmax, amax and jmax, by brute force:
    a double-S profile with peaks a <= amax, v <= vmax (v >= a^2/j, so that
    a is reached, and L >= v*(v/a + a/j), so that v is) takes L/v + v/a + a/j."""
    a = np.linspace(1e-3, 1.0, n)[:, None] * amax
    v = np.linspace(1e-3, 1.0, n)[None, :] * vmax
    ok = (v >= a * a / jmax) & (L >= v * (v / a + a / jmax))
    return float(np.where(ok, L / v + v / a + a / jmax, np.inf).min())


@pytest.mark.parametrize("L", [0.0005, 0.001, 0.005, 0.02, 0.05])
@pytest.mark.parametrize(
    ("vmax", "amax", "jmax"), [(0.5, 5.0, 200.0), (0.5, 5.0, 20.0), (0.1, 10.0, 1000.0)]
)
def test_short_line_with_jerk_is_the_double_s_optimum(L, vmax, amax, jmax):
    """Too short for vmax or amax under the jerk limit: lower peaks are faster."""
    fit = line_fit(L)
    lim = Limits(period=T, tol=TOL, vmax=vmax, amax=amax, jmax=jmax)
    sp = interpolate_lookahead(fit.curve, lim).setpoints
    expected = double_s_minimum_time(L, vmax, amax, jmax)
    # the brute force is within ~1e-3 of the optimum; the period lock adds up to T
    assert expected * (1 - 2e-3) <= sp.t[-1] <= expected * (1 + 1e-3) + T
    assert np.abs(sp.jerk).max() <= jmax * (1 + 1e-9)
    check_lookahead_contract(sp, fit.curve, lim, fit.waypoints[-1])


def test_line_triangle_with_jerk():
    """Short line, jerk limited: time between the accel-only triangle and triangle + 2*amax/jmax."""
    L = 0.02
    fit = line_fit(L)
    lim = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX)
    sp = interpolate_lookahead(fit.curve, lim).setpoints
    tri = 2 * math.sqrt(L / AMAX)
    assert tri <= sp.t[-1] <= tri + 2 * AMAX / JMAX + T
    check_lookahead_contract(sp, fit.curve, lim, fit.waypoints[-1])


# -- optimality with amax (no jmax) -------------------------------------------------------------


def circle_friction_optimum(R: float, amax: float) -> float:
    """Exact minimum time around a circle from rest to rest under |a| <= amax (vmax not binding).

    Leaving rest on the friction circle, b = s'^2 = amax*R*sin(2s/R) until the
    centripetal limit amax*R is reached at s = pi*R/4, which takes
    (1/2)*sqrt(R/amax)*Gamma(1/4)^2/(2*sqrt(2*pi)); then cruise at sqrt(amax*R).
    """
    ramp = 0.5 * math.sqrt(R / amax) * math.gamma(0.25) ** 2 / (2 * math.sqrt(2 * math.pi))
    cruise = (2 * math.pi * R - 2 * math.pi * R / 4) / math.sqrt(amax * R)
    return 2 * ramp + cruise


@pytest.mark.parametrize("R,amax", [(0.02, 5.0), (0.01, 2.0), (0.05, 2.0)])
def test_circle_time_near_the_friction_circle_optimum(R, amax):
    assert math.sqrt(amax * R) < VMAX
    curve = circle_curve(R)
    lim = Limits(period=T, tol=1e-3 * R, vmax=VMAX, amax=amax)  # chord limit far above sqrt(amax*R)
    sp = interpolate_lookahead(curve, lim).setpoints
    exact = circle_friction_optimum(R, amax)
    assert sp.t[-1] >= exact
    assert within_one_period_or_percent(sp.t[-1], exact, T), (sp.t[-1], exact)
    check_lookahead_contract(sp, curve, lim, fluctuation=False)


@pytest.mark.parametrize("R,amax", [(0.02, 5.0), (0.01, 2.0)])
def test_time_optimal_bound_is_below_the_exact_optimum_on_a_circle(R, amax):
    lim = Limits(period=T, tol=1e-3 * R, vmax=VMAX, amax=amax)
    assert time_optimal_bound(circle_curve(R), lim) <= circle_friction_optimum(R, amax)


# Two fitted curves that once missed the contract's max(1 %, one period).
SHARP_BEND = np.array(  # a near-reversal: rho_min ~ 0.3 mm
    [
        [0.0, 0.0, 0.0],
        [-0.01574300662563382, 0.00891469833138669, -0.06229088205310144],
        [0.076019880286948, 0.10235133863114217, -0.19930666517927378],
        [0.06787797210897853, 0.13244507280130327, -0.21946676106450963],
        [0.09932962397775322, 0.04201505320211685, -0.163896274816999],
        [0.1607173499389108, 0.06260561417207763, -0.0749742557810635],
    ]
)
GENTLE = np.array(  # turns <= 90 degrees, rho_min ~ 12 mm
    [
        [0.0, 0.0, 0.0],
        [-0.0399805209272554, 0.14000487145524418, 0.02108613320394221],
        [-0.12531051767943777, 0.2671905360368142, 0.0384195559728478],
        [-0.2180777611734416, 0.223363733209484, 0.08589737866195124],
        [-0.2244955242691144, 0.2797212037107938, 0.13311599472920274],
        [-0.329532468257473, 0.2618214060722369, 0.14106518041419858],
        [-0.366488885721782, 0.30370900266830736, 0.1364815041502468],
        [-0.39369502434124604, 0.30109672131325926, 0.11975982015863768],
    ]
)


def test_time_within_one_percent_of_optimum_sharp_bend():
    """Regression: the rho_min window dilated through the min filter's index-space widening
    next to the bend's dense grid cluster (+8 % before the exact filter)."""
    curve = fit_waypoints(SHARP_BEND).curve
    lim = Limits(**LIMIT_SETS["vmax+amax"])
    sp = interpolate_lookahead(curve, lim).setpoints
    check_lookahead_contract(sp, curve, lim, SHARP_BEND[-1])
    bound = time_optimal_bound(curve, lim)
    assert within_one_period_or_percent(sp.t[-1], bound, T), (sp.t[-1], bound)


def test_time_within_one_percent_of_optimum_gentle_curve():
    """Regression: re-plan caps once flattened the ramps around barely-over segments
    (1.718 s vs bound 1.698 s, +1.2 %)."""
    curve = fit_waypoints(GENTLE).curve
    lim = Limits(**LIMIT_SETS["vmax+amax"])
    sp = interpolate_lookahead(curve, lim).setpoints
    check_lookahead_contract(sp, curve, lim, GENTLE[-1])
    bound = time_optimal_bound(curve, lim)
    assert within_one_period_or_percent(sp.t[-1], bound, T), (sp.t[-1], bound)


# -- property tests on random fitted curves ---------------------------------------------------------


@pytest.mark.parametrize("name", list(LIMIT_SETS))
# derandomized: the same examples every run, so a rare failure
# can't make the suite flaky; change the strategy or max_examples to explore further
@settings(
    max_examples=15,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(5, 8), gentle=st.booleans())
def test_lookahead_contract_on_random_curves(name, seed, m, gentle):
    points = random_waypoints(seed, m, max_turn_deg=120.0 if gentle else None)
    fit = fit_waypoints(points)
    curve = fit.curve
    lim = Limits(**LIMIT_SETS[name])
    plan = interpolate_lookahead(curve, lim)
    sp = plan.setpoints
    check_lookahead_contract(sp, curve, lim, points[-1], fluctuation=True)
    check_fluctuation(sp, curve, lim, bound_rel=1e-6)
    np.testing.assert_array_equal(sp.t, np.arange(sp.count) * T)
    np.testing.assert_array_equal(sp.xyz[-1], curve(np.array([1.0]))[0])
    # duration locked: the stretched profile ends exactly on the last period
    assert plan.time_scale >= 1.0
    assert plan.profile.duration * plan.time_scale == pytest.approx(sp.t[-1], rel=1e-12)
    assert (plan.time_scale - 1.0) * plan.profile.duration <= T * (1 + 1e-9)
    # where the chord limit binds, the error reaches at least 0.9 tol
    chord_at = np.interp(sp.s, plan.grid.s, np.minimum(plan.chord_speed, 1e300))
    if np.any(sp.feed >= 0.99 * chord_at):
        assert sp.chord_error.max() >= 0.9 * TOL
    # a relaxation can't be slower than the plan
    if lim.jmax is None:
        bound = time_optimal_bound(curve, lim)
        assert sp.t[-1] >= bound * (1 - 1e-3)
        if lim.amax is not None:
            # gross check only: the contract's 1 % is pinned by the deterministic tests
            assert sp.t[-1] <= 1.05 * bound + T


def test_fluctuation_next_to_a_near_cusp():
    points = random_waypoints(3151823, 7)
    curve = fit_waypoints(points).curve
    lim = Limits(**LIMIT_SETS["vmax+amax"])
    sp = interpolate_lookahead(curve, lim).setpoints
    check_fluctuation(sp, curve, lim)


REPLAN_LOOP = np.array(  # 7 taught points, turns < 120 deg (from random_waypoints(2042, 7))
    [
        [0.0, 0.0, 0.0],
        [-0.05539989489105844, -0.10510486157607031, 0.09614390602179113],
        [-0.1180229344573016, -0.12200038950364286, 0.1718984930343708],
        [-0.2288360250861612, -0.26279639137907007, 0.1443848436671603],
        [-0.2595764632082655, -0.10136477165328894, 0.42300787908341103],
        [-0.27078216901985064, -0.09622068918593966, 0.41379345565653447],
        [-0.3156772933127893, -0.0088263207704852, 0.423065671532615],
    ]
)


def test_replan_converges_on_an_ordinary_path():
    curve = fit_waypoints(REPLAN_LOOP).curve
    lim = Limits(**LIMIT_SETS["vmax"])
    sp = interpolate_lookahead(curve, lim).setpoints
    check_lookahead_contract(sp, curve, lim, REPLAN_LOOP[-1])


def test_fluctuation_bound_independent_of_grid():
    """|arc_k - ds_k| <= 1e-6 * max(ds_k, vmax*T) against a composite Gauss reference."""
    points = random_waypoints(4242, 7)
    curve = fit_waypoints(points).curve
    lim = Limits(**LIMIT_SETS["vmax+amax"])
    sp = interpolate_lookahead(curve, lim).setpoints
    ds = np.diff(sp.s)
    arc = fine_arc_lengths(curve, sp.u, pieces=8)
    assert np.all(np.abs(arc - ds) <= 1e-6 * np.maximum(ds, VMAX * T))


def test_finite_differences_on_a_circle_with_all_limits():
    R = 0.03
    curve = circle_curve(R)
    lim = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX)
    sp = interpolate_lookahead(curve, lim).setpoints
    fd = servo_fd(sp, T)
    assert (
        fd["speed"] <= SLACK * VMAX and fd["accel"] <= SLACK * AMAX and fd["jerk"] <= SLACK * JMAX
    )
    # |a| combines tangential and centripetal: at cruise the centripetal part is v^2/R <= amax
    assert np.hypot(sp.accel, sp.accel_normal).max() <= SLACK * AMAX
    check_lookahead_contract(sp, curve, lim, fluctuation=False)


# -- the pipeline stage -------------------------------------------------------------------------------


def test_pipeline_summary_matches_the_setpoints():
    points = random_waypoints(99, 6)
    fit = fit_waypoints(points)
    lim = Limits(**LIMIT_SETS["vmax+amax"])
    res = interpolate(fit, lim, source="x.yaml", name="job")
    sp, summ = res.setpoints, res.summary.to_dict()
    assert summ["scheduler"] == "lookahead"
    assert summ["duration"] == sp.t[-1] and summ["setpoints"] == sp.count
    assert summ["path_length"] == sp.s[-1]
    assert summ["max_chord_error"] == sp.chord_error.max() <= TOL
    assert summ["chord_error_over_tol"] == 0
    assert summ["ratio_to_optimum"] == pytest.approx(summ["duration"] / summ["time_optimal_bound"])
    assert summ["ratio_to_optimum"] >= 1.0
    assert 0.0 <= summ["feed_fluctuation"] <= 1e-6
    assert summ["fd_speed_max"] <= SLACK * VMAX and summ["fd_accel_max"] <= SLACK * AMAX
    assert set(summ["binding_share"]) >= {"vmax", "chord", "amax"}
    meta = res.meta.to_dict()
    assert (meta["period"], meta["tol"], meta["vmax"], meta["amax"], meta["jmax"]) == (
        T,
        TOL,
        VMAX,
        AMAX,
        None,
    )
    assert meta["scheduler"] == "lookahead" and meta["curve"] == "x.yaml"
    np.testing.assert_array_equal(meta["waypoints"], points)


@pytest.mark.parametrize(
    "scheduler,limits,adapt,vstep,match",
    [
        ("paper", LIMIT_SETS["vmax+amax"], True, None, "--amax"),
        ("paper", LIMIT_SETS["vmax+amax+jmax"], True, None, "--amax"),
        ("lookahead", LIMIT_SETS["vmax"], False, None, "--no-adapt"),
        ("lookahead", LIMIT_SETS["vmax"], True, 0.005, "--vstep"),
        ("paper", LIMIT_SETS["vmax"], True, -0.005, "--vstep"),
    ],
)
def test_scheduler_option_combinations_rejected(scheduler, limits, adapt, vstep, match):
    options = SchedulerOptions(scheduler=Scheduler(scheduler), adapt=adapt, vstep=vstep)
    with pytest.raises(InputError, match=match):
        check_scheduler_options(options, Limits(**limits))


def test_an_unknown_scheduler_names_the_field():
    with pytest.raises(InputError, match="--scheduler is 'bogus', not a scheduler"):
        Scheduler.parse("bogus", "scheduler")


def test_scheduler_option_combinations_accepted():
    options = SchedulerOptions(scheduler=Scheduler.PAPER, adapt=False, vstep=0.01)
    check_scheduler_options(options, Limits(**LIMIT_SETS["vmax"]))
    check_scheduler_options(SchedulerOptions(), Limits(**LIMIT_SETS["vmax+amax+jmax"]))


# -- the true chord error and arc lengths (sampling) ---------------------------------------------------


def test_chord_errors_match_brute_force_on_random_segments():
    """Every segment's reported error is the brute-force maximum, including
    asymmetric segments where Newton from t = 1/2 once stalled 12 % low."""
    from nurbscli.curve import chord_errors

    rng = np.random.default_rng(184)
    for seed in (184, 7, 31):
        curve = fit_waypoints(random_waypoints(seed, 7)).curve
        u = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, 600)]))
        got = chord_errors(curve, u)
        ref = true_chord_errors(curve, u, samples=65)
        assert got[0] == 0.0
        big = ref > 1e-9 * ref.max()
        np.testing.assert_allclose(got[big], ref[big], rtol=1e-5, atol=1e-11 * ref.max())


def test_chord_errors_on_segments_across_knots_are_exact():
    """Segments that straddle a knot, off centre, are maximized on the curve by
    Newton's method; a sign error once sent it away from the maximum (6e-4 low)."""
    from nurbscli.curve import chord_errors

    rng = np.random.default_rng(185)
    curve = fit_waypoints(random_waypoints(185, 9)).curve
    knots = curve.breakpoints[1:-1]
    width = rng.uniform(0.002, 0.02, len(knots))
    share = rng.uniform(0.1, 0.9, len(knots))
    ua, ub = knots - share * width, knots + (1 - share) * width
    for a, b in zip(ua, ub, strict=True):
        u = np.array([a, b])
        got = chord_errors(curve, u)[1]
        assert got == pytest.approx(true_chord_errors(curve, u, samples=513)[1], rel=1e-6)


def test_chord_errors_asymmetric_segment_regression():
    from nurbscli.curve import chord_errors

    curve = fit_waypoints(random_waypoints(184, 7)).curve
    u = np.array([0.4359773483051854, 0.4370472696644445])
    uu = np.linspace(u[0], u[1], 20001)
    p, p0, p1 = curve(uu), curve(u[:1])[0], curve(u[1:])[0]
    e = (p1 - p0) / np.linalg.norm(p1 - p0)
    r = p - p0
    dense = np.linalg.norm(r - (r @ e)[:, None] * e, axis=1).max()
    assert chord_errors(curve, u)[1] == pytest.approx(dense, rel=1e-6)


def test_segment_arc_lengths_split_at_knots():
    """The exact circle's double knots: Gauss across a knot was off by 1e-4 of the step."""
    from nurbscli.curve import segment_arc_lengths

    R = 0.02
    curve = circle_curve(R)
    u = np.sort(
        np.concatenate(
            [[0.0, 1.0], np.random.default_rng(12).uniform(0, 1, 300), [0.249, 0.251, 0.5, 0.7499]]
        )
    )
    theta = np.unwrap(np.arctan2(curve(u)[:, 1], curve(u)[:, 0]))
    np.testing.assert_allclose(
        segment_arc_lengths(curve, u), R * np.diff(theta), rtol=0, atol=1e-15
    )
