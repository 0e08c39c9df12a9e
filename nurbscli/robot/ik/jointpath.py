"""The joint path (the result of :func:`nurbscli.robot.ik.solve_path`) and path input checks."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nurbscli.errors import InputError
from nurbscli.robot.ik.settings import IKSettings


@dataclass(frozen=True, kw_only=True, eq=False)
class JointPath:
    """Joints along a path (the IK criterion's optimum at every grid point).

    Attributes
    ----------
    s : (M,) [m] the path's arc-length grid
    q : (M, n) [rad or m] joints at the grid points
    q_s : (M, n) [rad/m or m/m] dq/ds, the exact sensitivity of the optimum
    q_ss : (M, n) [rad/m^2 or 1/m] d2q/ds2, slope of the C2 spline through q_s
    residual : float [m] max position residual |p(q) - x| over the grid
    iterations : int, the most Newton iterations any point's final solve took
    start_distance : float [m] distance from the home pose to the first point
    optimality : float, max optimality residual (range-normalized units)
    settings : IKSettings, those the path was solved with (and joints_at
        polishes with)
    """

    s: np.ndarray
    q: np.ndarray
    q_s: np.ndarray
    q_ss: np.ndarray
    residual: float
    iterations: int
    start_distance: float
    optimality: float = 0.0
    settings: IKSettings = field(default_factory=IKSettings)

    def __post_init__(self) -> None:
        m_pts = np.shape(self.s)[0] if np.ndim(self.s) == 1 else -1
        if m_pts < 1:
            raise InputError(
                f"JointPath s has shape {np.shape(self.s)}", expected="(M,) with M >= 1"
            )
        for name in ("q", "q_s", "q_ss"):
            shape = np.shape(getattr(self, name))
            if len(shape) != 2 or shape[0] != m_pts or shape != np.shape(self.q):
                raise InputError(
                    f"JointPath {name} has shape {shape}", expected=f"({m_pts}, n) like q"
                )
        for name in ("s", "q", "q_s", "q_ss"):
            arr = np.asarray(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)


def validate_path(s, positions) -> tuple[np.ndarray, np.ndarray]:
    """s (M,) and positions (M, 3) as float arrays, checked (InputError)."""
    s = np.asarray(s, dtype=float)
    x = np.asarray(positions, dtype=float)
    if s.ndim != 1 or s.size < 1:
        raise InputError(f"path grid s has shape {s.shape}", expected="(M,) with M >= 1")
    if x.shape != (s.size, 3):
        raise InputError(f"path positions have shape {x.shape}", expected=f"({s.size}, 3)")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(x))):
        raise InputError("the path has non-finite values", expected="finite s and positions")
    if s.size > 1 and not np.all(np.diff(s) > 0):
        k = int(np.argmin(np.diff(s)))
        raise InputError(
            f"path grid s is not strictly increasing at index {k + 1}",
            expected="increasing arc length",
        )
    return s, x
