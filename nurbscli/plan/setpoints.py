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
    quat : (N, 4), optional  the tool orientation [w, x, y, z] (scalar first, signs continuous)
    omega : (N,), optional [rad/s]  the scheduled angular speed |omega_s| * feed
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
    quat: np.ndarray | None = None
    omega: np.ndarray | None = None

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
        if self.quat is not None and (
            self.quat.shape != (n, 4) or self.omega is None or self.omega.shape != (n,)
        ):
            raise ValueError(f"setpoints: quat must be ({n}, 4) with omega ({n},)")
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

    def columns(self) -> dict[str, np.ndarray]:
        """The columns by their names in the setpoint CSV, in its order, (N,) each:
        t, u, s, x, y, z, feed, accel, accel_normal, jerk, chord_error, then
        quat_w..quat_z, omega with an orientation, then q1..qn, dq1..dqn,
        ddq1..ddqn with joints."""
        out = {
            "t": self.t,
            "u": self.u,
            "s": self.s,
            "x": self.xyz[:, 0],
            "y": self.xyz[:, 1],
            "z": self.xyz[:, 2],
            "feed": self.feed,
            "accel": self.accel,
            "accel_normal": self.accel_normal,
            "jerk": self.jerk,
            "chord_error": self.chord_error,
        }
        if self.quat is not None:
            out.update({f"quat_{c}": self.quat[:, i] for i, c in enumerate("wxyz")})
            out["omega"] = self.omega
        if self.q is not None:
            for prefix, arr in (("q", self.q), ("dq", self.dq), ("ddq", self.ddq)):
                out.update({f"{prefix}{j + 1}": arr[:, j] for j in range(arr.shape[1])})
        return out

    def with_orientation(self, quat: np.ndarray, omega: np.ndarray) -> Setpoints:
        from dataclasses import replace

        return replace(self, quat=quat, omega=omega)

    def with_joints(self, q, dq, ddq, names, units) -> Setpoints:
        from dataclasses import replace

        return replace(
            self, q=q, dq=dq, ddq=ddq, joint_names=tuple(names), joint_units=tuple(units)
        )


@dataclass(frozen=True, kw_only=True)
class SetpointMeta:
    """What travels with the setpoints (the CSV's ``#`` lines): the job, its limits, its geometry.

    Attributes
    ----------
    name, scheduler, curve : the job's name, the scheduler's label, the curve file
    period, tol, vmax, amax, jmax : the limits [SI]
    waypoints, control_points : lists of [x, y, z] [m]
    stops : [[t, u], ...] of the interior stops, or None (none)
    robot : the robot's name, or None; joint_vmax .. joint_upper its limits (None: unlimited)
    approach_rows : the number of approach rows at the start, or None (no approach asked for)
    orientation : the orientation mode when not free (the CSV's quat and omega columns), or None
    wmax, alphamax : the angular limits [rad/s, rad/s^2], or None
    """

    name: str | None
    period: float
    tol: float
    vmax: float
    amax: float | None
    jmax: float | None
    scheduler: str
    curve: str | None
    waypoints: list
    control_points: list
    stops: list | None = None
    robot: str | None = None
    joint_vmax: list | None = None
    joint_amax: list | None = None
    joint_lower: list | None = None
    joint_upper: list | None = None
    approach_rows: int | None = None
    orientation: str | None = None
    wmax: float | None = None
    alphamax: float | None = None

    def to_dict(self) -> dict:
        """The metadata lines' keys and values, in the file's order (robot keys only with one)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        if self.stops is None:
            out.pop("stops")
        if self.robot is None:
            for key in ("robot", "joint_vmax", "joint_amax", "joint_lower", "joint_upper"):
                out.pop(key)
        if self.approach_rows is None:
            out.pop("approach_rows")
        if self.orientation is None:
            for key in ("orientation", "wmax", "alphamax"):
                out.pop(key)
        return out
