"""From a planned s(t) to servo setpoints: the period lock, u(s) and the true chord errors."""

from __future__ import annotations

import numpy as np

from nurbscli.curve.chord import chord_errors
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives
from nurbscli.plan.grid import PathGrid
from nurbscli.plan.limits import Limits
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
    T = limits.period
    duration = profile.duration
    n = max(int(np.ceil(duration / T - 1e-9)), 1)
    lam = n * T / duration
    t = np.arange(n + 1) * T
    # profile time; the last sample is the profile's end exactly (t/lam can
    # land an ulp past it, where the profile is at rest)
    tp = np.minimum(t / lam, duration)
    tp[-1] = duration
    pos, vel, acc, jerk = profile.evaluate(tp)
    pos = np.clip(pos, 0.0, grid.length)
    pos[0], pos[-1] = 0.0, grid.length
    pos = np.maximum.accumulate(pos)
    u = grid.param_at(pos)
    u[0], u[-1] = grid.u[0], grid.u[-1]
    xyz, d1, d2 = curve.derivatives(u, 2)
    feed = vel / lam
    accel = acc / lam**2
    for end, row in zip(stops, (0, -1), strict=True):
        if end:
            feed[row], accel[row] = 0.0, 0.0
    sp = Setpoints(
        t=t,
        u=u,
        s=pos,
        xyz=xyz,
        feed=feed,
        accel=accel,
        accel_normal=_normal_acceleration(feed, curvature_from_derivatives(d1, d2)),
        jerk=jerk / lam**3 if profile.jerk_limited else difference_rate(accel, T),
        chord_error=chord_errors(curve, u, xyz, d1),
    )
    return sp, lam
