"""The chord speed limit: how fast a servo step may be and keep its chord error within tol."""

from __future__ import annotations

import numpy as np

from nurbscli.plan.grid import PathGrid
from nurbscli.plan.limits import Limits
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings
from nurbscli.plan.topp import variable_min_filter


def chord_speed_limit(kappa_window: np.ndarray, tol: float, period: float) -> np.ndarray:
    """Speed with chord error exactly tol on a circle of curvature kappa, (M,) [m/s].

    v = 2*rho*acos(1 - tol/rho)/T, written 4*rho*asin(sqrt(tol/(2*rho)))/T
    to keep its precision on large radii; unbounded where 2*rho <= tol.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = 1.0 / kappa_window
        x = np.clip(tol / (2.0 * rho), 0.0, 1.0)
        v = 4.0 * rho * np.arcsin(np.sqrt(x)) / period
    return np.where((kappa_window > 0) & (x < 1.0), v, np.inf)


def peak_curvature(kappa: np.ndarray) -> np.ndarray:
    """Curvature with each local maximum raised to its parabola's vertex, (M,).

    A peak that falls between two nodes is higher than either; the vertex
    of the parabola through the three nodes around it estimates it.
    """
    k0, k1, k2 = kappa[:-2], kappa[1:-1], kappa[2:]
    curv = 2.0 * k1 - k0 - k2
    peak = (k1 >= k0) & (k1 >= k2) & (curv > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        top = k1 + (k2 - k0) ** 2 / (8.0 * curv)
    out = kappa.copy()
    out[1:-1] = np.where(peak, np.maximum(k1, top), k1)
    return out


def window_max(values: np.ndarray, s: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """out[i] = max{values[j] : |s[i] - s[j]| <= radius[j]}, (M,)."""
    return -variable_min_filter(-values, s, radius)


def chord_limit_on_grid(
    grid: PathGrid, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> np.ndarray:
    """The chord speed limit at each node, (M,) [m/s].

    The exact circle relation with tol' = tol*(1 - chord_tol_margin) and
    rho_min the smallest radius of curvature within one step of the node
    (the step at the node's own chord speed, an upper bound of the final one;
    curvature peaks between nodes raised to their parabola's vertex).
    """
    tol_plan = limits.tol * (1.0 - settings.chord_tol_margin)
    step = (
        np.minimum(limits.vmax, chord_speed_limit(grid.kappa, tol_plan, limits.period))
        * limits.period
    )
    kappa_win = window_max(peak_curvature(grid.kappa), grid.s, step)
    return chord_speed_limit(kappa_win, tol_plan, limits.period)
