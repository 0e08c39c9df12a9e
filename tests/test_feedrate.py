"""The TOPP scan machinery against references written here: a plain Python
loop for the min-plus scan, an O(M^2) brute force for the variable-radius
min filter, the analytic trapezoid in the phase plane, and the S-curve."""

from __future__ import annotations

import numpy as np
import pytest

from nurbscli.errors import InfeasibleError, InputError
from nurbscli.plan import (
    Limits,
    Profile,
    accel_interval,
    accel_polygon,
    min_plus_scan,
    plan_speed,
    profile_from_speed,
    variable_min_filter,
)

# -- Limits -----------------------------------------------------------------------


def test_limits_accept_the_paper_values():
    lim = Limits(period=2e-3, tol=2e-6, vmax=0.5)
    assert lim.amax is None and lim.jmax is None
    lim = Limits(period=2e-3, tol=2e-6, vmax=0.5, amax=5.0, jmax=200.0)
    assert (lim.amax, lim.jmax) == (5.0, 200.0)


def test_limits_jmax_needs_amax():
    with pytest.raises(InputError, match="--jmax"):
        Limits(period=2e-3, tol=2e-6, vmax=0.5, jmax=200.0)


@pytest.mark.parametrize(
    "field,value",
    [
        ("period", 0.0),
        ("tol", -1e-6),
        ("vmax", float("inf")),
        ("amax", 0.0),
        ("jmax", float("nan")),
        ("vmax", "0.5"),
    ],
)
def test_limits_reject_non_positive_or_non_finite(field, value):
    kw = {"period": 2e-3, "tol": 2e-6, "vmax": 0.5, "amax": 5.0, "jmax": 200.0}
    kw[field] = value
    with pytest.raises(InputError, match=f"--{field}"):
        Limits(**kw)


# -- the min-plus scan ----------------------------------------------------------------


def scan_loop(limit, inc):
    """The recurrence as written: b[0] = limit[0]; b[j+1] = min(limit[j+1], b[j] + inc[j])."""
    out = [float(limit[0])]
    for j in range(len(inc)):
        out.append(min(float(limit[j + 1]), out[-1] + float(inc[j])))
    return np.array(out)


@pytest.mark.parametrize("signed", [False, True])
def test_scan_matches_python_loop(signed):
    rng = np.random.default_rng(20240611)
    for m in (1, 2, 3, 17, 500):
        limit = rng.uniform(0.0, 1.0, m) * rng.choice([1.0, 0.01], m)
        inc = rng.exponential(0.02, m - 1)
        if signed:
            inc *= rng.choice([-1.0, 1.0], m - 1)
        np.testing.assert_allclose(
            min_plus_scan(limit, inc), scan_loop(limit, inc), rtol=0, atol=1e-12
        )


def test_scan_zero_increments_carry_the_running_minimum():
    limit = np.array([3.0, 1.0, 2.0, 5.0, 0.5, 4.0])
    np.testing.assert_array_equal(min_plus_scan(limit, np.zeros(5)), np.minimum.accumulate(limit))
    np.testing.assert_array_equal(min_plus_scan(limit, np.full(5, 1e9)), limit)


# -- plan_speed --------------------------------------------------------------------------


def test_plan_speed_without_bounds_is_the_speed_limit_squared():
    rng = np.random.default_rng(7)
    s = np.cumsum(rng.uniform(1e-4, 2e-3, 300))
    s -= s[0]
    speed = rng.uniform(0.05, 0.5, 300)
    b = plan_speed(s, speed, rest_ends=False)
    np.testing.assert_array_equal(b, speed**2)
    b = plan_speed(s, speed, rest_ends=True)
    assert b[0] == 0.0 and b[-1] == 0.0
    np.testing.assert_array_equal(b[1:-1], speed[1:-1] ** 2)


