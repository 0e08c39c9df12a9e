"""The planning grid as a value: nodes in arc length along a curve, and its s -> u map.

u(s) is the quintic Hermite of (u, du/ds, d2u/ds2) at the nodes; intervals
next to a cusp (where C'(u) vanishes) and the few whose quintic misses the
exact arc are inverted on the curve's exact arc length instead.
:mod:`nurbscli.plan.grid` builds and refines grids.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nurbscli.curve.hermite import horner5, quintic_coefficients
from nurbscli.curve.lookup import interval_index
from nurbscli.curve.nurbs import NurbsCurve, gauss_arc_lengths

# Steps of the exact inversion at most: safeguarded Newton converges in 2-4
# from the quintic's guess; a bisection step, taken where Newton would leave
# the bracket (next to a cusp), halves it, so 60 reach 2^-60 of the span.
INVERSION_STEPS = 60
# The inversion stops when the Newton step is below this share of the
# interval's parameter span (a few ulps of u).
INVERSION_PRECISION = 1e-15


def param_derivatives(d1: np.ndarray, d2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """du/ds = 1/|C'| and d2u/ds2 = -(C'.C'')/|C'|^4 from (M, 3) derivatives, (M,) each."""
    speed = np.linalg.norm(d1, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 1.0 / speed, -np.einsum("ij,ij->i", d1, d2) / speed**4


@dataclass(frozen=True, kw_only=True, eq=False)
class PathGrid:
    """Nodes along the curve (or one piece of it).

    Attributes
    ----------
    s : (M,) [m]        arc length of each node from the piece's start, s[0] = 0
    u : (M,)            curve parameter
    point : (M, 3) [m]  C(u) (evaluated when asked: only the IK needs it)
    d1, d2 : (M, 3)     C'(u), C''(u) per unit parameter
    kappa : (M,) [1/m]  curvature (at a node where C' vanishes, its neighbour's)
    u_s_left, u_ss_left : (M,) the left-hand limits of du/ds, d2u/ds2 (they
        differ at knots of reduced continuity)
    singular : (M-1,) bool, intervals inverted on the curve's arc length
    curve : the curve (for the singular intervals)
    """

    s: np.ndarray
    u: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    kappa: np.ndarray
    u_s_left: np.ndarray | None = None
    u_ss_left: np.ndarray | None = None
    singular: np.ndarray | None = None
    curve: NurbsCurve | None = None

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def speed(self) -> np.ndarray:
        """|C'(u)| at the nodes, (M,) [m per unit parameter]."""
        return np.linalg.norm(self.d1, axis=1)

    @cached_property
    def point(self) -> np.ndarray:
        """C(u) at the nodes, (M, 3) [m]."""
        return self.curve(self.u)

    @property
    def _param_derivatives(self) -> tuple[np.ndarray, np.ndarray]:
        # not kept: only the Hermite coefficients (kept) need them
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
        Singular intervals get the linear piece (they are inverted exactly).
        """
        u_s, u_ss = self._param_derivatives
        us_end = self.u_s_left if self.u_s_left is not None else u_s
        uss_end = self.u_ss_left if self.u_ss_left is not None else u_ss
        coeffs = quintic_coefficients(
            self.u[:-1], self.u[1:], u_s[:-1], us_end[1:], u_ss[:-1], uss_end[1:], np.diff(self.s)
        )
        if self.singular is None or not self.singular.any():
            return coeffs
        bad = self.singular
        linear = (self.u[:-1], np.diff(self.u), 0.0, 0.0, 0.0, 0.0)
        return tuple(np.where(bad, lin, c) for c, lin in zip(coeffs, linear, strict=True))

    def param_at(self, s) -> np.ndarray:
        """u(s) by quintic Hermite interpolation of (u, du/ds, d2u/ds2) on the grid, (N,).

        The grid is dense relative to the radius of curvature, so the map is
        accurate to round-off: no Taylor truncation, hence no feed fluctuation.
        Each interval's quintic is evaluated from its power-form coefficients
        (:attr:`hermite_coefficients`) by Horner's rule; the singular
        intervals next to a cusp by bisection on the exact arc length.
        """
        s = np.asarray(s, dtype=float)
        gs = self.s
        j = np.clip(interval_index(gs, s) - 1, 0, len(gs) - 2)
        t = (s - gs[j]) / (gs[j + 1] - gs[j])
        out = horner5(tuple(c[j] for c in self.hermite_coefficients), t)
        if self.singular is not None and self.singular.any():
            at = np.flatnonzero(self.singular[j])
            if at.size:
                out[at] = self._invert(j[at], s[at] - gs[j[at]], out[at])
        return np.clip(out, self.u[0], self.u[-1])

    def _invert(self, j: np.ndarray, ds: np.ndarray, guess: np.ndarray) -> np.ndarray:
        """u in [u_j, u_{j+1}] whose arc from u_j is ds, (K,).

        Newton on the exact arc length, du = -(arc(u_j, u) - ds)/|C'(u)|, from
        ``guess``, inside a bracket that every step shrinks; a step that would
        leave the bracket (where |C'| nearly vanishes) bisects it instead.
        Only the points not yet converged are evaluated again.
        """
        curve = self.curve
        u0 = self.u[j]
        lo, hi = u0.copy(), self.u[j + 1].copy()
        tiny = INVERSION_PRECISION * (hi - lo)
        u = np.clip(guess, lo, hi)
        at = np.arange(j.size)
        for _ in range(INVERSION_STEPS):
            ua = u[at]
            f = gauss_arc_lengths(curve, u0[at], ua) - ds[at]
            short = f < 0.0
            lo[at] = np.where(short, ua, lo[at])
            hi[at] = np.where(short, hi[at], ua)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = ua - f / curve.speed(ua)
            inside = np.isfinite(step) & (step > lo[at]) & (step < hi[at])
            nxt = np.where(inside, step, 0.5 * (lo[at] + hi[at]))
            done = (f == 0.0) | (np.abs(nxt - ua) <= tiny[at])
            u[at] = np.where(f == 0.0, ua, nxt)
            at = at[~done]
            if at.size == 0:
                break
        return u

    @property
    def tangent(self) -> np.ndarray:
        """dC/ds, (M, 3)."""
        return self.d1 * self.u_s[:, None]

    @property
    def normal_curvature_vector(self) -> np.ndarray:
        """d2C/ds2 = kappa * N, (M, 3) [1/m]."""
        us, uss = self.u_s, self.u_ss
        return self.d2 * (us**2)[:, None] + self.d1 * uss[:, None]
