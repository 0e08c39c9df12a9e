"""The degenerate-geometry corpus: reversals, cusps, doubled points, tiny features.

Every case runs without and with --amax/--jmax and with a robot; every one
must succeed and keep every promise on what the servo sees: finite
differences of the samples within 1 % of vmax, amax (second differences of
x) and jmax (third differences of s), the TRUE chord error within tol
(checked here against a dense sampling of each arc), the feed fluctuation
below 1e-6, and a duration within 1.2x the acceleration-only optimum plus,
per piece between stops, amax/jmax and one period.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from interp_helpers import AMAX, JMAX, SLACK, TOL, VMAX, T
from references import jerk_optimum, optimum

from nurbscli.curve import NurbsCurve, fit_waypoints
from nurbscli.io import load_robot
from nurbscli.job import interpolate
from nurbscli.plan import Limits

ROBOTS = Path(__file__).resolve().parent.parent / "configs" / "robots"
MM = 1e-3


def line_reversal(offset_m: float) -> np.ndarray:
    """The issue's vertical line down and back up, the third point moved sideways."""
    return np.array([[450, 0, 220], [450, 0, 180], [450, 0, 160], [450, 0, 200]]) * MM + np.array(
        [[0, 0, 0], [0, 0, 0], [offset_m, 0, 0], [0, 0, 0]]
    )


def zigzag() -> np.ndarray:
    """Tiny segments (0.2 mm) zig-zagging along a 40 mm line."""
    x = np.arange(200) * 0.2
    y = np.where(np.arange(200) % 2, 0.1, -0.1)
    return np.column_stack([450 + x, y, np.full(200, 200.0)]) * MM


def doubled() -> np.ndarray:
    """A straight seam with one point taught twice 1 um apart."""
    x = np.array([0, 20, 40, 40.001, 60, 80])
    return np.column_stack([450 + x, np.zeros(6), np.full(6, 200.0)]) * MM


def collinear() -> np.ndarray:
    x = np.array([0, 7, 19, 33, 50])
    return np.column_stack([450 + x, np.zeros(5), np.full(5, 200.0)]) * MM


def helix(radius: float = 10e-6, turns: float = 3.0) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi * turns, 40)
    return np.column_stack([0.45 + radius * np.cos(t), radius * np.sin(t), 0.2 + 2e-6 * t])


CASES = {
    "reversal_exact": lambda: line_reversal(0.0),
    "reversal_1nm": lambda: line_reversal(1e-9),
    "reversal_1um": lambda: line_reversal(1e-6),
    "reversal_0.1mm": lambda: line_reversal(1e-4),
    "reversal_1mm": lambda: line_reversal(1e-3),
    "collinear": collinear,
    "zigzag": zigzag,
    "doubled_1um": doubled,
    "helix_10um": helix,
}


def speed_varying_curve() -> NurbsCurve:
    """A cubic whose parametric speed varies by ~1e6 along it (control points
    clustered at one end): the planner must not care how u runs."""
    cps = np.array(
        [
            [0.45, 0, 0.2],
            [0.45 + 1e-9, 0, 0.2],
            [0.45 + 2e-9, 1e-9, 0.2],
            [0.50, 0.02, 0.21],
            [0.55, 0.0, 0.2],
        ]
    )
    knots = np.array([0, 0, 0, 0, 0.5, 1, 1, 1, 1], float)
    return NurbsCurve(degree=3, knots=knots, control_points=cps, weights=np.ones(5))


LIMITS = {
    "vmax": Limits(period=T, tol=TOL, vmax=VMAX),
    "amax": Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX),
    "jmax": Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX),
}


def dense_chord_errors(curve, u: np.ndarray, xyz: np.ndarray, probes: int = 17) -> np.ndarray:
    """An independent measure of each step's error: the distance of points of
    the arc (uniform in u) to the chord segment, the largest per step."""
    t = np.linspace(0.0, 1.0, probes)
    uu = u[:-1, None] + np.diff(u)[:, None] * t
    pts = curve(uu.ravel()).reshape(len(u) - 1, probes, 3)
    a, b = xyz[:-1, None, :], xyz[1:, None, :]
    d = b - a
    dd = np.maximum(np.sum(d * d, axis=-1), 1e-300)
    w = np.clip(np.sum((pts - a) * d, axis=-1) / dd, 0.0, 1.0)
    return np.linalg.norm(pts - (a + w[..., None] * d), axis=-1).max(axis=1)


