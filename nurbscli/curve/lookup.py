"""Interval lookup for sorted queries, the inner step of every per-setpoint evaluation."""

from __future__ import annotations

import numpy as np


def right_index(edges: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``np.searchsorted(edges, x, side="right")`` for non-decreasing x, (N,) int.

    Setpoints are sorted and outnumber the grid nodes several times over, so
    it is cheaper to place the M edges among the N queries (M binary
    searches) and repeat each count over its run of queries than to run N
    binary searches.
    """
    # edges[k] <= x[i] iff i >= first_after[k]
    first_after = np.searchsorted(x, edges, side="left")
    runs = np.diff(first_after, prepend=0, append=len(x))
    return np.repeat(np.arange(len(edges) + 1), runs)


def interval_index(edges: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``np.searchsorted(edges, x, side="right")``, through :func:`right_index`
    when x is long and non-decreasing (the check is one cheap pass)."""
    x = np.asarray(x, dtype=float)
    if len(x) > 4 * len(edges) and np.all(x[1:] >= x[:-1]):
        return right_index(edges, x)
    return np.searchsorted(edges, x, side="right")
