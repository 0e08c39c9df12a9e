"""The chord window: the speed bound from the TRUE chord error of the step it allows.

On an exact circle it is the circle relation; on noisy and random paths the
samples' true chord error (measured by brute force) stays within tol and the
velocity-limited duration is within 1 % of the exact-chord pointwise optimum
(tests/references.py, computed without the planner).
"""

from __future__ import annotations

import numpy as np
import pytest
from interp_helpers import TOL, VMAX, T, circle_curve, random_waypoints, true_chord_errors
from references import optimum

from nurbscli.curve import fit_waypoints
from nurbscli.plan import (
    DEFAULT_PLANNER,
    Limits,
    build_grid,
    chord_limit,
    chord_speed_limit,
    grid_spacing,
    interpolate_lookahead,
)

LIMITS = Limits(period=T, tol=TOL, vmax=VMAX)


def noisy30(seed: int = 0) -> np.ndarray:
    """30 points on one period of a sine (0.3 m long, 50 mm amplitude), each
    coordinate with N(0, 0.5 mm) noise: a noisy taught path."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 0.3, 30)
    clean = np.c_[x, 0.05 * np.sin(2 * np.pi * x / 0.3), np.zeros(30)]
    return clean + rng.normal(scale=0.5e-3, size=(30, 3))


@pytest.mark.parametrize("radius", [0.006, 0.012, 0.03])
def test_on_a_circle_it_is_the_circle_relation(radius):
    curve = circle_curve(radius)
    grid = build_grid(curve, grid_spacing(curve.length, LIMITS))
    fine, v = chord_limit(grid, LIMITS)
    # the grid is refined where the chord binds, its old nodes kept
    assert len(fine.s) > len(grid.s) and np.isin(grid.s, fine.s).all()
    tol = TOL * (1 - DEFAULT_PLANNER.chord_tol_margin)
    circle = chord_speed_limit(np.array([1.0 / radius]), tol, T)[0]
    assert circle < VMAX
    # within the 1e-4 by which a step at tol is lowered, and the search's precision
    np.testing.assert_allclose(v, circle, rtol=3e-4)


def test_where_no_step_reaches_tol_the_chord_does_not_bind():
    curve = circle_curve(0.5)  # a step of vmax*T misses the circle by 0.25 um
    grid = build_grid(curve, grid_spacing(curve.length, LIMITS))
    fine, v = chord_limit(grid, LIMITS)
    assert fine is grid and np.isinf(v).all()


@pytest.mark.parametrize(
    "points",
    [noisy30(0), noisy30(1), random_waypoints(7, 6), random_waypoints(11, 7, max_turn_deg=100.0)],
    ids=["noisy30-0", "noisy30-1", "random-7", "random-11"],
)
def test_true_chord_error_and_the_exact_chord_optimum(points):
    curve = fit_waypoints(points).curve
    sp = interpolate_lookahead(curve, LIMITS).setpoints
    assert sp.chord_error.max() <= TOL
    assert true_chord_errors(curve, sp.u).max() <= TOL * (1 + 1e-6)
    best = optimum(curve, tol=TOL, period=T, vmax=VMAX)
    assert sp.t[-1] <= max(1.01 * best, best + T), (sp.t[-1], best)
