"""The seed paper's per-cycle interpolator (sections 2.3, 3.2) as the baseline:
Fig. 7's effect on a tight bend, eq. (13) in full, eq. (17), steps 5-6."""

from __future__ import annotations

import math

import numpy as np
import pytest
from interp_helpers import TOL, VMAX, T, circle_curve, true_chord_errors

from nurbscli.curve import fit_waypoints
from nurbscli.job import SchedulerOptions, interpolate
from nurbscli.modes import Scheduler
from nurbscli.plan import Limits, interpolate_paper, paper_chord_estimate

# A tight bend: rho_min ~ 6.7 mm < (V*T)^2/(8*tol) = 62.5 mm at V = 0.5 m/s, T = 2 ms, tol = 2 um.
BEND = np.array(
    [[0.0, 0.0, 0.0], [0.06, 0.0, 0.0], [0.08, 0.015, 0.0], [0.1, 0.0, 0.0], [0.16, 0.0, 0.0]]
)
LIMITS = Limits(period=T, tol=TOL, vmax=VMAX)


@pytest.fixture(scope="module")
def bend():
    fit = fit_waypoints(BEND)
    const = interpolate_paper(fit.curve, LIMITS, adapt=False)
    adapt = interpolate_paper(fit.curve, LIMITS, adapt=True)
    return fit, const, adapt


def test_bend_is_tighter_than_the_constant_feed_allows(bend):
    fit, _, _ = bend
    rho = fit.curve.radius_of_curvature(np.linspace(0.0, 1.0, 20001))
    assert rho.min() < (VMAX * T) ** 2 / (8 * TOL)


def test_fig7_constant_feed_exceeds_tol_adaptation_holds_it(bend):
    fit, const, adapt = bend
    curve = fit.curve
    # without adaptation: constant feed, the TRUE chord error exceeds tol at the bend
    np.testing.assert_array_equal(const.feed, VMAX)
    true_const = true_chord_errors(curve, const.u)
    assert true_const.max() > 2 * TOL
    np.testing.assert_allclose(const.chord_error, true_const, rtol=1e-3, atol=1e-3 * TOL)
    # with adaptation: held near tol (the paper estimates at u_k only, so a little over is its flaw)
    true_adapt = true_chord_errors(curve, adapt.u)
    np.testing.assert_allclose(adapt.chord_error, true_adapt, rtol=1e-3, atol=1e-3 * TOL)
    assert true_adapt.max() <= 1.25 * TOL
    assert true_adapt.max() < 0.2 * true_const.max()
    assert adapt.feed.min() < 0.5 * VMAX  # the velocity really came down
    # the paper's own estimate, eq. (17) at u_k with the V used in cycle k, is within tol
    rho = curve.radius_of_curvature(adapt.u[:-1])
    est = np.array(
        [paper_chord_estimate(r, v * T) for r, v in zip(rho, adapt.feed[1:], strict=True)]
    )
    assert est.max() <= TOL


def test_fig7_curves_overlap_until_the_adaptation_starts(bend):
    _, const, adapt = bend
    first = int(np.flatnonzero(adapt.feed < VMAX)[0])  # first cycle with a lowered V
    assert first > 10
    np.testing.assert_array_equal(adapt.u[:first], const.u[:first])
    np.testing.assert_array_equal(adapt.chord_error[:first], const.chord_error[:first])
    assert adapt.u[first] < const.u[first]


def test_rows_start_at_zero_end_at_one_period_locked(bend):
    fit, const, adapt = bend
    for sp in (const, adapt):
        assert sp.u[0] == 0.0 and sp.u[-1] == 1.0
        np.testing.assert_array_equal(sp.t, np.arange(sp.count) * T)
        np.testing.assert_array_equal(sp.xyz[0], fit.curve(np.array([0.0]))[0])
        np.testing.assert_array_equal(sp.xyz[-1], fit.curve(np.array([1.0]))[0])
        np.testing.assert_allclose(sp.xyz[-1], BEND[-1], atol=1e-12)
        assert np.all(np.diff(sp.u) > 0) and np.all(np.diff(sp.s) > 0)
        assert sp.s[0] == 0.0 and sp.chord_error[0] == 0.0
        # the final step is cut short to land on the end
        assert np.diff(sp.s)[-1] <= VMAX * T * (1 + 1e-3)


