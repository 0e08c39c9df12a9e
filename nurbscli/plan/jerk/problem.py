"""What the jerk-limited planner honours, on a grid, and how it moves to a finer grid.

Every limit of the acceleration-limited planner is kept: a speed limit per
node and rows a*s'' + b*s'^2 <= c per node (the |a| circle as
CirclePolygon, the joints' amax as LinearBounds). Added: the tangential
jerk |s'''| <= jmax and the JerkBounds rows (the joints' jerk,
|q'''| = |v (q_s k + 3 q_ss a + q_sss x)| <= jmax_j with k = da/ds, x = s'^2).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from nurbscli.plan.constraints import CirclePolygon, JerkBounds, LinearBounds


def columns_at(s_old: np.ndarray, s_new: np.ndarray, arr) -> np.ndarray:
    """Per-node rows (M, R) linearly interpolated to new nodes, (N, R); rows
    shared by every node ((1, R) or fewer dimensions) unchanged."""
    arr = np.asarray(arr, dtype=float)
    if arr.ndim < 2 or arr.shape[0] == 1:
        return arr
    return np.column_stack([np.interp(s_new, s_old, arr[:, r]) for r in range(arr.shape[1])])


@dataclass(frozen=True, kw_only=True, eq=False)
class InnerNodes:
    """Nodes inside rest pieces, whose limits bind the piece's moving end.

    On a rest piece of length d1 from rest, at distance d = r*d1 from the
    rest node, x = x_m r^(4/3) and a = a_m r^(1/3) (constant jerk), so a row
    A a + B x <= C there is (A r^(1/3)) a_m + (B r^(4/3)) x_m <= C at the
    moving node m, and a speed limit w is x_m <= w^2 r^(-4/3).

    Attributes
    ----------
    host : (K,) int    LP-grid index of the moving node of each inner node's piece
    ratio : (K,)       r = d/d1 in (0, 1)
    problem : JerkProblem  the inner nodes' limits (speed limits, rows)
    """

    host: np.ndarray
    ratio: np.ndarray
    problem: JerkProblem


@dataclass(frozen=True, kw_only=True, eq=False)
class JerkProblem:
    """The planning problem on one grid.

    Attributes
    ----------
    s : (M,) [m]              nodes
    speed_limit : (M,) [m/s]  per-node bound on s' (vmax, chord, joint vmax, feeds)
    bounds : tuple            CirclePolygon / LinearBounds rows in (s'', s'^2) per node
    jerks : tuple             JerkBounds rows per node (the joints' jerk)
    jmax : float or None      [m/s^3] bound on |s'''|
    amax : float or None      [m/s^2] the Cartesian |a| bound (prunes redundant rows)
    kappa_at : callable, optional
        s (N,) -> curvature (N,) [1/m] exactly from the curve, for new nodes
        (else the curvature is interpolated linearly).
    inner : InnerNodes or None (on the LP grid)
    """

    s: np.ndarray
    speed_limit: np.ndarray
    bounds: tuple = ()
    jerks: tuple = ()
    jmax: float | None = None
    amax: float | None = None
    kappa_at: Callable[[np.ndarray], np.ndarray] | None = None
    inner: InnerNodes | None = None

    def at(self, s_new: np.ndarray) -> JerkProblem:
        """The problem on new nodes (the LP grid: the old nodes, some left out, and more).

        Speed limits are interpolated linearly between old nodes (old nodes
        keep theirs exactly), row coefficients likewise, curvature exactly
        when kappa_at is given.
        """
        s_old = self.s
        speed = np.interp(s_new, s_old, self.speed_limit)
        old = np.minimum(np.searchsorted(s_new, s_old), len(s_new) - 1)
        same = s_new[old] == s_old
        speed[old[same]] = self.speed_limit[same]  # exactly at the old nodes
        jerks = tuple(
            JerkBounds(**{f: columns_at(s_old, s_new, getattr(j, f)) for f in "kaxc"}, name=j.name)
            for j in self.jerks
        )
        return replace(
            self,
            s=s_new,
            speed_limit=speed,
            bounds=tuple(self._bound_at(b, s_new) for b in self.bounds),
            jerks=jerks,
            inner=None,
        )

    def _bound_at(self, b, s_new):
        if isinstance(b, CirclePolygon):
            kappa = (
                self.kappa_at(s_new)
                if self.kappa_at is not None
                else np.interp(s_new, self.s, b.kappa)
            )
            return replace(b, kappa=kappa)
        if isinstance(b, LinearBounds):
            s_old = self.s
            return LinearBounds(
                a=columns_at(s_old, s_new, b.a),
                b=columns_at(s_old, s_new, b.b),
                c=columns_at(s_old, s_new, b.c),
                name=b.name,
            )
        raise TypeError(f"the jerk-limited planner takes CirclePolygon or LinearBounds, not {b!r}")

    def take(self, idx: np.ndarray) -> JerkProblem:
        """The problem on a subset of its nodes (sorted indices)."""
        return replace(
            self,
            s=self.s[idx],
            speed_limit=self.speed_limit[idx],
            bounds=tuple(b.take(idx) for b in self.bounds),
            jerks=tuple(j.take(idx) for j in self.jerks),
            inner=None,
        )
