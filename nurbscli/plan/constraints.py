"""What the feed planner honours: limits, and constraints in the phase plane.

One interface for every limit: a speed limit per node of the grid and linear
bounds  A*s'' + B*s'^2 <= C  per node. Cartesian |a| <= amax (tangential s''
and centripetal kappa*s'^2 together) is an inscribed polygon of such rows,
and a joint's limits are q' = q_s*s' (a speed limit) and
q'' = q_s*s'' + q_ss*s'^2 (two rows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.constants import ACCEL_POLYGON_EDGES
from nurbscli.errors import InputError


@dataclass(frozen=True, kw_only=True)
class Limits:
    """Cartesian limits of the tool point.

    Attributes
    ----------
    period : float [s]   servo period T
    tol : float [m]      chord tolerance
    vmax : float [m/s]   path speed limit
    amax : float [m/s^2] or None, bound on |tool acceleration| (tangential and centripetal)
    jmax : float [m/s^3] or None, bound on the tangential jerk d3s/dt3
    """

    period: float
    tol: float
    vmax: float
    amax: float | None = None
    jmax: float | None = None

    def __post_init__(self) -> None:
        for name in ("period", "tol", "vmax", "amax", "jmax"):
            value = getattr(self, name)
            if value is None and name in ("amax", "jmax"):
                continue
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise InputError(f"--{name} is {value!r}", expected="a finite value > 0")
        if self.jmax is not None and self.amax is None:
            raise InputError(
                "--jmax given without --amax",
                expected="--amax as well: the jerk-limited profile needs an acceleration bound",
            )


@dataclass(frozen=True, kw_only=True, eq=False)
class LinearBounds:
    """Rows  a*s'' + b*s'^2 <= c  at every node; arrays broadcast to (M, R)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    name: str = "accel"

    def take(self, idx: np.ndarray) -> LinearBounds:
        pick = [
            x if np.ndim(x) < 2 or x.shape[0] == 1 else x[idx] for x in (self.a, self.b, self.c)
        ]
        return LinearBounds(a=pick[0], b=pick[1], c=pick[2], name=self.name)

    def interval(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The s'' interval [lo, hi] these rows allow at squared speed b, (M,) each."""
        m = len(b)
        a = np.broadcast_to(self.a, (m, np.shape(self.a)[-1]))
        num = self.c - self.b * b[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = num / a
        hi = np.where(a > 0, ratio, np.inf).min(axis=1)
        lo = np.where(a < 0, ratio, -np.inf).max(axis=1)
        # rows with a == 0 bound the speed alone: infeasible if violated
        bad = ((a == 0) & (num < 0)).any(axis=1)
        return lo, np.where(bad, -np.inf, hi)


@dataclass(frozen=True, kw_only=True, eq=False)
class CirclePolygon:
    """|(s'', kappa*s'^2)| <= amax as the inscribed polygon of ``accel_polygon``.

    The same rows, evaluated in closed form: at centripetal n = kappa*b the
    boundary is the edge between the two vertices around n, so the interval
    costs O(M) instead of O(M*edges).
    """

    kappa: np.ndarray
    amax: float
    edges: int = ACCEL_POLYGON_EDGES
    inscribed: bool = True
    name: str = "amax"

    def take(self, idx: np.ndarray) -> CirclePolygon:
        return CirclePolygon(
            kappa=self.kappa[idx],
            amax=self.amax,
            edges=self.edges,
            inscribed=self.inscribed,
            name=self.name,
        )

    def interval(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        half = self.edges // 2
        theta = np.arange(half + 1) * np.pi / self.edges  # vertices on the quarter circle
        # circumscribed: the same polygon grown until its edges touch the circle
        radius = self.amax if self.inscribed else self.amax / np.cos(0.5 * np.pi / self.edges)
        n = self.kappa * b
        hi = radius * np.interp(n / radius, np.sin(theta), np.cos(theta))
        hi = np.where(n > radius * (1.0 + 1e-12), -np.inf, hi)
        return -hi, hi


@dataclass(frozen=True, kw_only=True, eq=False)
class PathConstraints:
    """What the planner honours on the grid.

    Attributes
    ----------
    speed_limit : (M,) [m/s]   upper bound on s' (vmax, chord, joint speeds)
    bounds : list of LinearBounds, rows in (s'', s'^2)
    """

    speed_limit: np.ndarray
    bounds: tuple[LinearBounds, ...] = ()


def accel_polygon(
    kappa: np.ndarray, amax: float, edges: int = ACCEL_POLYGON_EDGES, *, inscribed: bool = True
) -> LinearBounds:
    """|(s'', kappa*s'^2)| <= amax as a polygon of linear rows.

    Inscribed (the planner's, conservative): vertices on the circle at angles
    k*pi/edges, so pure tangential (+-amax) and pure centripetal (amax)
    accelerations are exact. Circumscribed (a relaxation, for lower bounds):
    edges tangent to the circle. The planner uses the same polygon through
    :class:`CirclePolygon`, evaluated in closed form; these explicit rows are
    the general form (and its test reference).
    """
    phi = (np.arange(edges) + 0.5) * np.pi / edges  # edge normals
    reach = amax * np.cos(0.5 * np.pi / edges) if inscribed else amax
    return LinearBounds(
        a=np.cos(phi)[None, :],
        b=kappa[:, None] * np.sin(phi)[None, :],
        c=np.full((1, edges), reach),
        name="amax",
    )


def joint_bounds(q_s: np.ndarray, q_ss: np.ndarray, amax: np.ndarray) -> LinearBounds:
    """|q_s*s'' + q_ss*s'^2| <= amax_j per joint, (M, 2n) rows; joints without amax are dropped."""
    keep = np.isfinite(amax)
    qs, qss, am = q_s[:, keep], q_ss[:, keep], amax[keep]
    return LinearBounds(
        a=np.hstack([qs, -qs]),
        b=np.hstack([qss, -qss]),
        c=np.concatenate([am, am])[None, :],
        name="joint_amax",
    )


def accel_interval(
    bounds, b: np.ndarray, idx: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Feasible s'' interval [lo, hi] at each node for squared speed b, (M,) each."""
    lo = np.full(len(b), -np.inf)
    hi = np.full(len(b), np.inf)
    for group in bounds:
        g_lo, g_hi = (group if idx is None else group.take(idx)).interval(b)
        lo = np.maximum(lo, g_lo)
        hi = np.minimum(hi, g_hi)
    return lo, hi
