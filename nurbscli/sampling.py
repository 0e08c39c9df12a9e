"""From the planned s(t) to servo setpoints: the s -> u map and true chord errors."""

from __future__ import annotations

import numpy as np

from nurbscli.nurbs import NurbsCurve, gauss_arc_lengths
from nurbscli.pathgrid import PathGrid


def param_from_length(grid: PathGrid, s) -> np.ndarray:
    """u(s) by quintic Hermite interpolation of (u, du/ds, d2u/ds2) on the grid, (N,).

    The grid is dense relative to the radius of curvature, so the map is
    accurate to round-off: no Taylor truncation, hence no feed fluctuation.
    """
    s = np.asarray(s, dtype=float)
    gs = grid.s
    j = np.clip(np.searchsorted(gs, s, side="right") - 1, 0, len(gs) - 2)
    h = gs[j + 1] - gs[j]
    t = (s - gs[j]) / h
    u, us, uss = grid.u, grid.u_s, grid.u_ss
    t2 = t * t
    t3 = t2 * t
    t4 = t3 * t
    t5 = t4 * t
    h00 = 1 - 10 * t3 + 15 * t4 - 6 * t5
    h10 = t - 6 * t3 + 8 * t4 - 3 * t5
    h20 = 0.5 * (t2 - 3 * t3 + 3 * t4 - t5)
    h21 = 0.5 * (t3 - 2 * t4 + t5)
    h11 = -4 * t3 + 7 * t4 - 3 * t5
    h01 = 10 * t3 - 15 * t4 + 6 * t5
    out = (
        h00 * u[j]
        + h10 * h * us[j]
        + h20 * h * h * uss[j]
        + h21 * h * h * uss[j + 1]
        + h11 * h * us[j + 1]
        + h01 * u[j + 1]
    )
    lo, hi = grid.u[0], grid.u[-1]
    return np.clip(out, lo, hi)


def chord_errors(curve: NurbsCurve, u: np.ndarray, points: np.ndarray | None = None, newton_steps: int = 3) -> np.ndarray:
    """TRUE chord error of each segment [u_{k-1}, u_k], (N,) [m]; 0 for the first row.

    The largest distance between the arc and its chord, maximized on the
    curve by Newton's method on g(u) = |n(u)|^2/2, n the component of
    C(u) - C(u_{k-1}) normal to the chord (g' = n.C', g'' = |C'_perp|^2 + n.C'').
    """
    u = np.asarray(u, dtype=float)
    p = curve(u) if points is None else points
    p0, p1 = p[:-1], p[1:]
    chord = p1 - p0
    length = np.linalg.norm(chord, axis=1)
    e = chord / np.where(length > 0, length, 1.0)[:, None]
    ua, ub = u[:-1], u[1:]

    def distance(uu):
        pts, d1, d2 = curve.derivatives(uu, 2)
        r = pts - p0
        n = r - np.einsum("ij,ij->i", r, e)[:, None] * e
        return n, d1, d2

    uu = 0.5 * (ua + ub)
    best = np.zeros(len(ua))
    for _ in range(newton_steps):
        n, d1, d2 = distance(uu)
        best = np.maximum(best, np.linalg.norm(n, axis=1))
        d1_perp = d1 - np.einsum("ij,ij->i", d1, e)[:, None] * e
        g1 = np.einsum("ij,ij->i", n, d1)
        g2 = np.einsum("ij,ij->i", d1_perp, d1_perp) + np.einsum("ij,ij->i", n, d2)
        step = np.where(g2 < 0, -g1 / np.where(g2 < 0, g2, -1.0), 0.0)
        uu = np.clip(uu - step, ua, ub)
    n, _, _ = distance(uu)
    best = np.maximum(best, np.linalg.norm(n, axis=1))
    return np.concatenate([[0.0], best])


def segment_arc_lengths(curve: NurbsCurve, u: np.ndarray) -> np.ndarray:
    """Arc length of each segment [u_{k-1}, u_k], (N-1,) [m]."""
    return gauss_arc_lengths(curve, u[:-1], u[1:], nodes=5)


def feed_fluctuation(arc: np.ndarray, ds: np.ndarray, reference: float) -> float:
    """max_k |arc_k - ds_k| / max(ds_k, reference): how far the servo's real
    advance departs from the scheduled one (reference = vmax*T)."""
    return float(np.max(np.abs(arc - ds) / np.maximum(ds, reference))) if len(ds) else 0.0
