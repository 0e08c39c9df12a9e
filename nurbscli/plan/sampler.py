"""From a planned s(t) to servo setpoints: the period lock, u(s) and the true chord errors."""

from __future__ import annotations

import numpy as np

from nurbscli.curve.chord import chord_errors
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives
from nurbscli.plan.grid import PathGrid
from nurbscli.plan.limits import Limits
from nurbscli.plan.profile import Profile
from nurbscli.plan.setpoints import Setpoints


def difference_rate(values: np.ndarray, period: float) -> np.ndarray:
    """(v_k - v_{k-1})/T, 0 on the first row: without a jerk limit the planned
    acceleration steps, and this is the jerk the servo sees."""
    return np.concatenate([[0.0], np.diff(values) / period])


def sample_profile(
    curve: NurbsCurve, grid: PathGrid, profile: Profile, limits: Limits
) -> tuple[Setpoints, float]:
    """Period-locked samples: time is stretched by lam >= 1 so the end lands on k*T.

    Returns the setpoints (t = k*T; the first row at the curve's start, the
    last exactly at its end) and lam.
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
    sp = Setpoints(
        t=t,
        u=u,
        s=pos,
        xyz=xyz,
        feed=feed,
        accel=acc / lam**2,
        accel_normal=feed**2 * curvature_from_derivatives(d1, d2),
        jerk=jerk / lam**3 if profile.tj > 0 else difference_rate(acc / lam**2, T),
        chord_error=chord_errors(curve, u, xyz, d1),
    )
    return sp, lam
