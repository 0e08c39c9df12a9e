"""What the feed planner honours: one interface for every limit.

Every limit is, on the planning grid, either a speed limit per node (an
upper bound on s') or rows ``a*s'' + b*s'^2 <= c`` per node: an
:class:`AccelConstraint`. Cartesian |a| <= amax (tangential s'' and
centripetal kappa*s'^2 together) is an inscribed polygon of such rows; a
joint's limits are q' = q_s*s' (a speed limit) and q'' = q_s*s'' + q_ss*s'^2
(two rows). A source of limits that also checks the sampled servo steps (the
joints) is a :class:`PathLimit`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from nurbscli.plan.settings import DEFAULT_PLANNER

if TYPE_CHECKING:
    from nurbscli.plan.path_grid import PathGrid
    from nurbscli.plan.setpoints import Setpoints


@runtime_checkable
class AccelConstraint(Protocol):
    """Bounds on s'' that depend on the squared speed b = s'^2, per node."""

    name: str

    def interval(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The s'' interval [lo, hi] allowed at squared speed b, (M,) each."""
        ...

    def take(self, idx: np.ndarray) -> AccelConstraint:
        """The same constraint at the nodes ``idx`` only."""
        ...


@dataclass(frozen=True, kw_only=True, eq=False)
class SpeedLimit:
    """An upper bound on the path speed s' at every node, (M,) [m/s], named for the summary."""

    name: str
    limit: np.ndarray


@dataclass(frozen=True, kw_only=True, eq=False)
class JerkBounds:
    """Rows  |k*s_k + a*s'' + x*s'^2| * s' <= c  at every node; arrays broadcast to (M, R).

    With s_k = ds''/ds (the tangential jerk is s_k*s'), a joint's jerk is
    d3q/dt3 = s' (q_s s_k + 3 q_ss s'' + q_sss s'^2): k = q_s, a = 3 q_ss,
    x = q_sss, c = the joint's jmax. A jerk-limited plan honours them.
    """

    k: np.ndarray
    a: np.ndarray
    x: np.ndarray
    c: np.ndarray
    name: str = "jerk"

    def take(self, idx: np.ndarray) -> JerkBounds:
        pick = [
            v if np.ndim(v) < 2 or v.shape[0] == 1 else v[idx]
            for v in (self.k, self.a, self.x, self.c)
        ]
        return JerkBounds(k=pick[0], a=pick[1], x=pick[2], c=pick[3], name=self.name)

    def rows(self, m: int) -> tuple[np.ndarray, ...]:
        """k, a, x, c broadcast to (m, R) each."""
        r = np.shape(self.k)[-1]
        return tuple(np.broadcast_to(v, (m, r)) for v in (self.k, self.a, self.x, self.c))


@dataclass(frozen=True, kw_only=True, eq=False)
class PathConstraints:
    """What the planner honours on the grid: speed limits, s'' bounds and jerk rows.

    Attributes
    ----------
    speeds : tuple of SpeedLimit, each (M,) [m/s]
    bounds : tuple of AccelConstraint
    jerks : tuple of JerkBounds (honoured by a jerk-limited plan)
    """

    speeds: tuple[SpeedLimit, ...] = ()
    bounds: tuple[AccelConstraint, ...] = ()
    jerks: tuple[JerkBounds, ...] = ()

    def speed_limit(self, m: int) -> np.ndarray:
        """The smallest of the speed limits at each of the m nodes, (M,) [m/s]."""
        out = np.full(m, np.inf)
        for speed in self.speeds:
            out = np.minimum(out, speed.limit)
        return out

    def __add__(self, other: PathConstraints) -> PathConstraints:
        return PathConstraints(
            speeds=self.speeds + other.speeds,
            bounds=self.bounds + other.bounds,
            jerks=self.jerks + other.jerks,
        )


@dataclass(frozen=True, kw_only=True, eq=False)
class Violations:
    """Where a check of the sampled setpoints failed.

    Attributes
    ----------
    index : (K,) int, setpoints k whose difference over k-span..k is over a limit
    factor : (K,) the speed factor < 1 each needs
    data : what the check computed on the way (the joints, for reuse), or None
    span : how many setpoints before k the failed difference reaches (1: a
        segment; 2: a second difference; 3: a third difference)
    jerk : the setpoints over a jerk limit (third differences), honoured by
        a jerk-limited plan only, or None
    """

    index: np.ndarray
    factor: np.ndarray
    data: object = field(default=None)
    span: int = 1
    jerk: Violations | None = None

    @staticmethod
    def none(data: object = None) -> Violations:
        return Violations(index=np.zeros(0, dtype=np.int64), factor=np.zeros(0), data=data)


class PathLimit(Protocol):
    """A source of limits: constraints on the grid, and an exact check on the samples."""

    def on_grid(self, grid: PathGrid) -> PathConstraints:
        """Speed limits and s'' bounds at the grid's nodes."""
        ...

    def check(self, sp: Setpoints) -> Violations:
        """The setpoints where the servo would see a limit exceeded."""
        ...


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
    edges: int = DEFAULT_PLANNER.accel_polygon_edges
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


def accel_polygon(
    kappa: np.ndarray,
    amax: float,
    edges: int = DEFAULT_PLANNER.accel_polygon_edges,
    *,
    inscribed: bool = True,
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
