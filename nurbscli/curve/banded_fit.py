"""Sparse, linear-cost cubic interpolation of a whole program (all pieces at once).

Today's fit (paper eqs. 5-8) collocates the waypoints on a clamped knot
vector whose interior knots are their parameters, closed by one end
condition at each end, and solves the system as a banded one -- but builds
it dense. Here every row is assembled straight into the banded form:

* collocation rows C(u_k) = Q_k from the four basis values at u_k
  (:func:`~nurbscli.curve.bspline_basis.cubic_basis`), three non-zero;
* end-condition rows from the derivatives of the basis at clamped joints
  (:func:`~nurbscli.curve.bspline_basis.derivative_rows`);
* joints (stops, blend ends, the program's ends) as identity rows: each
  piece starts and ends at a knot of multiplicity 3, so C there is the
  joint's control point, and the pieces decouple;
* LINE and BLEND pieces as identity rows on their known control points.

Each row is filed under the control point it is "about" (a permutation), so
the matrix is banded with at most two diagonals either side, and
``scipy.linalg.solve_banded`` solves the whole program in O(n). The basis
values are scipy's (bitwise) and the rows unscaled, so a program of one
piece gives the same band, hence the same control points to the last bit, as
the dense collocation system of paper eqs. (7)-(8) solved as a band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded

from nurbscli.curve.bspline_basis import DEGREE, cubic_basis, derivative_rows
from nurbscli.curve.corner_blend import BLEND_KNOTS
from nurbscli.curve.fit_layout import (
    BLEND_PIECE,
    CORNER,
    FIT,
    G2_END,
    LINE,
    NATURAL_END,
    TANGENT_END,
    Layout,
)
from nurbscli.curve.nurbs import NurbsCurve


def piece_knots(layout: Layout) -> np.ndarray:
    """The program's knot vector, (n+4,): multiplicity 3 at every joint (4 at
    the ends), the parameters of FIT pieces' interior points, one extra knot
    mid-span at each G2_END end (end derivatives as extra conditions in the manner
    of The NURBS Book secs. 9.2.2-9.2.4: one more control point, hence one more
    knot, per extra condition), the blends' two interior knots."""
    u, first, last, kind = layout.u, layout.first, layout.last, layout.kind
    joints = np.concatenate([first, last[-1:]])
    fit = np.flatnonzero(kind == FIT)
    g2s = fit[layout.start[fit] == G2_END]
    g2e = fit[layout.end[fit] == G2_END]
    bl = np.flatnonzero(kind == BLEND_PIECE)
    width = u[last[bl]] - u[first[bl]]
    values = [
        np.repeat(u[joints], 3),
        u[[0, -1]],
        u[inner_points(layout)],
        0.5 * (u[first[g2s]] + u[first[g2s] + 1]),
        0.5 * (u[last[g2e] - 1] + u[last[g2e]]),
        u[first[bl]] + width * BLEND_KNOTS[4],
        u[first[bl]] + width * BLEND_KNOTS[5],
    ]
    return np.sort(np.concatenate(values))


def inner_points(layout: Layout) -> np.ndarray:
    """Sequence indices of the FIT pieces' interior points (collocated), (R,)."""
    inner = np.ones(len(layout.u), dtype=bool)
    inner[layout.first] = False
    inner[layout.last] = False
    return np.flatnonzero(inner & (layout.role != CORNER))


