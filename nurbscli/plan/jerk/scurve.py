"""The analytic rest-to-rest double-S (7-phase) move on a line, and the rest piece.

Biagiotti & Melchiorri, Trajectory Planning for Automatic Machines and
Robots, sec. 3.4 (v0 = v1 = 0, symmetric limits): the time-optimal move of
a length L under |v| <= vmax, |a| <= amax, |j| <= jmax. It is the optimum of
a relaxation of every piece (the tangential limits only), so where it meets
all of a piece's limits it is that piece's plan (:class:`DoubleSProfile`); and it
sets the caps of the constant-jerk piece that starts (stops) every piece of
the sequential-LP plan at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def double_s_phases(length: float, vmax: float, amax: float, jmax: float):
    """(tj, ta, tv): jerk-phase, acceleration-phase and cruise durations [s]
    of the time-optimal rest-to-rest double-S over ``length`` [m].

    Three regimes: vmax reached (tv >= 0); amax reached but not vmax (the
    acceleration phase from the quadratic); neither (four jerk phases,
    tj = (L/(2 jmax))^(1/3)). ta >= 2 tj is the acceleration phase with its
    two jerk phases; the move lasts 2 ta + tv.
    """
    if length <= 0.0:
        return 0.0, 0.0, 0.0
    if vmax * jmax >= amax * amax:
        tj, ta = amax / jmax, amax / jmax + vmax / amax
    else:  # amax is never reached on the way to vmax
        tj = math.sqrt(vmax / jmax)
        ta = 2.0 * tj
    tv = length / vmax - ta
    if tv >= 0.0:
        return tj, ta, tv
    tj = amax / jmax
    ta = (amax * amax / jmax + math.sqrt(amax**4 / jmax**2 + 4.0 * amax * length)) / (2.0 * amax)
    if ta >= 2.0 * tj:
        return tj, ta, 0.0
    tj = (length / (2.0 * jmax)) ** (1.0 / 3.0)
    return tj, 2.0 * tj, 0.0


def double_s_duration(length: float, vmax: float, amax: float, jmax: float) -> float:
    """Duration [s] of the time-optimal jerk-limited rest-to-rest move of ``length`` [m]."""
    _, ta, tv = double_s_phases(length, vmax, amax, jmax)
    return 2.0 * ta + tv


def first_switch_time(length: float, amax: float, jmax: float) -> float:
    """Lower bound [s] on how long the optimum keeps full jerk after a rest node.

    The first switch of a rest-to-rest double-S comes at Tj = amax/jmax, or
    earlier on a move too short for amax, Tj = (L/(2*jmax))^(1/3); on a curve
    the piece length L still bounds it (a longer jerk phase would overrun).
    """
    return min(amax / jmax, (max(length, 0.0) / (2.0 * jmax)) ** (1.0 / 3.0))


def rest_piece_accel_cap(h, jerk_cap):
    """Largest acceleration [m/s^2] at the end of a constant-jerk piece of length h from rest.

    From rest with jerk j: s = j t^3/6, v = j t^2/2, a = j t, so at s = h
    x = v^2 = 1.5*h*a (the LP's linear equation) and j = a^2/(2 v); j <= J is
    a <= (2 J)^(2/3) (1.5 h)^(1/3).
    """
    return (2.0 * jerk_cap) ** (2.0 / 3.0) * (1.5 * h) ** (1.0 / 3.0)


@dataclass(frozen=True, kw_only=True, eq=False)
class DoubleSProfile:
    """The double-S move as a time profile: s(t) piecewise cubic over its seven phases.

    Attributes
    ----------
    length : float [m]
    jmax : float [m/s^3]
    tj, ta, tv : float [s] the phase durations of :func:`double_s_phases`
    """

    length: float
    jmax: float
    tj: float
    ta: float
    tv: float

    # the acceleration is continuous: the jerk column is the profile's own
    jerk_limited = True

    @classmethod
    def of(cls, length: float, vmax: float, amax: float, jmax: float) -> DoubleSProfile:
        tj, ta, tv = double_s_phases(length, vmax, amax, jmax)
        return cls(length=length, jmax=jmax, tj=tj, ta=ta, tv=tv)

    @property
    def duration(self) -> float:
        return 2.0 * self.ta + self.tv

    def _accelerating(self, t: np.ndarray):
        """(s, v, a, jerk) of the acceleration phase, 0 <= t <= ta, each (N,)."""
        j, tj, ta = self.jmax, self.tj, self.ta
        a_lim = j * tj  # the phase's peak acceleration
        t1 = np.minimum(t, tj)  # rising jerk
        t2 = np.clip(t - tj, 0.0, ta - 2.0 * tj)  # constant acceleration
        t3 = np.clip(t - (ta - tj), 0.0, tj)  # falling jerk
        v1 = 0.5 * j * tj * tj
        s = j * t1**3 / 6.0
        v = 0.5 * j * t1 * t1
        s = s + np.where(t > tj, v1 * t2 + 0.5 * a_lim * t2 * t2, 0.0)
        v = v + np.where(t > tj, a_lim * t2, 0.0)
        v2 = v1 + a_lim * (ta - 2.0 * tj)
        s = s + np.where(t > ta - tj, v2 * t3 + 0.5 * a_lim * t3 * t3 - j * t3**3 / 6.0, 0.0)
        v = v + np.where(t > ta - tj, a_lim * t3 - 0.5 * j * t3 * t3, 0.0)
        a = np.where(t <= tj, j * t1, np.where(t <= ta - tj, a_lim, a_lim - j * t3))
        jerk = np.where(t < tj, j, np.where(t < ta - tj, 0.0, -j))
        return s, v, a, np.where(t >= ta, 0.0, jerk)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s [m], v [m/s], a [m/s^2], jerk [m/s^3] at times t, (N,) each (clamped
        to [0, duration]); the braking half mirrors the acceleration half."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        ta = self.ta
        s_a, v_top, _, _ = (float(q[0]) for q in self._accelerating(np.array([ta])))
        first = t <= ta
        back = np.where(first, 0.0, np.maximum(self.duration - t, 0.0))
        s1, v1, a1, j1 = self._accelerating(np.where(first, t, 0.0))
        s2, v2, a2, j2 = self._accelerating(np.minimum(back, ta))
        cruise = ~first & (back > ta)
        s = np.where(first, s1, np.where(cruise, s_a + v_top * (t - ta), self.length - s2))
        v = np.where(first, v1, np.where(cruise, v_top, v2))
        a = np.where(first, a1, np.where(cruise, 0.0, -a2))
        jerk = np.where(first, j1, np.where(cruise, 0.0, j2))
        return np.minimum(s, self.length), v, a, jerk
