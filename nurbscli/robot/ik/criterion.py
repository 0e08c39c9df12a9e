"""The IK criterion: range-normalized distance from home plus a limit barrier.

    f(q) = 1/2 sum_j ((q_j - home_j) / r_j)^2
           + mu sum_j [ beta((q_j - lo_j) / r_j) + beta((hi_j - q_j) / r_j) ]

with r_j = hi_j - lo_j, mu = IKSettings.barrier_weight, m = IKSettings.barrier_margin and
beta(d) = (m - d)^4 / (m^3 d) for d < m, 0 otherwise (see :mod:`nurbscli.robot.ik`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.model import Robot


@dataclass(frozen=True, kw_only=True, eq=False)
class Criterion:
    """The IK criterion of a robot (see the module docstring).

    Attributes
    ----------
    home, lo, hi, r : (n,) [rad or m] home, limits and range hi - lo
    mu : float, barrier weight
    margin : float, barrier margin as a fraction of the range
    reach : float [m], the robot's length scale (for relative tests)
    """

    home: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    r: np.ndarray
    mu: float
    margin: float
    reach: float

    @classmethod
    def of(cls, robot: Robot, settings: IKSettings | None = None) -> Criterion:
        """The criterion of ``robot`` (barrier margin and weight from ``settings``)."""
        settings = IKSettings() if settings is None else settings
        lo, hi = robot.lower, robot.upper
        return cls(
            home=np.asarray(robot.home, dtype=float),
            lo=lo,
            hi=hi,
            r=hi - lo,
            mu=settings.barrier_weight,
            margin=settings.barrier_margin,
            reach=robot.reach_bound,
        )

    def value(self, q: np.ndarray) -> np.ndarray:
        """f(q) for q of shape (N, n); returns (N,) (inf outside the limits)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        f = 0.5 * np.sum(((q - self.home) / self.r) ** 2, axis=1)
        for d in ((q - self.lo) / self.r, (self.hi - q) / self.r):
            with np.errstate(divide="ignore", invalid="ignore"):
                u = np.maximum(self.margin - d, 0.0)
                b = np.where(d > 0, u**4 / (self.margin**3 * np.where(d > 0, d, 1.0)), np.inf)
            f = f + self.mu * np.sum(b, axis=1)
        return f

    def terms(self, qc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gradient and (diagonal) Hessian of f at component-major qc (n, N)."""
        inv_r = (1.0 / self.r)[:, None]
        w2 = inv_r * inv_r
        g = (qc - self.home[:, None]) * w2
        hd = np.repeat(w2, qc.shape[1], axis=1)
        if qc.shape[1] == 0:
            return g, hd
        m = self.margin
        # Only the joints that come within the margin somewhere need the barrier.
        with np.errstate(invalid="ignore"):
            low = (qc.min(axis=1) - self.lo) * inv_r[:, 0] < m
            high = (self.hi - qc.max(axis=1)) * inv_r[:, 0] < m
        for side, sign in ((low, 1.0), (high, -1.0)):
            if not side.any():
                continue
            rows = np.nonzero(side)[0]
            qr, ir = qc[rows], inv_r[rows]
            d = (qr - self.lo[rows, None]) * ir if sign > 0 else (self.hi[rows, None] - qr) * ir
            near = d < m
            dd = np.maximum(d[near], 1e-100)
            u = m - dd
            u2 = u * u
            b1 = -u2 * u * (4.0 * dd + u) / (m**3 * dd * dd)
            b2 = (12.0 * u2 / dd + 8.0 * u2 * u / (dd * dd) + 2.0 * u2 * u2 / (dd * dd * dd)) / m**3
            irn = np.broadcast_to(1.0 / self.r[rows, None], d.shape)[near]
            gr, hr = g[rows], hd[rows]
            gr[near] += self.mu * sign * b1 * irn
            hr[near] += self.mu * b2 * irn * irn
            g[rows], hd[rows] = gr, hr
        return g, hd
