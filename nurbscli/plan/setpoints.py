"""The setpoint value: one row per servo cycle, SI units, sample axis first."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, kw_only=True, eq=False)
class Setpoints:
    """Servo-cycle setpoints.

    Attributes
    ----------
    t : (N,) [s]           k*T
    u : (N,)               curve parameter
    s : (N,) [m]           arc length from the start
    xyz : (N, 3) [m]       C(u)
    feed : (N,) [m/s]      scheduled path speed
    accel : (N,) [m/s^2]   scheduled tangential acceleration
    accel_normal : (N,) [m/s^2]  centripetal acceleration v^2*kappa
    jerk : (N,) [m/s^3]    scheduled tangential jerk
    chord_error : (N,) [m] true chord error of the segment ending here (0 first)
    q, dq, ddq : (N, n), optional  joints [rad | m], their rates
    joint_names, joint_units : tuple of str
    """

    t: np.ndarray
    u: np.ndarray
    s: np.ndarray
    xyz: np.ndarray
    feed: np.ndarray
    accel: np.ndarray
    accel_normal: np.ndarray
    jerk: np.ndarray
    chord_error: np.ndarray
    q: np.ndarray | None = None
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None
    joint_names: tuple[str, ...] = field(default=())
    joint_units: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        n = len(self.t)
        if n < 2:
            raise ValueError(f"setpoints: {n} rows, expected at least 2")
        for name in ("u", "s", "feed", "accel", "accel_normal", "jerk", "chord_error"):
            if getattr(self, name).shape != (n,):
                raise ValueError(
                    f"setpoints.{name} has shape {getattr(self, name).shape}, expected ({n},)"
                )
        if self.xyz.shape != (n, 3):
            raise ValueError(f"setpoints.xyz has shape {self.xyz.shape}, expected ({n}, 3)")
        if self.q is not None:
            nj = self.q.shape[1]
            for name in ("q", "dq", "ddq"):
                arr = getattr(self, name)
                if arr is None or arr.shape != (n, nj):
                    raise ValueError(f"setpoints.{name} must have shape ({n}, {nj})")
            if len(self.joint_names) != nj or len(self.joint_units) != nj:
                raise ValueError(f"setpoints: {nj} joints need {nj} joint names and units")

    @property
    def count(self) -> int:
        return len(self.t)

    def with_joints(self, q, dq, ddq, names, units) -> Setpoints:
        from dataclasses import replace

        return replace(
            self, q=q, dq=dq, ddq=ddq, joint_names=tuple(names), joint_units=tuple(units)
        )
