"""The geometric grid in arc length on which feed profiles are planned.

The grid depends only on the curve (not on the schedule): nodes are uniform
in u within each knot span, dense enough in arc length and relative to the
local radius of curvature, with their arc lengths integrated exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nurbscli.constants import (
    GRID_GAUSS_NODES,
    GRID_MAX_NODES,
    GRID_PER_RADIUS,
    GRID_PER_SPAN,
    GRID_PER_SPEED_FOLD,
)
from nurbscli.errors import InfeasibleError
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives, gauss_arc_lengths


@dataclass(frozen=True, kw_only=True, eq=False)
class PathGrid:
    """Nodes along the curve.

    Attributes
    ----------
    s : (M,) [m]        arc length of each node, s[0] = 0, s[-1] = length
    u : (M,)            curve parameter
    point : (M, 3) [m]  C(u)
    d1, d2 : (M, 3)     C'(u), C''(u) per unit parameter
    kappa : (M,) [1/m]  curvature
    """

    s: np.ndarray
    u: np.ndarray
    point: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    kappa: np.ndarray
    u_s_left: np.ndarray | None = None
    u_ss_left: np.ndarray | None = None

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def speed(self) -> np.ndarray:
        """|C'(u)| at the nodes, (M,) [m per unit parameter]."""
        return np.linalg.norm(self.d1, axis=1)

    @property
    def u_s(self) -> np.ndarray:
        """du/ds, (M,)."""
        return 1.0 / self.speed

    @property
    def u_ss(self) -> np.ndarray:
        """d2u/ds2 = -(C'.C'')/|C'|^4, (M,)."""
        sp = self.speed
        return -np.einsum("ij,ij->i", self.d1, self.d2) / sp**4

    @cached_property
    def hermite_coefficients(self) -> tuple[np.ndarray, ...]:
        """Power-form coefficients c0..c5 of u on each interval, (M-1,) each.

        The quintic Hermite of (u, du/ds, d2u/ds2) at both ends, in the
        interval's own variable t = (s - s_j)/h; its right end takes the
        left-hand limits (they differ at knots of reduced continuity).
        """
        h = np.diff(self.s)
        us_end = self.u_s_left if self.u_s_left is not None else self.u_s
        uss_end = self.u_ss_left if self.u_ss_left is not None else self.u_ss
        rise = np.diff(self.u)
        v0, v1 = h * self.u_s[:-1], h * us_end[1:]
        a0, a1 = h * h * self.u_ss[:-1], h * h * uss_end[1:]
        return (
            self.u[:-1],
            v0,
            0.5 * a0,
            10.0 * rise - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
            -15.0 * rise + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
            6.0 * rise - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1,
        )

    @property
    def tangent(self) -> np.ndarray:
        """dC/ds, (M, 3)."""
        return self.d1 * self.u_s[:, None]

    @property
    def normal_curvature_vector(self) -> np.ndarray:
        """d2C/ds2 = kappa * N, (M, 3) [1/m]."""
        us, uss = self.u_s, self.u_ss
        return self.d2 * (us**2)[:, None] + self.d1 * uss[:, None]


def build_grid(curve: NurbsCurve, spacing: float) -> PathGrid:
    """Build the planning grid.

    Parameters
    ----------
    curve : NurbsCurve
    spacing : float [m]
        Largest node spacing in arc length; it is also kept below
        1/(GRID_PER_RADIUS*kappa) so that u(s) interpolates to round-off.
    """
    bp = curve.breakpoints
    probe = np.linspace(0.0, 1.0, 33)
    u_probe = (bp[:-1, None] + np.diff(bp)[:, None] * probe).ravel()
    _, p1, p2 = curve.derivatives(u_probe, 2)
    kappa_probe = curvature_from_derivatives(p1, p2).reshape(len(bp) - 1, -1).max(axis=1)
    # how many e-folds |C'| changes by across the span: near a cusp the map
    # s -> u bends sharply even where the curvature alone would not say so
    log_speed = np.log(np.maximum(np.linalg.norm(p1, axis=1), 1e-300)).reshape(len(bp) - 1, -1)
    speed_folds = np.abs(np.diff(log_speed, axis=1)).sum(axis=1)
    span_len = gauss_arc_lengths(curve, bp[:-1], bp[1:])
    pieces = np.maximum(
        np.ceil(span_len / spacing), np.ceil(span_len * kappa_probe * GRID_PER_RADIUS)
    )
    pieces = np.maximum(pieces, np.ceil(speed_folds * GRID_PER_SPEED_FOLD))
    pieces = np.maximum(pieces, GRID_PER_SPAN).astype(np.int64)
    total = int(pieces.sum()) + 1
    if total > GRID_MAX_NODES:
        raise InfeasibleError(
            f"the path needs {total} planning nodes",
            expected=f"at most {GRID_MAX_NODES}: a shorter path, a larger period or fewer sharp corners",
        )
    span_of = np.repeat(np.arange(len(pieces)), pieces)
    first = np.concatenate([[0], np.cumsum(pieces)[:-1]])
    local = np.arange(total - 1) - np.repeat(first, pieces)
    u = bp[span_of] + np.diff(bp)[span_of] * (local / pieces[span_of])
    u = np.append(u, bp[-1])
    ds = gauss_arc_lengths(curve, u[:-1], u[1:], nodes=GRID_GAUSS_NODES)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    point, d1, d2 = curve.derivatives(u, 2)
    grid = PathGrid(s=s, u=u, point=point, d1=d1, d2=d2, kappa=curvature_from_derivatives(d1, d2))
    # left limits at interior knots: where the curve is only C1 (a double
    # knot of a quadratic, as in a NURBS circle) d2u/ds2 jumps there, and the
    # interval that ends at the knot must use the value from its own side
    left_u_s, left_u_ss = grid.u_s.copy(), grid.u_ss.copy()
    at_knot = np.flatnonzero(np.isin(u, bp[1:-1]))
    if at_knot.size:
        _, l1, l2 = curve.derivatives(np.nextafter(u[at_knot], -np.inf), 2)
        sp = np.linalg.norm(l1, axis=1)
        left_u_s[at_knot] = 1.0 / sp
        left_u_ss[at_knot] = -np.einsum("ij,ij->i", l1, l2) / sp**4
    return PathGrid(
        s=s,
        u=u,
        point=point,
        d1=d1,
        d2=d2,
        kappa=grid.kappa,
        u_s_left=left_u_s,
        u_ss_left=left_u_ss,
    )