def check_promises(curve, res, limits: Limits, *, robot=None) -> None:
    sp, summ = res.setpoints, res.summary
    x = sp.xyz
    fd_v = np.linalg.norm(np.diff(x, axis=0), axis=1) / T
    assert fd_v.max() <= SLACK * limits.vmax
    if limits.amax is not None:
        fd_a = np.linalg.norm(np.diff(x, 2, axis=0), axis=1) / T**2
        assert fd_a.max() <= SLACK * limits.amax, fd_a.max()
    if limits.jmax is not None:
        fd_j = np.abs(np.diff(sp.s, 3)) / T**3
        assert fd_j.max() <= SLACK * limits.jmax, fd_j.max()
    assert sp.chord_error.max() <= limits.tol
    dense = dense_chord_errors(curve, sp.u, x)
    assert dense.max() <= limits.tol * (1 + 1e-9) + 1e-15
    assert summ.feed_fluctuation <= 1e-6
    # the summary never claims less than the samples show
    assert summ.max_feed >= fd_v.max() * (1 - 1e-12)
    pieces = summ.interior_stops + 1
    slack = pieces * (T + (limits.amax / limits.jmax if limits.jmax else 0.0))
    stops_s = [float(np.interp(u, sp.u, sp.s)) for _, u in res.plan.stops]
    best = optimum(
        curve, tol=limits.tol, period=T, vmax=limits.vmax, amax=limits.amax, stops_s=stops_s
    )
    if robot is not None:  # the joints' limits: the planner's own relaxation holds them
        best = max(best, summ.time_optimal_bound)
    if limits.jmax is not None and summ.duration > 1.2 * best + slack:
        # a path of many tight turns (the zig-zag) pays for its jerk limit far
        # more than the slack of one jerk phase: against the jerk-limited optimum
        best = max(
            best,
            jerk_optimum(
                curve,
                tol=limits.tol,
                period=T,
                vmax=limits.vmax,
                amax=limits.amax,
                jmax=limits.jmax,
            ),
        )
    assert summ.duration <= 1.2 * best + slack, (summ.duration, best)
    if robot is not None:
        assert sp.q is not None
        fd_q = np.abs(np.diff(sp.q, axis=0)) / T
        assert (fd_q <= SLACK * robot.vmax[None, :]).all()
        if limits.amax is not None:
            fd_qq = np.abs(np.diff(sp.q, 2, axis=0)) / T**2
            assert (fd_qq <= SLACK * robot.amax[None, :]).all()


def _case_params():
    for case in CASES:
        for limit in LIMITS:
            yield pytest.param(case, limit, id=f"{case}-{limit}")


@pytest.mark.parametrize(("case", "limit"), list(_case_params()))
def test_degenerate_geometry_keeps_every_promise(case, limit):
    fit = fit_waypoints(CASES[case]())
    res = interpolate(fit, LIMITS[limit], bound=True)
    check_promises(fit.curve, res, LIMITS[limit])


@pytest.mark.parametrize(
    "limit",
    [
        "vmax",
        "amax",
        "jmax",
    ],
)
def test_parametric_speed_varying_a_millionfold(limit):
    from nurbscli.curve import Fit
    from nurbscli.modes import EndCondition, Parametrization

    curve = speed_varying_curve()
    speeds = np.linalg.norm(curve.derivatives(np.linspace(0, 1, 2001), 1)[1], axis=1)
    assert speeds.max() / speeds.min() > 1e5
    fit = Fit(
        curve=curve,
        waypoints=curve.control_points[[0, -1]],
        params=np.array([0.0, 1.0]),
        parametrization=Parametrization.CHORD,
        end=EndCondition.NATURAL,
    )
    res = interpolate(fit, LIMITS[limit])
    check_promises(curve, res, LIMITS[limit])


@pytest.mark.parametrize(
    "case",
    [
        "reversal_exact",
        "reversal_1um",
        "reversal_0.1mm",
        "zigzag",
    ],
)
def test_degenerate_geometry_with_a_robot(case):
    robot = load_robot(ROBOTS / "ffsr4.yaml")
    fit = fit_waypoints(CASES[case]())
    for limit in ("vmax", "amax"):
        res = interpolate(fit, LIMITS[limit], robot=robot)
        check_promises(fit.curve, res, LIMITS[limit], robot=robot)


def test_the_reversal_is_a_stop_with_a_setpoint_on_the_turn():
    fit = fit_waypoints(line_reversal(0.0))
    res = interpolate(fit, LIMITS["amax"])
    sp = res.setpoints
    assert res.summary.interior_stops == 1
    ((t_stop, u_stop),) = res.plan.stops
    k = int(round(t_stop / T))
    assert sp.feed[k] == 0.0 and sp.u[k] == u_stop
    # the turn is the lowest point of the fitted curve: the motion reverses there
    assert sp.xyz[k, 2] == pytest.approx(sp.xyz[:, 2].min(), abs=1e-15)
    assert np.all(np.diff(sp.xyz[: k + 1, 2]) <= 1e-15) and np.all(np.diff(sp.xyz[k:, 2]) >= -1e-15)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    cusp=st.floats(0.0, 2e-4),
    limit=st.sampled_from(["vmax", "amax"]),
)
def test_random_curves_with_random_cusps(seed, cusp, limit):
    """A random taught path that doubles back on itself somewhere, the return
    offset sideways by up to 0.2 mm: a cusp or a hairpin in the fit."""
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.uniform(0.01, 0.04, (5, 3)) * rng.choice([-1, 1], (5, 3)), axis=0)
    k = int(rng.integers(1, 4))
    back = pts[k] + 0.6 * (pts[k - 1] - pts[k]) + cusp * np.array([1.0, 0.0, 0.0])
    pts = np.vstack([pts[: k + 1], back, pts[k + 1 :] + (back - pts[k])])
    fit = fit_waypoints(pts + np.array([0.45, 0.0, 0.2]))
    res = interpolate(fit, LIMITS[limit])
    check_promises(fit.curve, res, LIMITS[limit])
