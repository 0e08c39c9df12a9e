"""The orientation's summary figures accumulated over chunks of setpoints.

:func:`nurbscli.job.orientation_stage.orientation_summary` and
``orientation_masks`` read the whole run's quaternions; here the same
figures come from consecutive windows (each chunk with the last rows of the
one before, :class:`nurbscli.job.summary_stream.Windows`): the largest
finite-difference angular speed and scheduled omega, the largest IK
orientation residual, and where wmax and alphamax bind (a row's alphamax
mask needs the row after it, so it lags one row behind until the end).
"""

from __future__ import annotations

import numpy as np

from nurbscli.constants import BIND_FRACTION
from nurbscli.plan.angular_limits import fd_rates


def angular_names(angular) -> list[str]:
    """The binding masks the angular limits add ([] without an orientation's limits)."""
    if angular is None:
        return []
    return [k for k in ("wmax", "alphamax") if getattr(angular, k) is not None]


class OrientationFigures:
    """The orientation part of the summary, fed window by window.

    ``runs`` maps the angular limits' names to the
    :class:`~nurbscli.job.summary_stream.MaskRuns` they fill.
    """

    def __init__(self, angular, period: float, runs: dict) -> None:
        self.angular, self.period, self.runs = angular, period, runs
        self.fd = 0.0
        self.omega = -np.inf
        self.residual = 0.0
        self.a_done = 0

    def add(self, window, skip: int, first: int, residual: float) -> None:
        """A window of rows from row index ``first``, its first ``skip`` seen before."""
        speed, accel = fd_rates(window.quat, self.period)
        self.fd = max(self.fd, float(speed.max(initial=0.0)))
        new = window.omega[skip:]
        if len(new):
            self.omega = max(self.omega, float(new.max()))
        self.residual = max(self.residual, residual)
        self._masks(speed, accel, skip, first, final=False)

    def finish(self, tail, first: int) -> None:
        """The last rows' alphamax mask (``tail``: the last window's last rows from ``first``)."""
        if tail is not None and tail.quat is not None:
            speed, accel = fd_rates(tail.quat, self.period)
            self._masks(speed, accel, tail.count, first, final=True)

    def _masks(self, speed, accel, skip: int, first: int, final: bool) -> None:
        near = 1.0 - BIND_FRACTION
        n = len(speed) + 1
        if "wmax" in self.runs:
            v = np.concatenate([[False], speed >= near * self.angular.wmax])
            self.runs["wmax"].add(v[skip:])
        if "alphamax" in self.runs:
            a = np.concatenate([[False], accel >= near * self.angular.alphamax, [False]])[:n]
            end = n if final else n - 1
            a = a[self.a_done - first : end]
            self.runs["alphamax"].add(a)
            self.a_done += len(a)

    def keys(self, paths, robot) -> dict:
        """The summary's orientation keys (formats-2 section 10)."""
        residual = None
        if robot is not None:
            on_grid = max(getattr(p, "orientation_residual", 0.0) for p in paths)
            residual = float(max(on_grid, self.residual))
        return {
            "max_orientation_residual": residual,
            "max_omega": max(self.omega, self.fd),
            "fd_omega_max": self.fd,
        }
