"""The jerk-limited planner: the straight-line S-curve exact, and the
sequential LP against a brute-force optimum of the same small problem.

The brute force solves the same discretized problem (node equations, the
exact jerk rows with x^(-1/2) and the concave bulge, the |a| polygon, rest
pieces) by SLSQP from many random starts; the SLP's converged plan must be
feasible for the exact rows and within 0.1 % of the best time found.
"""

from __future__ import annotations

import numpy as np
import pytest
from interp_helpers import SLACK
from scipy.optimize import minimize

from nurbscli.curve import fit_waypoints
from nurbscli.plan import (
    NORMAL,
    CirclePolygon,
    DoubleSProfile,
    JerkProblem,
    JerkSettings,
    Limits,
    PlannerSettings,
    accel_polygon,
    double_s_duration,
    interpolate_lookahead,
    interval_time,
    slp_on_nodes,
)

JMAX, AMAX, VMAX = 200.0, 5.0, 0.5
LIMITS = Limits(period=2e-3, tol=2e-6, vmax=VMAX, amax=AMAX, jmax=JMAX)


def line_curve(length: float, direction) -> object:
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    a = np.array([0.1, -0.2, 0.3])
    return fit_waypoints(np.vstack([a, a + length * d])).curve


def test_double_s_regimes():
    # vmax reached: L/vmax + vmax/amax + amax/jmax
    assert double_s_duration(1.0, 0.5, 5.0, 200.0) == pytest.approx(2.0 + 0.1 + 0.025)
    # neither vmax nor amax: 4 (L/(2 jmax))^(1/3)
    assert double_s_duration(1e-4, 0.5, 5.0, 200.0) == pytest.approx(4 * (1e-4 / 400) ** (1 / 3))
    # amax reached, vmax not: continuous at the borders of the regimes
    for length in (0.5 * 0.125, 2 * 200 * 0.025**3):
        lo = double_s_duration(length * (1 - 1e-9), 0.5, 5.0, 200.0)
        hi = double_s_duration(length * (1 + 1e-9), 0.5, 5.0, 200.0)
        assert hi == pytest.approx(lo, rel=1e-6)


@pytest.mark.parametrize("length", [1.0, 0.2, 0.05, 0.01, 0.003, 5e-4])
def test_straight_line_is_the_exact_s_curve(length):
    rng = np.random.default_rng(12)
    plan = interpolate_lookahead(line_curve(length, rng.normal(size=3)), LIMITS)
    exact = double_s_duration(length, VMAX, AMAX, JMAX)
    # the plan IS the analytic double-S; the period lock stretches it to N*T
    assert isinstance(plan.profile, DoubleSProfile)
    assert plan.profile.duration == pytest.approx(exact, rel=1e-12)
    sp = plan.setpoints
    assert sp.t[-1] == pytest.approx(np.ceil(exact / LIMITS.period - 1e-9) * LIMITS.period)
    assert sp.s[-1] == pytest.approx(length, rel=1e-12)
    x = sp.xyz
    T = LIMITS.period
    assert np.linalg.norm(np.diff(x, axis=0), axis=1).max() / T <= SLACK * VMAX
    assert np.linalg.norm(np.diff(x, 2, axis=0), axis=1).max() / T**2 <= SLACK * AMAX
    assert np.abs(np.diff(sp.s, 3)).max() / T**3 <= SLACK * JMAX
    assert sp.feed[0] == 0.0 and abs(sp.feed[-1]) < 1e-9
    assert abs(sp.accel[0]) < 1e-9 and abs(sp.accel[-1]) < 1e-9


def _problem(rng, n, length):
    s = np.sort(np.concatenate([[0.0, length], rng.uniform(0.1, 0.9, n - 2) * length]))
    kappa = rng.uniform(0.0, 60.0, n)
    circle = CirclePolygon(kappa=kappa, amax=AMAX, edges=16)
    return JerkProblem(
        s=s, speed_limit=np.full(n, VMAX), bounds=(circle,), jmax=JMAX, amax=AMAX
    ), kappa


