"""The NURBS curve model: an immutable value with vectorized evaluation.

Evaluation is rational via homogeneous coordinates on
``scipy.interpolate.BSpline`` (The NURBS Book, eq. 4.8 and A4.2): the
weighted control points (w*P, w) form a 4-D B-spline A(u); C(u) = A_xyz / w.
Bulk evaluation goes through the same spline converted once to scipy's
``PPoly`` (its Taylor coefficients at each breakpoint), which evaluates
about three times faster than de Boor's algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from math import comb, factorial

import numpy as np
from scipy.interpolate import BSpline, PPoly

from nurbscli.errors import InputError

# Gauss-Legendre nodes per knot sub-interval: 8 nodes integrate a degree-15
# polynomial exactly, far beyond what |C'(u)| of a cubic needs at our splits.
GAUSS_NODES = 8

# Sub-intervals per knot span for the arc-length table; the table is refined
# further by the scheduler's grid, this is only the coarse skeleton.
ARC_TABLE_SUBDIV = 16

# Newton iterations for s -> u: quadratic convergence from a Hermite guess
# reaches machine precision in two or three steps.
ARC_NEWTON_ITERS = 3


def _as_array(name: str, value, ndim: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} is not numeric", expected=f"a {ndim}-D array of numbers"
        ) from None
    if arr.ndim != ndim:
        raise InputError(f"{name} has shape {arr.shape}", expected=f"a {ndim}-D array")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero((~np.isfinite(arr.reshape(len(arr), -1))).any(axis=1))[0])
        raise InputError(f"{name}[{bad}] is not finite", expected="finite numbers")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class NurbsCurve:
    """A NURBS curve in 3-D.

    Parameters
    ----------
    degree : int
        Polynomial degree p >= 1.
    knots : (n+p+2,) array
        Non-decreasing knot vector.
    control_points : (n+1, 3) array [m]
        Control points.
    weights : (n+1,) array
        Positive weights.
    """

    degree: int
    knots: np.ndarray
    control_points: np.ndarray
    weights: np.ndarray

    def __post_init__(self) -> None:
        if (
            isinstance(self.degree, bool)
            or not isinstance(self.degree, int | np.integer)
            or self.degree < 1
        ):
            raise InputError(f"degree is {self.degree!r}", expected="an integer >= 1")
        object.__setattr__(self, "degree", int(self.degree))
        knots = _as_array("knots", self.knots, 1)
        cps = _as_array("control_points", self.control_points, 2)
        weights = _as_array("weights", self.weights, 1)
        p = self.degree
        if cps.shape[1] != 3:
            raise InputError(f"control_points have {cps.shape[1]} columns", expected="3 (x, y, z)")
        n1 = len(cps)
        if n1 < p + 1:
            raise InputError(f"{n1} control points for degree {p}", expected=f"at least {p + 1}")
        if len(weights) != n1:
            raise InputError(
                f"{len(weights)} weights for {n1} control points",
                expected="one weight per control point",
            )
        if len(knots) != n1 + p + 1:
            raise InputError(
                f"{len(knots)} knots for {n1} control points of degree {p}",
                expected=f"{n1 + p + 1} knots (control points + degree + 1)",
            )
        drops = np.flatnonzero(np.diff(knots) < 0)
        if drops.size:
            i = int(drops[0])
            raise InputError(
                f"knots[{i + 1}] = {float(knots[i + 1])!r} < knots[{i}] = {float(knots[i])!r}",
                expected="a non-decreasing knot vector",
            )
        bad_w = np.flatnonzero(weights <= 0)
        if bad_w.size:
            i = int(bad_w[0])
            raise InputError(f"weights[{i}] = {float(weights[i])!r}", expected="weights > 0")
        if not knots[p] < knots[-p - 1]:
            raise InputError(
                "the knot vector spans an empty domain", expected="knots[degree] < knots[-degree-1]"
            )
        interior = knots[p + 1 : -p - 1]
        if interior.size:
            _, counts = np.unique(interior, return_counts=True)
            if counts.max() > p:
                raise InputError(
                    f"an interior knot repeats {int(counts.max())} times",
                    expected=f"at most {p} (the degree)",
                )
        object.__setattr__(self, "knots", knots)
        object.__setattr__(self, "control_points", cps)
        object.__setattr__(self, "weights", weights)

    # -- basic properties -------------------------------------------------
    @property
    def domain(self) -> tuple[float, float]:
        """The parameter interval [u_start, u_end]."""
        p = self.degree
        return float(self.knots[p]), float(self.knots[-p - 1])

    @property
    def is_rational(self) -> bool:
        return bool(np.ptp(self.weights) > 0)

    @cached_property
    def _spline(self) -> BSpline:
        w = self.weights[:, None]
        coeffs = np.hstack([self.control_points * w, w])
        return BSpline(self.knots, coeffs, self.degree, extrapolate=True)

    @cached_property
    def _polynomial_spline(self) -> BSpline:
        return BSpline(self.knots, self.control_points, self.degree, extrapolate=True)

    @cached_property
    def _pieces(self) -> PPoly:
        # the plain spline when the weights are equal, else the homogeneous one;
        # BSpline evaluates a breakpoint on the span to its right, so these
        # are each span's Taylor coefficients at its left end
        spl = self._spline if self.is_rational else self._polynomial_spline
        bp = self.breakpoints
        p = self.degree
        coeffs = np.stack([spl(bp[:-1], nu=p - k) / factorial(p - k) for k in range(p + 1)])
        return PPoly(coeffs, bp, extrapolate=True)

    @property
    def pieces(self) -> PPoly:
        """The curve as a piecewise polynomial on :attr:`breakpoints` (scipy
        ``PPoly``, highest power first): its (x, y, z) when the weights are
        equal, else the homogeneous (w x, w y, w z, w)."""
        return self._pieces

    def _clip(self, u) -> np.ndarray:
        lo, hi = self.domain
        return np.clip(np.asarray(u, dtype=float), lo, hi)

    # -- evaluation ---------------------------------------------------------
    def derivatives(self, u, order: int = 1, side: str = "right") -> list[np.ndarray]:
        """C(u) and its derivatives up to ``order`` (<= 3).

        Parameters
        ----------
        u : (N,) array
            Parameters in the domain (clipped to it).
        order : int
            Highest derivative, 0 to 3.
        side : {"right", "left"}
            At a breakpoint, the limits from the piece starting there (right,
            the default) or from the piece ending there (left).

        Returns
        -------
        list of (N, 3) arrays
            [C, C', ..., C^(order)] [m, m, ...] per unit parameter. The rational
            quotient rule is NURBS Book eq. (4.8).
        """
        if not 0 <= order <= 3:
            raise ValueError("order must be 0..3")
        uu = self._clip(u).ravel()
        if side == "left":
            homog = self._left_derivatives(uu, order)
        elif side == "right":
            homog = [self._pieces(uu, nu=k) for k in range(order + 1)]
        else:
            raise ValueError("side must be 'right' or 'left'")
        if not self.is_rational:  # unit (or equal) weights: a plain B-spline
            return homog
        w = [h[:, 3:4] for h in homog]
        out: list[np.ndarray] = []
        for k in range(order + 1):
            v = homog[k][:, :3].copy()
            for i in range(1, k + 1):
                v -= comb(k, i) * w[i] * out[k - i]
            out.append(v / w[0])
        return out

    def _left_derivatives(self, uu: np.ndarray, order: int) -> list[np.ndarray]:
        """The pieces' derivatives up to ``order``, each point on the piece ending
        at or after it (left-sided at breakpoints), by Horner's scheme."""
        bp = self.breakpoints
        c = self._pieces.c  # (p+1, K, dims), highest power first
        j = np.clip(np.searchsorted(bp, uu, side="left") - 1, 0, len(bp) - 2)
        x = (uu - bp[j])[:, None]
        p = c.shape[0] - 1
        out = []
        for nu in range(order + 1):
            acc = np.zeros((len(uu), c.shape[2]))
            for k in range(p - nu + 1):  # power p - k, derived nu times
                power = p - k
                acc = acc * x + c[k, j] * (factorial(power) / factorial(power - nu))
            out.append(acc)
        return out

    def __call__(self, u) -> np.ndarray:
        """Points C(u), (N, 3) [m]."""
        return self.derivatives(u, 0)[0]

    def curvature(self, u, side: str = "right") -> np.ndarray:
        """Curvature kappa = |C' x C''| / |C'|^3, (N,) [1/m] (``side`` as in
        :meth:`derivatives`)."""
        _, d1, d2 = self.derivatives(u, 2, side)
        return curvature_from_derivatives(d1, d2)

    def radius_of_curvature(self, u) -> np.ndarray:
        """Radius of curvature 1/kappa, (N,) [m]; inf on straight stretches (paper eq. 18)."""
        kappa = self.curvature(u)
        with np.errstate(divide="ignore"):
            return np.where(kappa > 0, 1.0 / kappa, np.inf)

    def speed(self, u) -> np.ndarray:
        """|C'(u)|, (N,) [m per unit parameter]."""
        if self.is_rational:
            d1 = self.derivatives(u, 1)[1]
        else:  # the points themselves are not needed
            d1 = self._pieces(self._clip(u).ravel(), nu=1)
        return row_norms(d1)

    # -- arc length -------------------------------------------------------
    @cached_property
    def breakpoints(self) -> np.ndarray:
        """Distinct knots inside the domain, including its ends."""
        lo, hi = self.domain
        k = np.unique(self.knots)
        return k[(k >= lo) & (k <= hi)]

    @cached_property
    def _arc_table(self) -> tuple[np.ndarray, np.ndarray]:
        bp = self.breakpoints
        frac = np.linspace(0.0, 1.0, ARC_TABLE_SUBDIV + 1)[:-1]
        u_tab = np.append((bp[:-1, None] + np.diff(bp)[:, None] * frac).ravel(), bp[-1])
        pieces = gauss_arc_lengths(self, u_tab[:-1], u_tab[1:])
        s_tab = np.concatenate([[0.0], np.cumsum(pieces)])
        return u_tab, s_tab

    @property
    def length(self) -> float:
        """Total arc length [m]."""
        return float(self._arc_table[1][-1])

    def arc_length(self, u) -> np.ndarray:
        """Arc length from the start to C(u), (N,) [m] (Gauss-Legendre per sub-span)."""
        uu = self._clip(u).ravel()
        u_tab, s_tab = self._arc_table
        j = np.clip(np.searchsorted(u_tab, uu, side="right") - 1, 0, len(u_tab) - 2)
        return s_tab[j] + gauss_arc_lengths(self, u_tab[j], uu)

    def param_at_length(self, s) -> np.ndarray:
        """Inverse of :meth:`arc_length`: u such that arc_length(u) = s, (N,).

        A linear guess from the table, then Newton steps du = -(s(u) - s)/|C'(u)|.
        """
        ss = np.clip(np.asarray(s, dtype=float).ravel(), 0.0, self.length)
        u_tab, s_tab = self._arc_table
        u = np.interp(ss, s_tab, u_tab)
        lo, hi = self.domain
        for _ in range(ARC_NEWTON_ITERS):
            u = np.clip(u - (self.arc_length(u) - ss) / np.maximum(self.speed(u), 1e-300), lo, hi)
        return u


def row_norms(v: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row of an (N, k) array, (N,); a few times faster
    than ``np.linalg.norm(v, axis=1)``."""
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def curvature_from_derivatives(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Curvature |C' x C''| / |C'|^3 from (N, 3) derivative arrays, (N,) [1/m]."""
    speed = row_norms(d1)
    x1, y1, z1 = d1.T
    x2, y2, z2 = d2.T
    cross = np.sqrt(
        np.square(y1 * z2 - z1 * y2) + np.square(z1 * x2 - x1 * z2) + np.square(x1 * y2 - y1 * x2)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = cross / speed**3
    return np.where(speed > 0, kappa, 0.0)


_GL_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes on [0, 1] and weights (summing to 1) of n-point Gauss-Legendre."""
    if n not in _GL_CACHE:
        x, w = np.polynomial.legendre.leggauss(n)
        _GL_CACHE[n] = (0.5 * (x + 1.0), 0.5 * w)
    return _GL_CACHE[n]


# Arcs integrated at once at most: the quadrature's temporaries (the nodes'
# derivatives, 3 x nodes values an arc) stay some 20 MB on the longest grid.
GAUSS_BLOCK = 2**16


def gauss_arc_lengths(curve: NurbsCurve, u0, u1, nodes: int = GAUSS_NODES) -> np.ndarray:
    """Arc lengths of C over [u0_i, u1_i], (N,) [m], by Gauss-Legendre quadrature."""
    u0 = np.asarray(u0, dtype=float).ravel()
    u1 = np.asarray(u1, dtype=float).ravel()
    if u0.size > GAUSS_BLOCK:
        return np.concatenate(
            [
                gauss_arc_lengths(curve, u0[i : i + GAUSS_BLOCK], u1[i : i + GAUSS_BLOCK], nodes)
                for i in range(0, u0.size, GAUSS_BLOCK)
            ]
        )
    x, w = gauss_legendre(nodes)
    du = u1 - u0
    uq = u0[:, None] + du[:, None] * x
    speed = curve.speed(uq.ravel()).reshape(uq.shape)
    return (speed @ w) * du
