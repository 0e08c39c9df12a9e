"""Rest-to-rest reorientation at a stop: the timing of a turn about a fixed axis.

Where the orientation changes at a stop (merged waypoints with different
orientations, or the tangent frame's jump at a corner stop), the tool
holds its position and turns from the arriving to the departing
orientation about the fixed axis of their relative rotation (the
geodesic). Its angle theta(t) is the time-optimal rest-to-rest trapezoid
under a speed W and an acceleration A (a triangle when the angle is too
short to reach W), stretched uniformly in time to end on a whole number
of servo periods (period lock): every rate stays within its limit and the
last setpoint lands exactly on the angle.

The trapezoid is chosen over a jerk-limited S-curve: the path's ``jmax``
is a tangential jerk and means nothing for a turn in place; the angular
acceleration steps at the profile's phase changes, as the feed's does
without ``jmax``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nurbscli.errors import InputError

DEFAULT_WMAX = math.radians(90.0)
"""[rad/s] the turn's angular speed limit when neither ``wmax`` nor the
robot's joints give one."""

DEFAULT_ALPHAMAX = math.radians(360.0)
"""[rad/s^2] the turn's angular acceleration limit when neither
``alphamax`` nor the robot's joints give one."""

# Whole periods, but not for round-off (as the dwells).
_PERIOD_ROUNDING = 1e-9


@dataclass(frozen=True, kw_only=True, eq=False)
class TurnProfile:
    """theta(t) of a rest-to-rest turn on the servo's periods.

    Attributes
    ----------
    theta : (N+1,) [rad] the angle turned at t = k T, 0 first, the angle last (exactly)
    rate : (N+1,) [rad/s] theta', 0 at both ends
    accel : (N+1,) [rad/s^2] theta'' (the one-sided value at a phase change)
    period : float [s]
    """

    theta: np.ndarray
    rate: np.ndarray
    accel: np.ndarray
    period: float

    def __post_init__(self) -> None:
        n = len(self.theta)
        if n < 2 or len(self.rate) != n or len(self.accel) != n:
            raise InputError(
                f"a turn profile with {n} angles, {len(self.rate)} rates, {len(self.accel)} accels",
                expected="at least 2 of each, as many rates and accels as angles",
            )

    @property
    def periods(self) -> int:
        return len(self.theta) - 1

    @property
    def duration(self) -> float:
        """[s] N T."""
        return self.periods * self.period


def trapezoid_time(angle: float, wmax: float, alphamax: float) -> float:
    """[s] the shortest rest-to-rest time over ``angle`` [rad] under wmax, alphamax."""
    if angle * alphamax <= wmax * wmax:
        return 2.0 * math.sqrt(angle / alphamax)
    return angle / wmax + wmax / alphamax


def rest_to_rest(angle: float, wmax: float, alphamax: float, period: float) -> TurnProfile:
    """The time-optimal rest-to-rest turn over ``angle`` [rad] under ``wmax``
    [rad/s] and ``alphamax`` [rad/s^2], period-locked to ``period`` [s]."""
    for name, value in (("angle", angle), ("wmax", wmax), ("alphamax", alphamax)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"{{{name}}} is {value!r}", expected="a value > 0", fields=name)
    tmin = trapezoid_time(angle, wmax, alphamax)
    n = max(1, math.ceil(tmin / period - _PERIOD_ROUNDING))
    stretch = n * period / tmin  # >= 1: every rate within its limit
    t = np.arange(n + 1) * (period / stretch)  # on the unstretched profile's clock
    ta = min(wmax / alphamax, 0.5 * tmin)  # acceleration phase
    w = alphamax * ta  # the top speed reached
    up = t < ta
    down = t > tmin - ta
    rem = np.clip(tmin - t, 0.0, None)
    theta = np.where(up, 0.5 * alphamax * t**2, alphamax * ta * (t - 0.5 * ta))
    theta = np.where(down, angle - 0.5 * alphamax * rem**2, theta)
    rate = np.where(up, alphamax * t, np.where(down, alphamax * rem, w))
    accel = np.where(up, alphamax, np.where(down, -alphamax, 0.0))
    theta[0], theta[-1] = 0.0, angle
    rate[0] = rate[-1] = 0.0
    return TurnProfile(
        theta=theta, rate=rate / stretch, accel=accel / stretch**2, period=float(period)
    )
