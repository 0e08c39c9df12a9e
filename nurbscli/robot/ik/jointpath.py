"""The joint path (the result of :func:`nurbscli.robot.ik.solve_path`) and path input checks."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from nurbscli.errors import InputError
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.model import POSITION_TASK

# Rotation matrices given as orientations must be orthonormal (det +1) to this
# (a matrix typed with seven digits passes) ...
_ORTHONORMAL_TOL = 1e-6
# ... and are projected onto SO(3) when they are farther than this from it
# (the orientation rows would converge to the nearest rotation anyway, the
# polar factor; the projection makes the residuals relative to it).
_PROJECT_TOL = 1e-12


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
    task : tuple of str, the task components followed (('x', 'y', 'z')
        without orientations)
    orientation_residual : float [rad] max orientation residual over the
        grid (0 for a position task): the angle between the reached and the
        commanded tool frame for a full pose, the controlled component's
        angle otherwise
    start_angle : float [rad] rotation from the home pose's tool frame to the
        first point's commanded one (0 for a position task)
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
    task: tuple[str, ...] = POSITION_TASK
    orientation_residual: float = 0.0
    start_angle: float = 0.0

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


@dataclass(frozen=True, kw_only=True, eq=False)
class PathPoints:
    """The points of a path as the IK steps use them.

    Attributes
    ----------
    s : (M,) [m] arc length
    x : (M, 3) [m] tool-point positions (for the messages)
    xt : (k, M) targets, component-major (:mod:`~nurbscli.robot.ik.targets`)
    """

    s: np.ndarray
    x: np.ndarray
    xt: np.ndarray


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


def validate_orientations(rot, count: int, what: str = "path orientations") -> np.ndarray:
    """(count, 3, 3) rotation matrices from rotation matrices (count, 3, 3)
    or quaternions (count, 4), scalar last as scipy's; checked (InputError)
    and projected onto SO(3) where they are off it by more than round-off."""
    arr = np.asarray(rot, dtype=float)
    if arr.shape not in ((count, 3, 3), (count, 4)):
        raise InputError(
            f"{what} have shape {arr.shape}",
            expected=f"({count}, 3, 3) rotation matrices or ({count}, 4) quaternions [x, y, z, w]",
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what} have non-finite values", expected="finite rotations")
    if arr.shape == (count, 4):
        norm = np.linalg.norm(arr, axis=1)
        if count and not np.all(norm > 1e-9):
            i = int(np.argmin(norm))
            raise InputError(f"{what}: quaternion {i} is zero", expected="a unit quaternion")
        return Rotation.from_quat(arr).as_matrix() if count else np.zeros((0, 3, 3))
    if count == 0:
        return arr
    gram = arr.transpose(0, 2, 1) @ arr - np.eye(3)
    err = np.max(np.abs(gram), axis=(1, 2))
    c0, c1, c2 = arr[:, :, 0], arr[:, :, 1], arr[:, :, 2]
    det = np.einsum("ni,ni->n", c0, np.cross(c1, c2))
    bad = (err > _ORTHONORMAL_TOL) | (det <= 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(
            f"{what}: matrix {i} is not a rotation (|R^T R - I| = {err[i]:.3g}, det {det[i]:.3g})",
            expected=f"orthonormal matrices with det +1 (to {_ORTHONORMAL_TOL:g})",
        )
    off = err > _PROJECT_TOL
    if not off.any():
        return arr
    out = arr.copy()
    out[off] = Rotation.from_matrix(arr[off]).as_matrix()
    return out