def test_eq13_in_full_dv_dt_term(bend):
    """u_{k+1} = u_k + T*u' + T^2/2*u'' with u'' = (dV/dt)/|C'| - V^2 (C'.C'')/|C'|^4."""
    fit, _, sp = bend
    curve = fit.curve
    drops = np.flatnonzero(np.diff(sp.feed) < 0)  # cycle k -> k+1 with V lower than before
    rises = np.flatnonzero(np.diff(sp.feed) > 0)
    assert drops.size and rises.size
    for k in (int(drops[0]), int(rises[0])):
        assert k + 1 < sp.count - 1  # not the final, cut-short step
        v, v_prev = sp.feed[k + 1], sp.feed[k]
        _, d1, d2 = (x[0] for x in curve.derivatives(np.array([sp.u[k]]), 2))
        speed2 = float(d1 @ d1)
        speed = math.sqrt(speed2)
        u_dot = v / speed
        taylor = -v * v * float(d1 @ d2) / speed2**2
        full = sp.u[k] + T * u_dot + 0.5 * T * T * ((v - v_prev) / T / speed + taylor)
        eq14 = sp.u[k] + T * u_dot + 0.5 * T * T * taylor  # the dV/dt term dropped
        assert sp.u[k + 1] == pytest.approx(full, rel=1e-13, abs=1e-15)
        assert abs(eq14 - sp.u[k + 1]) > 1e3 * abs(full - sp.u[k + 1]) + 1e-9


def test_first_cycle_uses_the_commanded_feed_as_previous():
    """Cycle 0 starts from V_prev = vmax: on a straight line every step is exactly V*T."""
    line = fit_waypoints(np.array([[0.0, 0.0, 0.0], [0.1, 0.05, 0.02]]))
    sp = interpolate_paper(line.curve, LIMITS)
    np.testing.assert_allclose(np.diff(sp.s)[:-1], VMAX * T, rtol=1e-12)
    np.testing.assert_array_equal(sp.feed, VMAX)
    assert sp.count == math.ceil(line.curve.length / (VMAX * T)) + 1


@pytest.mark.parametrize("vstep", [None, 0.05])
def test_step5_lowers_by_fixed_decrements_and_step6_restores(vstep):
    """Constant radius: every cycle lowers V from vmax in fixed steps to the first V whose
    eq. (17) estimate fits, and starts again from vmax (step 6) the next cycle."""
    R = 0.05
    curve = circle_curve(R)
    sp = interpolate_paper(curve, LIMITS, vstep=vstep)
    dv = 0.01 * VMAX if vstep is None else vstep
    v = VMAX
    while v > dv and paper_chord_estimate(R, v * T) > TOL:
        v -= dv
    assert v < VMAX
    np.testing.assert_allclose(sp.feed[1:], v, rtol=1e-12)
    assert paper_chord_estimate(R, v * T) <= TOL < paper_chord_estimate(R, (v + dv) * T)
    # on the circle eq. (17) is the exact chord error of an arc of length V*T
    step = v * T
    exact = R * (1 - math.cos(step / (2 * R)))
    # (up to the Taylor step's own fluctuation, largest where a step crosses a double knot)
    assert np.median(np.abs(sp.chord_error[2:-1] / exact - 1)) <= 2e-3
    np.testing.assert_allclose(sp.chord_error[2:-1], exact, rtol=1e-2)


def test_eq17_exact_form():
    rho, step = 0.01, 1e-3
    assert paper_chord_estimate(rho, step) == pytest.approx(
        rho - math.sqrt(rho**2 - step**2 / 4), rel=1e-14
    )
    assert paper_chord_estimate(rho, step) == pytest.approx(step**2 / (8 * rho), rel=1e-3)
    assert paper_chord_estimate(math.inf, step) == 0.0
    assert paper_chord_estimate(1e-4, 1e-3) == 1e-4  # the half step exceeds the radius


def test_pipeline_labels_and_metadata():
    fit = fit_waypoints(BEND)
    constant = SchedulerOptions(scheduler=Scheduler.PAPER, adapt=False)
    res = interpolate(fit, LIMITS, options=constant, source="bend.yaml", bound=False)
    assert res.summary.scheduler == "paper (no adaptation)"
    assert res.meta.scheduler == "paper (no adaptation)"
    assert res.summary.chord_error_over_tol > 0
    assert res.summary.max_chord_error > TOL
    assert res.plan is None
    paper = SchedulerOptions(scheduler=Scheduler.PAPER, vstep=0.01)
    res = interpolate(fit, LIMITS, options=paper, bound=False)
    assert res.summary.scheduler == "paper"
    assert res.summary.duration == res.setpoints.t[-1]
