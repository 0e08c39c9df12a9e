"""Independent references for the approach move: the minimum time of a
rest-to-rest jerk-limited move by search, and of the synchronized joint-space line."""

from __future__ import annotations

import numpy as np


def brute_force_rest_to_rest(h, vmax, amax, jmax, n=200_001):
    """Minimum time of a rest-to-rest move over h under vmax, amax, jmax, by
    search over the peak acceleration a: with a reached (a = J tj) and a peak
    speed v >= a^2 / J, the move takes h/v + v/a + a/J, which needs
    v (v/a + a/J) <= h (the speeding up and slowing down fit in h); for each
    a the best v is sqrt(h a) clipped into what is allowed."""
    a = np.linspace(amax / n, amax, n)
    lo = a * a / jmax
    fit = 0.5 * (-a * a / jmax + np.sqrt((a * a / jmax) ** 2 + 4.0 * h * a))  # v (v/a + a/J) = h
    hi = np.minimum(vmax, fit)
    v = np.clip(np.sqrt(h * a), lo, hi)
    ok = lo <= hi * (1 + 1e-12)
    return float(np.where(ok, h / v + v / a + a / jmax, np.inf).min())


def synchronized_optimum(q0, q1, vmax, amax, jmax):
    """The time-optimal move along the joint-space line q0 -> q1: on sigma in
    [0, 1] joint j bounds sigma's derivatives by its limits over |q1_j - q0_j|."""
    d = np.abs(np.asarray(q1) - np.asarray(q0))
    m = d > 0
    return brute_force_rest_to_rest(
        1.0, (vmax[m] / d[m]).min(), (amax[m] / d[m]).min(), (jmax[m] / d[m]).min()
    )
