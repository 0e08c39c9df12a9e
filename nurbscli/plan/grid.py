"""The geometric grid in arc length on which feed profiles are planned.

The grid depends only on the curve (not on the schedule): nodes are uniform
in u within each knot span, dense enough in arc length and relative to the
local radius of curvature, with their arc lengths integrated exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nurbscli.curve.hermite import horner5, quintic_coefficients
from nurbscli.curve.lookup import interval_index
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives, gauss_arc_lengths
from nurbscli.errors import InfeasibleError
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings


def param_derivatives(d1: np.ndarray, d2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """du/ds = 1/|C'| and d2u/ds2 = -(C'.C'')/|C'|^4 from (M, 3) derivatives, (M,) each."""
    speed = np.linalg.norm(d1, axis=1)
    return 1.0 / speed, -np.einsum("ij,ij->i", d1, d2) / speed**4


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

    @cached_property
    def _param_derivatives(self) -> tuple[np.ndarray, np.ndarray]:
        return param_derivatives(self.d1, self.d2)

    @property
    def u_s(self) -> np.ndarray:
        """du/ds, (M,)."""
        return self._param_derivatives[0]

    @property
    def u_ss(self) -> np.ndarray:
        """d2u/ds2 = -(C'.C'')/|C'|^4, (M,)."""
        return self._param_derivatives[1]

    @cached_property
    def hermite_coefficients(self) -> tuple[np.ndarray, ...]:
        """Power-form coefficients c0..c5 of u on each interval, (M-1,) each.

        The quintic Hermite of (u, du/ds, d2u/ds2) at both ends, in the
        interval's own variable t = (s - s_j)/h; its right end takes the
        left-hand limits (they differ at knots of reduced continuity).
        """
        us_end = self.u_s_left if self.u_s_left is not None else self.u_s
        uss_end = self.u_ss_left if self.u_ss_left is not None else self.u_ss
        return quintic_coefficients(
            self.u[:-1],
            self.u[1:],
            self.u_s[:-1],
            us_end[1:],
            self.u_ss[:-1],
            uss_end[1:],
            np.diff(self.s),
        )

    def param_at(self, s) -> np.ndarray:
        """u(s) by quintic Hermite interpolation of (u, du/ds, d2u/ds2) on the grid, (N,).

        The grid is dense relative to the radius of curvature, so the map is
        accurate to round-off: no Taylor truncation, hence no feed fluctuation.
        Each interval's quintic is evaluated from its power-form coefficients
        (:attr:`hermite_coefficients`) by Horner's rule.
        """
        s = np.asarray(s, dtype=float)
        gs = self.s
        j = np.clip(interval_index(gs, s) - 1, 0, len(gs) - 2)
        t = (s - gs[j]) / (gs[j + 1] - gs[j])
        out = horner5(tuple(c[j] for c in self.hermite_coefficients), t)
        return np.clip(out, self.u[0], self.u[-1])

    @property
    def tangent(self) -> np.ndarray:
        """dC/ds, (M, 3)."""
        return self.d1 * self.u_s[:, None]

    @property
    def normal_curvature_vector(self) -> np.ndarray:
        """d2C/ds2 = kappa * N, (M, 3) [1/m]."""
        us, uss = self.u_s, self.u_ss
        return self.d2 * (us**2)[:, None] + self.d1 * uss[:, None]


def build_grid(
    curve: NurbsCurve, spacing: float, settings: PlannerSettings = DEFAULT_PLANNER
) -> PathGrid:
    """Build the planning grid.

    Parameters
    ----------
    curve : NurbsCurve
    spacing : float [m]
        Largest node spacing in arc length; it is also kept below
        1/(grid_per_radius*kappa) so that u(s) interpolates to round-off.
    settings : PlannerSettings (grid density and size guard)
    """
    bp = curve.breakpoints
    pieces = _nodes_per_span(curve, spacing, settings)
    total = int(pieces.sum()) + 1
    if total > settings.grid_max_nodes:
        raise InfeasibleError(
            f"the path needs {total} planning nodes",
            expected=f"at most {settings.grid_max_nodes}: a shorter path, a larger period or fewer sharp corners",
        )
    span_of = np.repeat(np.arange(len(pieces)), pieces)
    first = np.concatenate([[0], np.cumsum(pieces)[:-1]])
    local = np.arange(total - 1) - np.repeat(first, pieces)
    u = bp[span_of] + np.diff(bp)[span_of] * (local / pieces[span_of])
    u = np.append(u, bp[-1])
    ds = gauss_arc_lengths(curve, u[:-1], u[1:], nodes=settings.grid_gauss_nodes)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    point, d1, d2 = curve.derivatives(u, 2)
    u_s, u_ss = param_derivatives(d1, d2)
    left_u_s, left_u_ss = _left_limits(curve, u, u_s, u_ss)
    return PathGrid(
        s=s,
        u=u,
        point=point,
        d1=d1,
        d2=d2,
        kappa=curvature_from_derivatives(d1, d2),
        u_s_left=left_u_s,
        u_ss_left=left_u_ss,
    )


def _nodes_per_span(curve: NurbsCurve, spacing: float, settings: PlannerSettings) -> np.ndarray:
    """Grid intervals in each knot span, (spans,) int: by length, curvature and parameter speed."""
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
        np.ceil(span_len / spacing), np.ceil(span_len * kappa_probe * settings.grid_per_radius)
    )
    pieces = np.maximum(pieces, np.ceil(speed_folds * settings.grid_per_speed_fold))
    return np.maximum(pieces, settings.grid_per_span).astype(np.int64)


def _left_limits(curve: NurbsCurve, u: np.ndarray, u_s: np.ndarray, u_ss: np.ndarray):
    """du/ds and d2u/ds2 with their left-hand limits at interior knots, (M,) each.

    Where the curve is only C1 (a double knot of a quadratic, as in a NURBS
    circle) d2u/ds2 jumps at the knot, and the interval that ends there must
    use the value from its own side.
    """
    left_u_s, left_u_ss = u_s.copy(), u_ss.copy()
    at_knot = np.flatnonzero(np.isin(u, curve.breakpoints[1:-1]))
    if at_knot.size:
        _, l1, l2 = curve.derivatives(np.nextafter(u[at_knot], -np.inf), 2)
        left_u_s[at_knot], left_u_ss[at_knot] = param_derivatives(l1, l2)
    return left_u_s, left_u_ss