def test_plan_speed_straight_line_is_the_phase_plane_trapezoid():
    """kappa = 0: b(s) = min(vmax^2, 2 a s, 2 a (L - s)) exactly (constant a per interval)."""
    rng = np.random.default_rng(11)
    L, vmax, amax = 0.2, 0.5, 5.0
    s = np.sort(np.concatenate([[0.0, L], rng.uniform(0.0, L, 600)]))
    bounds = (accel_polygon(np.zeros(len(s)), amax),)
    b = plan_speed(s, np.full(len(s), vmax), bounds, rest_ends=True)
    ref = np.minimum(vmax**2, np.minimum(2 * amax * s, 2 * amax * (L - s)))
    np.testing.assert_allclose(b, ref, rtol=1e-12, atol=1e-15)


def test_plan_speed_circle_is_centripetal_limited():
    """Constant curvature: the speed tends to sqrt(amax*rho) (a polygon vertex), never above."""
    rho, amax = 0.05, 5.0
    s = np.linspace(0.0, 2 * np.pi * rho, 801)
    bounds = (accel_polygon(np.full(len(s), 1 / rho), amax),)
    b = plan_speed(s, np.full(len(s), 10.0), bounds, rest_ends=True)
    assert b[0] == 0.0 and b[-1] == 0.0
    assert b.max() <= amax * rho * (1 + 1e-12)
    assert b[len(s) // 2] >= 0.99 * amax * rho
    # the exact optimum leaves rest as b = amax*rho*sin(2s/rho): never exceeded
    start = s <= np.pi * rho / 4
    assert np.all(b[start] <= amax * rho * np.sin(2 * s[start] / rho) / np.cos(np.pi / 32) + 1e-12)
    # never above what |(s'', kappa*s'^2)| <= amax allows at the speed reached
    lo, hi = accel_interval(bounds, b)
    assert np.all(lo <= hi + 1e-12)


# -- the acceleration polygon ---------------------------------------------------------------


@pytest.mark.parametrize("inscribed", [True, False])
def test_accel_polygon_contains_pure_tangential_and_centripetal_extremes(inscribed):
    rng = np.random.default_rng(3)
    amax = 5.0
    kappa = rng.uniform(0.5, 500.0, 40)
    poly = accel_polygon(kappa, amax, inscribed=inscribed)
    a, bcoef, c = (np.broadcast_to(x, (40, poly.a.shape[-1])) for x in (poly.a, poly.b, poly.c))

    def slack(sdd, b):
        return c - a * sdd - bcoef * b  # >= 0 where feasible

    for point in ((amax, 0.0), (-amax, 0.0), (0.0, amax)):  # (s'', kappa*s'^2)
        sdd, normal = point
        sl = slack(sdd, normal / kappa[:, None])
        if inscribed:  # the extreme is a vertex: feasible, some row tight
            assert np.all(sl >= -1e-12 * amax)
            assert np.all(np.abs(sl).min(axis=1) <= 1e-12 * amax)
        else:  # circumscribed: strictly inside (the circle touches edges only)
            assert np.all(sl >= -1e-12 * amax)
    # inscribed: the interval at b = 0 is [-amax, amax]; at the centripetal limit it is {0}
    reach = amax if inscribed else amax / np.cos(np.pi / 32)
    lo, hi = accel_interval([poly], np.zeros(40))
    np.testing.assert_allclose(hi, reach, rtol=1e-12)
    np.testing.assert_allclose(lo, -reach, rtol=1e-12)
    lo, hi = accel_interval([poly], reach / kappa)
    np.testing.assert_allclose([lo, hi], 0.0, atol=1e-12 * amax)
    lo, hi = accel_interval([poly], 1.01 * reach / kappa)
    assert np.all(lo > hi)


def test_accel_polygon_inscribed_is_inside_and_circumscribed_outside_the_circle():
    rng = np.random.default_rng(5)
    amax, kappa = 5.0, np.array([20.0])
    inner, outer = accel_polygon(kappa, amax), accel_polygon(kappa, amax, inscribed=False)
    ang = rng.uniform(0.0, np.pi, 2000)
    rad = rng.uniform(0.0, 1.2 * amax, 2000)
    sdd, normal = rad * np.cos(ang), rad * np.sin(ang)  # centripetal >= 0

    def feasible(poly):
        return np.all(
            poly.a * sdd[:, None] + poly.b * (normal / kappa[0])[:, None] <= poly.c + 1e-12, axis=1
        )

    assert np.all(rad[feasible(inner)] <= amax * (1 + 1e-12))  # never more than amax
    assert np.all(feasible(inner)[rad <= amax * np.cos(np.pi / 32)])  # loses at most cos(pi/2E)
    assert np.all(feasible(outer)[rad <= amax])  # a relaxation


# -- variable_min_filter ---------------------------------------------------------------------


def brute_min_filter(values, s, radius):
    """out[i] = min{values[j] : |s[i] - s[j]| <= radius[j]}, O(M^2)."""
    cover = np.abs(s[:, None] - s[None, :]) <= np.maximum(radius, 0.0)[None, :]
    return np.where(cover, values[None, :], np.inf).min(axis=1)


@pytest.mark.parametrize("trial", range(6))
def test_variable_min_filter_never_above_brute_force(trial):
    rng = np.random.default_rng(1000 + trial)
    m = int(rng.integers(2, 400))
    s = np.sort(rng.uniform(0.0, 1.0, m) ** rng.uniform(0.5, 3.0))  # non-uniform spacing
    values = rng.uniform(0.0, 1.0, m)
    radius = rng.exponential(0.02, m) * rng.choice([0.0, 1.0, 10.0], m)
    out = variable_min_filter(values, s, radius)
    ref = brute_min_filter(values, s, radius)
    assert out.shape == values.shape
    assert np.all(out <= ref), "variable_min_filter missed a node within its radius"
    assert np.all(out >= values.min())
    # documented as exact: no conservative widening either
    np.testing.assert_array_equal(out, ref)


def test_variable_min_filter_zero_radius_is_identity():
    rng = np.random.default_rng(17)
    s = np.sort(rng.uniform(0.0, 1.0, 50))
    values = rng.uniform(size=50)
    np.testing.assert_array_equal(variable_min_filter(values, s, np.zeros(50)), values)


def test_variable_min_filter_uniform_grid_reach_is_at_most_doubled():
    """Power-of-two rounding of index half-widths: on a uniform grid a node
    reaches at most 2*radius + 2*h, so the result is >= brute force there."""
    rng = np.random.default_rng(23)
    m, h = 600, 1e-3
    s = np.arange(m) * h
    values = rng.uniform(size=m)
    radius = rng.exponential(5 * h, m)
    out = variable_min_filter(values, s, radius)
    assert np.all(out <= brute_min_filter(values, s, radius))
    assert np.all(out >= brute_min_filter(values, s, 2 * radius + 2 * h))


def test_variable_min_filter_reach_bounded_on_a_jumping_grid():
    """Regression: a small radius in a dense cluster must not reach into a sparse neighbour
    (index-space widening once eroded the jerk-limited feed over 60 mm instead of 2 mm)."""
    dense = np.linspace(0.0, 1e-3, 1001)  # 1 um spacing
    sparse = 1e-3 + np.arange(1, 200) * 1e-3  # then 1 mm spacing
    s = np.concatenate([dense, sparse])
    values = np.ones(len(s))
    radius = np.zeros(len(s))
    values[500], radius[500] = 0.0, 0.4e-3  # a slow node at 0.5 mm covering +-0.4 mm
    out = variable_min_filter(values, s, radius)
    assert np.all(out <= brute_min_filter(values, s, radius))
    far = s > 0.5e-3 + 2 * 0.4e-3 + 2 * 1e-3  # beyond twice the radius plus two sparse spacings
    assert np.all(out[far] == 1.0), f"eroded up to s = {s[out < 1].max() * 1e3:.1f} mm"


# -- profiles in time -----------------------------------------------------------------------------


def trapezoid_profile(L=0.2, vmax=0.5, amax=5.0, m=801) -> Profile:
    s = np.linspace(0.0, L, m)
    bounds = (accel_polygon(np.zeros(m), amax),)
    return profile_from_speed(s, plan_speed(s, np.full(m, vmax), bounds, rest_ends=True))


def test_profile_trapezoid_duration_and_values():
    L, vmax, amax = 0.2, 0.5, 5.0
    prof = trapezoid_profile(L, vmax, amax)
    assert prof.duration == pytest.approx(L / vmax + vmax / amax, rel=1e-12)
    t = np.linspace(0.0, prof.duration, 5001)
    pos, vel, acc, jerk = prof.evaluate(t)
    ref_v = np.minimum(vmax, np.minimum(amax * t, amax * (prof.duration - t)))
    np.testing.assert_allclose(vel, ref_v, rtol=0, atol=1e-9)
    assert np.all(np.abs(acc) <= amax * (1 + 1e-12)) and np.all(jerk == 0.0)
    assert pos[0] == 0.0 and pos[-1] == pytest.approx(L, abs=1e-15)


def test_double_s_straight_line_is_the_s_curve():
    from nurbscli.plan import DoubleSProfile

    L, vmax, amax, jmax = 0.2, 0.5, 5.0, 200.0
    prof = DoubleSProfile.of(L, vmax, amax, jmax)
    assert prof.duration == pytest.approx(L / vmax + vmax / amax + amax / jmax, rel=1e-12)
    t = np.linspace(-0.01, prof.duration + 0.01, 20001)
    pos, vel, acc, jerk = prof.evaluate(t)
    assert np.all(np.abs(jerk) <= jmax * (1 + 1e-9))
    assert np.all(np.abs(acc) <= amax * (1 + 1e-9))
    assert np.all(vel <= vmax * (1 + 1e-12)) and np.all(vel >= -1e-12)
    assert np.all(np.diff(pos) >= -1e-15)
    ends = np.array([0.0, prof.duration])
    p_end, v_end, a_end, _ = prof.evaluate(ends)
    np.testing.assert_allclose(v_end, 0.0, atol=1e-12)
    np.testing.assert_allclose(a_end, 0.0, atol=1e-9)
    np.testing.assert_allclose(p_end, [0.0, L], atol=1e-13)
    # the jerk really is the S-curve's +-jmax somewhere
    assert np.abs(jerk).max() >= jmax * (1 - 1e-9)
    # velocity is the derivative of position, acceleration that of velocity
    mid = (t > 0.05) & (t < prof.duration - 0.05)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(pos, dt)[mid], vel[mid], atol=amax * dt)
    np.testing.assert_allclose(np.gradient(vel, dt)[mid], acc[mid], atol=jmax * dt * 2)


