"""From a planned s(t) to servo setpoints: the period lock, u(s) and the true chord errors."""

from __future__ import annotations

import numpy as np

from nurbscli.curve.chord import chord_errors
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives
from nurbscli.plan.limits import Limits
from nurbscli.plan.path_grid import PathGrid
from nurbscli.plan.setpoints import Setpoints


def difference_rate(values: np.ndarray, period: float) -> np.ndarray:
    """(v_k - v_{k-1})/T, 0 on the first row: without a jerk limit the planned
    acceleration steps, and this is the jerk the servo sees."""
    return np.concatenate([[0.0], np.diff(values) / period])


def _normal_acceleration(feed: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    """v^2 kappa, 0 at rest (where a cusp's curvature is not finite)."""
    with np.errstate(invalid="ignore", over="ignore"):
        return np.where(feed == 0.0, 0.0, feed**2 * kappa)


def sample_profile(
    curve: NurbsCurve,
    grid: PathGrid,
    profile,
    limits: Limits,
    stops: tuple[bool, bool] = (False, False),
) -> tuple[Setpoints, float]:
    """Period-locked samples: time is stretched by lam >= 1 so the end lands on k*T.

    Returns the setpoints (t = k*T; the first row at the curve's start, the
    last exactly at its end) and lam. ``profile`` is any time profile of
    the planner (Profile, DoubleSProfile, JerkProfile): ``duration``, ``evaluate``
    (s, v, a, jerk at times) and ``jerk_limited``. At a stop end (``stops``) the feed is
    0: without an acceleration bound the profile runs to the end at speed,
    and the feed steps to 0 on the stop's row (its acceleration written 0,
    a step not being one).
    """
    n, lam = period_lock(profile.duration, limits.period)
    sp, _ = sample_rows(curve, grid, profile, limits, stops, (0, n + 1))
    return sp, lam


def period_lock(duration: float, period: float) -> tuple[int, float]:
    """The periods n of a profile of ``duration`` [s] and its stretch lam >= 1 (n T = lam duration)."""
    n = max(int(np.ceil(duration / period - 1e-9)), 1)
    return n, n * period / duration


def sample_rows(
    curve: NurbsCurve,
    grid: PathGrid,
    profile,
    limits: Limits,
    stops: tuple[bool, bool],
    rows: tuple[int, int],
    floor: float = 0.0,
) -> tuple[Setpoints, np.ndarray]:
    """Rows lo..hi-1 of :func:`sample_profile`'s setpoints, bit for bit.

    ``floor`` [m] is the running maximum of s at row lo-1 (the samples'
    s is made non-decreasing over the whole run); the chord error of row lo
    is its segment's from row lo-1 (0 on row 0). Returns the setpoints and
    the running maximum of s at every row, (hi-lo,) [m].
    """
    T = limits.period
    duration = profile.duration
    n, lam = period_lock(duration, T)
    lo, hi = rows
    first = max(lo - 1, 0)  # one row before, for the chord error of row lo
    k = np.arange(first, hi)
    t = k * T
    # profile time; the last sample is the profile's end exactly (t/lam can
    # land an ulp past it, where the profile is at rest)
    tp = np.minimum(t / lam, duration)
    tp[k == n] = duration
    pos, vel, acc, jerk = profile.evaluate(tp)
    pos = np.clip(pos, 0.0, grid.length)
    pos[k == 0], pos[k == n] = 0.0, grid.length
    if first < lo:
        pos[0] = floor
    pos = np.maximum.accumulate(pos)
    u = grid.param_at(pos)
    u[k == 0], u[k == n] = grid.u[0], grid.u[-1]
    xyz, d1, d2 = curve.derivatives(u, 2)
    feed = vel / lam
    accel = acc / lam**2
    for end, row in zip(stops, (0, n), strict=True):
        if end:
            feed[k == row], accel[k == row] = 0.0, 0.0
    if profile.jerk_limited:
        jerk = jerk / lam**3
    else:
        jerk = difference_rate(accel, T)
    keep = slice(lo - first, None)
    chord = chord_errors(curve, u, xyz, d1)
    if first < lo:
        chord[0] = 0.0
    sp = Setpoints(
        t=t[keep],
        u=u[keep],
        s=pos[keep],
        xyz=xyz[keep],
        feed=feed[keep],
        accel=accel[keep],
        accel_normal=_normal_acceleration(feed, curvature_from_derivatives(d1, d2))[keep],
        jerk=jerk[keep],
        chord_error=chord[keep],
    )
    return sp, pos[keep]
