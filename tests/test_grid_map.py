"""The planning grid's s -> u map: the quintic Hermite where it is exact, the
curve's arc length inverted exactly where it is not (issue 11/16's speed:
intervals are split until the quintic serves, not bisected per sample)."""

from __future__ import annotations

import numpy as np

from nurbscli.curve import fit_waypoints, gauss_arc_lengths
from nurbscli.plan import Limits, build_grid, grid_spacing

LIMITS = Limits(period=2e-3, tol=2e-6, vmax=0.5, amax=5.0)


def _wiggly_curve(length: float = 100.0):
    """A 3-D curve of sharply varying curvature (near-cusps among its 501 waypoints)."""
    t = np.linspace(0.0, 1.0, 501)
    base = np.c_[
        np.sin(2 * np.pi * 9 * t) + 0.3 * np.sin(2 * np.pi * 23 * t),
        np.cos(2 * np.pi * 10 * t),
        0.4 * np.sin(2 * np.pi * 3 * t),
    ]
    scale = length / np.sum(np.linalg.norm(np.diff(base, axis=0), axis=1))
    return fit_waypoints(base * scale).curve


def test_the_map_is_exact_on_every_interval_and_only_round_off_is_inverted():
    """Every interval the quintic serves meets the exact arc at its midpoint
    within 1e-8 of its length; the intervals inverted exactly are only
    sub-micron ones next to near-cusps (too short for a split to show a
    truncation error), never grid-sized ones that halving mends."""
    curve = _wiggly_curve()
    grid = build_grid(curve, grid_spacing(curve.length, LIMITS))
    h = np.diff(grid.s)
    flagged = np.zeros(len(h), bool) if grid.singular is None else grid.singular
    # each interval's arc from its left node to the map's midpoint
    u_mid = grid.param_at(grid.s[:-1] + 0.5 * h)
    miss = np.abs(gauss_arc_lengths(curve, grid.u[:-1], u_mid) - 0.5 * h)
    served = ~flagged
    assert np.all(miss[served] <= 1e-8 * h[served] + 1e-14)
    # the exactly inverted ones: their arc too, and all of them round-off sized
    assert miss[flagged].max(initial=0.0) <= 1e-14
    # (without the splits 36 of them were grid-sized, 7 mm)
    assert h[flagged].max(initial=0.0) < 1e-6
