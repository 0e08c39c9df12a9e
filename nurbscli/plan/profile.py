"""The acceleration-limited feed profile in time: constant acceleration per interval.

The jerk-limited profiles (nurbscli.plan.jerk: JerkProfile, DoubleSProfile) have
the same interface: ``duration``, ``evaluate(t)`` -> (s, v, a, jerk) and
``jerk_limited``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.lookup import interval_index
from nurbscli.errors import InfeasibleError


@dataclass(frozen=True, kw_only=True, eq=False)
class Profile:
    """s(t) with piecewise-constant acceleration.

    Attributes
    ----------
    tau : (M,) [s]  node times of the raw profile
    s, v : (M,)     node positions [m] and speeds [m/s]
    acc : (M-1,)    constant acceleration on each interval [m/s^2]
    """

    tau: np.ndarray
    s: np.ndarray
    v: np.ndarray
    acc: np.ndarray

    # the acceleration steps at nodes: the servo's jerk is the samples' own difference
    jerk_limited = False

    @property
    def duration(self) -> float:
        return float(self.tau[-1])

    def _locate(self, t: np.ndarray) -> tuple:
        """Per time: interval index j, time into it (clamped to the profile),
        'inside' mask, and the interval's start position, speed and acceleration."""
        tau = self.tau
        j = np.clip(interval_index(tau, t) - 1, 0, len(self.acc) - 1)
        dt = np.clip(t, 0.0, tau[-1]) - tau[j]
        return j, dt, (t >= 0.0) & (t <= tau[-1]), self.s[j], self.v[j], self.acc[j]

    def _raw(self, t: np.ndarray, where=None):
        """Raw position, speed and acceleration at times t (at rest outside)."""
        _, dt, inside, s, v, a = self._locate(t) if where is None else where
        pos = s + dt * (v + 0.5 * a * dt)
        vel = v + a * dt
        return pos, np.where(inside, vel, 0.0), np.where(inside, a, 0.0)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s [m], v [m/s], a [m/s^2], jerk [m/s^3] (0: the acceleration steps) at times t, (N,) each."""
        t = np.asarray(t, dtype=float)
        pos, vel, a = self._raw(t, self._locate(t))
        return pos, vel, a, np.zeros_like(t)


def profile_from_speed(grid_s: np.ndarray, b: np.ndarray) -> Profile:
    """Node times of a phase-plane profile with constant acceleration per interval."""
    v = np.sqrt(np.maximum(b, 0.0))
    h = np.diff(grid_s)
    vsum = v[:-1] + v[1:]
    if np.any(vsum <= 0):
        k = int(np.flatnonzero(vsum <= 0)[0])
        raise InfeasibleError(
            f"the feed falls to zero at s = {grid_s[k] * 1e3:.3f} mm",
            expected="a path the limits allow to traverse",
        )
    dt = 2.0 * h / vsum
    tau = np.concatenate([[0.0], np.cumsum(dt)])
    acc = (v[1:] - v[:-1]) / dt
    return Profile(tau=tau, s=grid_s, v=v, acc=acc)