def joint_index(knots: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Control-point index of the joints at parameters ``at`` (knots of multiplicity >= 3)."""
    return np.maximum(np.searchsorted(knots, at, side="left") - 1, 0)


@dataclass
class _Rows:
    """Rows of the banded system, each on four consecutive columns (private)."""

    key: list
    first: list
    vals: list
    rhs: list

    def add(self, key, first_col, vals, rhs) -> None:
        vals = np.asarray(vals, dtype=float)
        pad = np.zeros((len(vals), 4))
        pad[:, : vals.shape[1]] = vals
        self.key.append(np.asarray(key))
        self.first.append(np.asarray(first_col))
        self.vals.append(pad)
        self.rhs.append(np.broadcast_to(np.asarray(rhs, dtype=float), (len(vals), 3)))


def _derivative_rows(rows: _Rows, knots, joint, cond, vec, at_start: bool) -> None:
    """End-condition rows of FIT pieces at their joints: C' = vec (TANGENT_END, G2_END),
    C'' = 0 (NATURAL_END, G2_END), each filed under the control point next to (after) the joint."""
    d1, d2 = derivative_rows(knots, joint, at_start)
    step = 1 if at_start else -1
    col0 = joint if at_start else joint - 2
    nat, tan, g2 = cond == NATURAL_END, cond == TANGENT_END, cond == G2_END
    first_d = tan | g2  # C' row next to the joint, C'' row after it (G2_END)
    rows.add(joint[first_d] + step, col0[first_d], d1[first_d], vec[first_d])
    sel = nat | g2
    second = np.where(g2, 2 * step, step)[sel]
    rows.add(joint[sel] + second, col0[sel], d2[sel], 0.0)


def _fixed_rows(rows: _Rows, layout: Layout, j0: np.ndarray) -> np.ndarray:
    """Identity rows of LINE and BLEND pieces' inner control points; returns
    (index, value) pairs to restore exactly after the solve."""
    kind, pts = layout.kind, layout.points
    line = np.flatnonzero(kind == LINE)
    a, b = pts[layout.first[line]], pts[layout.last[line]]
    line_cps = np.stack([a + (b - a) / 3.0, a + (b - a) * (2.0 / 3.0)], axis=1)  # (L, 2, 3)
    line_at = j0[line][:, None] + np.arange(1, 3)
    bl = np.flatnonzero(kind == BLEND_PIECE)
    blend_no = np.cumsum(kind == BLEND_PIECE)[bl] - 1
    blend_cps = layout.blends.control_points[blend_no, 1:5]  # (B, 4, 3)
    blend_at = j0[bl][:, None] + np.arange(1, 5)
    at = np.concatenate([line_at.ravel(), blend_at.ravel()])
    val = np.concatenate([line_cps.reshape(-1, 3), blend_cps.reshape(-1, 3)])
    rows.add(at, at, np.ones((len(at), 1)), val)
    return at, val


def interpolate_layout(layout: Layout) -> NurbsCurve:
    """Interpolating cubic of a whole program: one banded solve, O(n).

    Every FIT piece passes its points exactly (collocation), with its end
    conditions; LINE and BLEND pieces are copied; all pieces meet C0 at
    knots of multiplicity 3.

    Returns
    -------
    NurbsCurve
        Cubic, unit weights, knots on [0, 1] (:func:`piece_knots`), (n, 3)
        control points [m]; the interior joints and the LINE and BLEND
        pieces' control points exactly as designed (the program's two ends
        as the solve gives them, within round-off of the end waypoints).
    """
    knots = piece_knots(layout)
    n = len(knots) - 4
    u, pts = layout.u, layout.points
    joints = np.concatenate([layout.first, layout.last[-1:]])
    jcp = joint_index(knots, u[joints])
    rows = _Rows([], [], [], [])
    # interior joints: identity rows; the program's two ends: collocation rows
    # (the basis there is 1 to round-off), as the plain fit's system has them
    rows.add(jcp[1:-1], jcp[1:-1], np.ones((len(jcp) - 2, 1)), pts[joints[1:-1]])
    end_first, end_values = cubic_basis(knots, u[[0, -1]])
    rows.add(jcp[[0, -1]], end_first, end_values, pts[[0, -1]])
    inner = inner_points(layout)
    first_col, values = cubic_basis(knots, u[inner])
    rows.add(first_col + 1, first_col, values, pts[inner])
    fit = np.flatnonzero(layout.kind == FIT)
    j0, j1 = jcp[:-1], jcp[1:]
    _derivative_rows(rows, knots, j0[fit], layout.start[fit], layout.start_vec[fit], True)
    _derivative_rows(rows, knots, j1[fit], layout.end[fit], layout.end_vec[fit], False)
    fixed_at, fixed_val = _fixed_rows(rows, layout, j0)
    ctrl = solve_rows(rows, n)
    ctrl[jcp[1:-1]] = pts[joints[1:-1]]
    ctrl[fixed_at] = fixed_val
    return cubic_curve(knots, ctrl)


def cubic_curve(knots: np.ndarray, control_points: np.ndarray) -> NurbsCurve:
    """A cubic B-spline (unit weights) as the project's NURBS value."""
    return NurbsCurve(
        degree=DEGREE,
        knots=knots,
        control_points=control_points,
        weights=np.ones(len(control_points)),
    )


def solve_rows(rows: _Rows, n: int) -> np.ndarray:
    """Assemble the rows into LAPACK band storage and solve, (n, 3)."""
    key = np.concatenate(rows.key)
    assert len(key) == n and np.all(np.bincount(key, minlength=n) == 1), (
        "rows must permute the columns"
    )
    first = np.concatenate(rows.first)
    vals = np.concatenate(rows.vals)
    rhs = np.empty((n, 3))
    rhs[key] = np.concatenate(rows.rhs)
    r = np.repeat(key, 4)
    c = (first[:, None] + np.arange(4)).ravel()
    v = vals.ravel()
    nz = v != 0.0
    r, c, v = r[nz], c[nz], v[nz]
    lower, upper = int(max((r - c).max(), 0)), int(max((c - r).max(), 0))
    band = np.zeros((lower + upper + 1, n))
    band[upper + r - c, c] = v
    return solve_banded((lower, upper), band, rhs, check_finite=False)