def _exact_rows(prob, kappa, kind, rest_cap, x, a):
    """Every row of the problem, exact (no tangent): values that must be >= 0."""
    h = np.diff(prob.s)
    poly = accel_polygon(kappa, AMAX, 16)
    out = [(poly.c - poly.a * a[:, None] - poly.b * x[:, None]).ravel()]
    nj = np.flatnonzero(kind == NORMAL)
    da = a[nj + 1] - a[nj]
    for e in (nj, nj + 1):
        for sg in (1.0, -1.0):
            xm = np.maximum(x[e] + sg * da * h[nj] / 4.0, 1e-300)
            out.append(JMAX * h[nj] / np.sqrt(xm) - sg * da)
    out.append(VMAX**2 - x)
    out.append(np.array([rest_cap[1] - a[1], rest_cap[-2] + a[-2]]))
    return np.concatenate(out)


def _equations(s, x, a):
    h = np.diff(s)
    mid = x[2:-1] - x[1:-2] - h[1:-1] * (a[1:-2] + a[2:-1])
    return np.concatenate([[x[1] - 1.5 * h[0] * a[1], x[-2] + 1.5 * h[-1] * a[-2]], mid])


def _brute_force(prob, kappa, kind, rest_cap, rng, starts=24):
    n, s = len(prob.s), prob.s

    def unpack(z):
        x, a = np.zeros(n), np.zeros(n)
        x[1:-1], a[1:-1] = z[: n - 2], z[n - 2 :]
        return x, a

    def time(z):
        return float(np.sum(interval_time(s, np.maximum(unpack(z)[0], 1e-12), kind)))

    cons = [
        {"type": "eq", "fun": lambda z: _equations(s, *unpack(z))},
        {"type": "ineq", "fun": lambda z: _exact_rows(prob, kappa, kind, rest_cap, *unpack(z))},
    ]
    best = np.inf
    for _ in range(starts):
        x0 = rng.uniform(0.05, 1.0) * VMAX**2 * np.sin(np.pi * (s[1:-1] / s[-1])) ** 1.3
        a0 = np.gradient(np.concatenate([[0.0], x0, [0.0]]), s)[1:-1] / 2
        res = minimize(
            time,
            np.concatenate([x0, a0]),
            method="SLSQP",
            constraints=cons,
            bounds=[(1e-10, VMAX**2)] * (n - 2) + [(-AMAX, AMAX)] * (n - 2),
            options={"maxiter": 500, "ftol": 1e-12},
        )
        x, a = unpack(res.x)
        feasible = np.all(_exact_rows(prob, kappa, kind, rest_cap, x, a) >= -1e-7)
        if res.success and feasible and np.all(np.abs(_equations(s, x, a)) <= 1e-9):
            best = min(best, time(res.x))
    return best


@pytest.mark.parametrize("case", [0, 1, 2])
def test_sequential_lp_meets_the_brute_force_optimum(case):
    rng = np.random.default_rng([31, case])
    n = 7
    prob, kappa = _problem(rng, n, length=0.004 + 0.004 * case)
    rest = np.zeros(n, dtype=bool)
    rest[[0, -1]] = True
    settings = PlannerSettings(jerk=JerkSettings(converged=1e-12, max_iter=200))
    plan = slp_on_nodes(prob, rest, np.full(n, 0.02 * VMAX**2), settings)
    # feasible for the exact rows (the tangent under-estimates x^(-1/2))
    assert np.all(_exact_rows(prob, kappa, plan.kind, plan.rest_cap, plan.x, plan.a) >= -1e-7)
    assert np.all(np.abs(_equations(prob.s, plan.x, plan.a)) <= 1e-7 * VMAX**2)
    best = _brute_force(prob, kappa, plan.kind, plan.rest_cap, rng)
    assert np.isfinite(best)
    assert plan.time <= best * (1 + 1e-3), (plan.time, best)
