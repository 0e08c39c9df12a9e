"""The taught orientations of a fit: the mode chosen, gaps filled, signs made continuous.

Quaternions are scalar first [w, x, y, z] here as in the files; scipy's
Rotation is scalar last, so every conversion reorders explicitly
(:func:`to_scipy`, :func:`from_scipy`; scipy 1.11 has no ``scalar_first``).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from nurbscli.errors import InputError
from nurbscli.modes import Orientation


def to_scipy(quat: np.ndarray) -> np.ndarray:
    """[w, x, y, z] rows to scipy's [x, y, z, w], (N, 4)."""
    q = np.asarray(quat, dtype=float).reshape(-1, 4)
    return q[:, [1, 2, 3, 0]]


def from_scipy(quat: np.ndarray) -> np.ndarray:
    """scipy's [x, y, z, w] rows to [w, x, y, z], (N, 4)."""
    q = np.asarray(quat, dtype=float).reshape(-1, 4)
    return q[:, [3, 0, 1, 2]]


def continuous_signs(quat: np.ndarray) -> np.ndarray:
    """The same rotations with each quaternion's sign chosen so that consecutive
    rows have a non-negative dot product (the first row with w >= 0), (N, 4)."""
    q = np.array(quat, dtype=float).reshape(-1, 4)
    if len(q) == 0:
        return q
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate([[q[0, 0] < 0], dots < 0])
    sign = np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)
    return q * sign[:, None]


def choose_mode(mode: Orientation | str | None, oriented: bool) -> Orientation:
    """The orientation mode: the one asked for, else taught with orientations, free without."""
    if mode is None:
        return Orientation.TAUGHT if oriented else Orientation.FREE
    mode = Orientation.parse(mode, "orientation")
    if mode is Orientation.TAUGHT and not oriented:
        raise InputError(
            "{orientation} taught, but no waypoint carries an orientation",
            expected="rpy or quat on the waypoints, or {orientation} fixed, tangent or free",
            fields="orientation",
        )
    return mode


def filled(quat: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Every row an orientation: a row not given (NaN) is the shortest-arc
    interpolation of its given neighbours at its parameter (the nearest one
    beyond the first or last given), signs continuous, (k, 4) [w, x, y, z]."""
    q = np.asarray(quat, dtype=float)
    given = np.flatnonzero(~np.isnan(q).all(axis=1))
    out = q.copy()
    if given.size == 1:
        out[:] = q[given[0]]
    elif given.size < len(q):
        u = np.clip(params, params[given[0]], params[given[-1]])
        slerp = Slerp(params[given], Rotation.from_quat(to_scipy(q[given])))
        out = from_scipy(slerp(u).as_quat())
        out[given] = q[given]
    return continuous_signs(out / np.linalg.norm(out, axis=1)[:, None])


def fit_orientations(mode: Orientation, arrival, departure, params: np.ndarray):
    """(orientations, departures) of the kept waypoints for ``mode``, or (None, None).

    ``fixed`` holds the first given orientation at every waypoint; ``taught``
    and ``tangent`` keep the taught ones (gaps filled). Without any given
    orientation (fixed or tangent: the robot's at home then) both are None.
    """
    if mode is Orientation.FREE or arrival is None or np.isnan(arrival).all():
        return None, None
    arr = filled(arrival, params)
    dep = np.where(np.isnan(departure), arr, departure)
    if mode is Orientation.FIXED:
        arr = np.broadcast_to(arr[0], arr.shape).copy()
        dep = arr.copy()
    sign = np.where(np.einsum("ij,ij->i", dep, arr) < 0, -1.0, 1.0)
    return arr, dep * sign[:, None]
