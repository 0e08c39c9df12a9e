"""Feed profiles in time: piecewise-constant acceleration, optionally jerk-filtered.

Jerk is limited by a moving-average filter of length Tj on the velocity of
the acceleration-limited profile (Biagiotti & Melchiorri, FIR trajectory
filters): the filtered jerk is (a(t) - a(t - Tj))/Tj, so choosing
Tj >= max|a(t) - a(t - Tj)|/jmax bounds it, and on a straight line the
result is exactly the 7-phase S-curve. The filtered speed at a position is
an average of raw speeds within v*Tj of it, so planning the raw profile
under speed limits eroded (and curvature dilated) by that reach keeps the
averaged profile under the true limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nurbscli.curve.lookup import interval_index
from nurbscli.errors import InfeasibleError


@dataclass(frozen=True, kw_only=True, eq=False)
class Profile:
    """s(t) with piecewise-constant acceleration, optionally moving-averaged.

    Attributes
    ----------
    tau : (M,) [s]  node times of the raw profile
    s, v : (M,)     node positions [m] and speeds [m/s]
    acc : (M-1,)    constant acceleration on each interval [m/s^2]
    tj : float [s]  moving-average length (0: no jerk filter)
    """

    tau: np.ndarray
    s: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    tj: float = 0.0

    @property
    def duration(self) -> float:
        return float(self.tau[-1]) + self.tj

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

    @cached_property
    def _integral_table(self) -> tuple[np.ndarray, np.ndarray]:
        """The running integral of the raw s at the nodes as a double-double (hi, lo).

        It grows to about L*duration, and the filtered position is a
        difference of two such values divided by Tj, so plain float64 would
        lose ~1e-8 m; the exact rounding error of each step of the running
        sum (TwoSum) is accumulated separately instead of using longdouble,
        which is float64 on some platforms.
        """
        dt = np.diff(self.tau)
        pieces = dt * (self.s[:-1] + dt * (0.5 * self.v[:-1] + dt * self.acc / 6.0))
        hi = np.add.accumulate(np.concatenate([[0.0], pieces]))
        before, after = hi[:-1], hi[1:]
        back = after - before
        err = (before - (after - back)) + (pieces - back)
        return hi, np.concatenate([[0.0], np.cumsum(err)])

    def _integral(self, t: np.ndarray, where) -> tuple[np.ndarray, np.ndarray]:
        """The integral of the raw s from 0 to t (s = 0 before, = L after), as
        a large part and a small one whose sum is the value."""
        j, dt, _, s, v, a = where
        hi, lo = self._integral_table
        part = dt * (s + dt * (0.5 * v + dt * (a / 6.0)))
        small = lo[j] + part + np.maximum(t - self.tau[-1], 0.0) * self.s[-1]
        before = t <= 0.0
        return np.where(before, 0.0, hi[j]), np.where(before, 0.0, small)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s [m], v [m/s], a [m/s^2], jerk [m/s^3] at times t, (N,) each."""
        t = np.asarray(t, dtype=float)
        w1 = self._locate(t)
        if self.tj <= 0.0:
            pos, vel, a = self._raw(t, w1)
            return pos, vel, a, np.zeros_like(t)
        tj = self.tj
        t0 = t - tj
        w0 = self._locate(t0)
        big1, small1 = self._integral(t, w1)
        big0, small0 = self._integral(t0, w0)
        pos = ((big1 - big0) + (small1 - small0)) / tj
        p1, v1, a1 = self._raw(t, w1)
        p0, v0, a0 = self._raw(t0, w0)
        p0 = np.where(t0 < 0.0, 0.0, p0)
        return pos, (p1 - p0) / tj, (v1 - v0) / tj, (a1 - a0) / tj


def profile_from_speed(grid_s: np.ndarray, b: np.ndarray, tj: float = 0.0) -> Profile:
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
    return Profile(tau=tau, s=grid_s, v=v, acc=acc, tj=tj)


def rest_to_rest_caps(length: float, vmax: float, amax: float, jmax: float) -> tuple[float, float]:
    """Peak speed [m/s] and acceleration [m/s^2] of the time-optimal jerk-limited
    rest-to-rest move along a line of this length (Biagiotti & Melchiorri,
    Trajectory Planning for Automatic Machines and Robots, sec. 3.4, with
    v0 = v1 = 0).

    A move too short to reach vmax, or amax under the jerk limit, is fastest
    with lower peaks; planning the raw profile under these caps and filtering
    it with Tj = a_peak/jmax gives exactly that double-S profile on a line.
    """
    if vmax * jmax >= amax * amax:
        tj, ta = amax / jmax, amax / jmax + vmax / amax
    else:  # amax is never reached on the way to vmax
        tj = math.sqrt(vmax / jmax)
        ta = 2.0 * tj
    if length / vmax - ta >= 0.0:  # vmax is reached
        return vmax, jmax * tj
    tj = amax / jmax
    ta = (amax * amax / jmax + math.sqrt(amax**4 / jmax**2 + 4.0 * amax * length)) / (2.0 * amax)
    if ta >= 2.0 * tj:  # amax is reached, vmax is not
        return (ta - tj) * amax, amax
    tj = (length / (2.0 * jmax)) ** (1.0 / 3.0)  # neither: four jerk phases
    return jmax * tj * tj, jmax * tj


def accel_jump(profile: Profile, tj: float) -> float:
    """max over t of |a(t) - a(t - tj)| for the raw piecewise-constant acceleration."""
    tau = profile.tau
    eps = 1e-12 * max(float(tau[-1]), 1.0)
    probes = np.concatenate([tau + eps, tau + tj + eps])
    _, _, a1 = profile._raw(probes)
    _, _, a0 = profile._raw(probes - tj)
    return float(np.max(np.abs(a1 - a0)))