def test_profile_from_speed_zero_feed_raises():
    s = np.linspace(0.0, 1.0, 5)
    with pytest.raises(InfeasibleError, match="feed falls to zero"):
        profile_from_speed(s, np.array([0.0, 0.0, 1.0, 1.0, 0.0]))


def test_closed_form_polygon_matches_the_polygon_rows():
    """The planner's closed-form polygon allows exactly what accel_polygon's rows allow."""
    from nurbscli.plan import CirclePolygon as closed

    rng = np.random.default_rng(29)
    amax = 5.0
    kappa = np.concatenate([[0.0], rng.uniform(0.0, 300.0, 499)])
    b = rng.uniform(0.0, 1.1, 500) * amax / np.maximum(kappa, 1e-3)
    b[0] = 0.3
    lo_r, hi_r = accel_interval([accel_polygon(kappa, amax)], b)
    lo_c, hi_c = accel_interval([closed(kappa=kappa, amax=amax)], b)
    ok = lo_r <= hi_r
    np.testing.assert_array_equal(lo_c <= hi_c, ok)
    np.testing.assert_allclose(hi_c[ok], hi_r[ok], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(lo_c[ok], lo_r[ok], rtol=1e-9, atol=1e-12)


def test_affine_min_scan_matches_python_loop():
    """x[0] = x0; x[j+1] = min(cap[j], alpha[j]*x[j] + beta[j]), alpha >= 0."""
    from nurbscli.plan import affine_min_scan as scan

    rng = np.random.default_rng(41)
    for m in (1, 2, 5, 64, 333):
        cap = rng.uniform(0.0, 1.0, m)
        alpha = rng.uniform(0.0, 1.0, m) * rng.choice([0.0, 1.0, 1.0], m)
        beta = rng.normal(0.0, 0.1, m)
        x0 = float(rng.uniform())
        ref = [x0]
        for j in range(m):
            ref.append(min(cap[j], alpha[j] * ref[-1] + beta[j]))
        np.testing.assert_allclose(scan(cap, alpha, beta, x0), ref, rtol=1e-12, atol=1e-13)
