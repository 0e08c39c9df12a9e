"""The tool's angular limits as a PathLimit of the planner.

With omega_s(s) the tool's world angular velocity per unit arc length and
omega_ss its derivative, the angular velocity is omega_s s' and the angular
acceleration alpha = omega_s s'' + omega_ss s'^2. So

* |omega_s| s' <= wmax is a speed limit per node, and
* |alpha| <= alphamax is, in the plane of omega_s and omega_ss, the circle
  |(A, B)| <= alphamax with A = |omega_s| s'' + c1 s'^2 and B = c2 s'^2
  (c1 = omega_ss . e, c2 = |omega_ss - c1 e|, e = omega_s / |omega_s|): an
  inscribed polygon of linear (s'', s'^2) rows, like the tool's |a|.

After sampling, the servo's view is checked: the angle between consecutive
setpoints' orientations over T (speed) and the second difference of the
rotation vectors over T^2 (acceleration), and the feed lowered where they
exceed the limits by more than the margin.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nurbscli.errors import InputError
from nurbscli.plan.constraints import LinearBounds, PathConstraints, SpeedLimit, Violations
from nurbscli.plan.path_grid import PathGrid
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER


@dataclass(frozen=True, kw_only=True)
class AngularLimits:
    """The tool's angular limits: wmax [rad/s] and alphamax [rad/s^2], None: unlimited."""

    wmax: float | None = None
    alphamax: float | None = None

    def __post_init__(self) -> None:
        for name in ("wmax", "alphamax"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise InputError(f"{{{name}}} is {value!r}", expected="a value > 0", fields=name)

    @property
    def any(self) -> bool:
        return self.wmax is not None or self.alphamax is not None


def alpha_rows(omega_s: np.ndarray, omega_ss: np.ndarray, alphamax: float, edges: int):
    """|omega_s s'' + omega_ss s'^2| <= alphamax as (M, edges) inscribed-polygon rows."""
    w = np.linalg.norm(omega_s, axis=1)
    e = np.divide(omega_s, w[:, None], out=np.zeros_like(omega_s), where=w[:, None] > 0)
    c1 = np.einsum("ij,ij->i", omega_ss, e)
    c2 = np.linalg.norm(omega_ss - c1[:, None] * e, axis=1)
    phi = (np.arange(edges) + 0.5) * (2.0 * np.pi / edges)  # normals round the circle
    cos, sin = np.cos(phi)[None, :], np.sin(phi)[None, :]
    reach = alphamax * np.cos(np.pi / edges)
    return LinearBounds(
        a=cos * w[:, None],
        b=cos * c1[:, None] + sin * c2[:, None],
        c=np.full((1, edges), reach),
        name="alphamax",
    )


def rotation_steps(quat: np.ndarray) -> np.ndarray:
    """(N-1, 3) the rotation vectors of R_{k+1} R_k^T from unit quaternions [w, x, y, z] (N, 4)."""
    w0, v0 = quat[:-1, 0], quat[:-1, 1:]
    w1, v1 = quat[1:, 0], quat[1:, 1:]
    # q1 * conj(q0)
    w = w1 * w0 + np.einsum("ij,ij->i", v1, v0)
    v = -w1[:, None] * v0 + w0[:, None] * v1 - np.cross(v1, v0)
    sign = np.where(w < 0, -1.0, 1.0)
    w, v = w * sign, v * sign[:, None]
    norm = np.linalg.norm(v, axis=1)
    angle = 2.0 * np.arctan2(norm, w)
    scale = np.divide(angle, norm, out=np.full_like(norm, 2.0), where=norm > 1e-300)
    return v * scale[:, None]


def fd_rates(quat: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """What the servo sees: |angle step| / T per segment (N-1,) [rad/s] and
    |second difference of the rotation vectors| / T^2 centred (N-2,) [rad/s^2]."""
    steps = rotation_steps(quat)
    speed = np.linalg.norm(steps, axis=1) / period
    accel = np.linalg.norm(np.diff(steps, axis=0), axis=1) / period**2
    return speed, accel


@dataclass(frozen=True, kw_only=True, eq=False)
class OrientationLimit:
    """wmax and alphamax as a PathLimit on one piece.

    Attributes
    ----------
    limits : AngularLimits
    frames : callable (s, u) -> Frames with ``rot`` (N, 3, 3), ``omega_s``,
        ``omega_ss`` (N, 3): the tool's orientation at the piece's arc
        lengths s [m] (from its start) and curve parameters u
    period : float [s]
    margin : float, the share a finite-difference rate may exceed its limit by
    edges : int, of the alphamax polygon
    """

    limits: AngularLimits
    frames: Callable
    period: float
    margin: float = DEFAULT_PLANNER.joint_check_margin
    edges: int = DEFAULT_PLANNER.accel_polygon_edges

    def on_grid(self, grid: PathGrid) -> PathConstraints:
        f = self.frames(grid.s, grid.u)
        speeds, bounds = (), ()
        if self.limits.wmax is not None:
            w = np.linalg.norm(f.omega_s, axis=1)
            with np.errstate(divide="ignore"):
                limit = np.where(w > 0, self.limits.wmax / w, np.inf)
            speeds = (SpeedLimit(name="wmax", limit=limit),)
        if self.limits.alphamax is not None:
            bounds = (alpha_rows(f.omega_s, f.omega_ss, self.limits.alphamax, self.edges),)
        return PathConstraints(speeds=speeds, bounds=bounds)

    def check(self, sp: Setpoints) -> Violations:
        from scipy.spatial.transform import Rotation

        rot = self.frames(sp.s, sp.u).rot
        xyzw = Rotation.from_matrix(rot).as_quat()
        speed, accel = fd_rates(xyzw[:, [3, 0, 1, 2]], self.period)
        aim = 1.0 + self.margin
        factor = np.ones(len(sp.t))
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.limits.wmax is not None:
                rv = np.where(speed > 0, self.limits.wmax / speed, np.inf)
                factor[1:] = np.minimum(factor[1:], np.where(rv * aim < 1.0, rv, 1.0))
            if self.limits.alphamax is not None:
                ra = np.where(accel > 0, self.limits.alphamax / accel, np.inf)
                acc = np.where(ra * aim < 1.0, np.sqrt(ra), 1.0)
                factor[1:-1] = np.minimum(factor[1:-1], acc)
                factor[2:] = np.minimum(factor[2:], acc)
        bad = np.flatnonzero(factor < 1.0)
        return Violations(index=bad, factor=factor[bad])
