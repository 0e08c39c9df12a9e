"""Figures of merit of a run, as typed values built in one place, and their renderings.

:class:`Summary` is what ``summary.json`` holds (``to_dict`` keeps its keys
and their order), with :class:`JointSummary` for a robot and
:class:`ConstantFeedSummary` for ``nurbs run``'s comparison; the one-line
renderings for stderr are :func:`human_line` and :func:`run_line`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from nurbscli.constants import BIND_FRACTION, START_DISTANCE_NOTE
from nurbscli.plan.limits import Limits
from nurbscli.plan.setpoints import Setpoints


@dataclass(frozen=True, kw_only=True)
class JointExtreme:
    """One joint's range and largest finite-difference rates over the run."""

    min: float
    max: float
    max_abs_speed: float
    max_abs_accel: float
    unit: str


@dataclass(frozen=True, kw_only=True)
class JointSummary:
    """The robot's part of the summary."""

    robot: str
    ik_max_residual: float
    ik_iterations: int
    ik_optimality: float
    start_distance: float
    joint_extremes: dict[str, JointExtreme]
    joint_binding_share: dict[str, float]
    start: str = "home"  # where the robot starts: 'home' or 'the start' (not in to_dict)

    def to_dict(self) -> dict:
        return {
            "robot": self.robot,
            "ik_max_residual": self.ik_max_residual,
            "ik_iterations": self.ik_iterations,
            "ik_optimality": self.ik_optimality,
            "start_distance": self.start_distance,
            "joint_extremes": {k: vars(v).copy() for k, v in self.joint_extremes.items()},
            "joint_binding_share": dict(self.joint_binding_share),
        }


@dataclass(frozen=True, kw_only=True)
class ConstantFeedSummary:
    """The paper's Fig. 7 comparison: the same path at constant feed vmax."""

    max_chord_error: float
    time_of_max_chord_error: float
    s_of_max_chord_error: float
    duration: float
    chord_error_over_tol: int


@dataclass(frozen=True, kw_only=True)
class EndPose:
    """The tool's pose at the last setpoint (world frame): xyz [m] and the
    orientation as a unit quaternion [w, x, y, z] (scalar first, w >= 0)."""

    xyz: list[float]
    quat: list[float]

    def __post_init__(self) -> None:
        if len(self.xyz) != 3 or len(self.quat) != 4:
            raise ValueError(f"EndPose: xyz {self.xyz!r}, quat {self.quat!r}")

    def to_dict(self) -> dict:
        return {"xyz": list(self.xyz), "quat": list(self.quat)}


# Summary keys written only when known (a robot's): formats-2 section 10.
OPTIONAL_KEYS = (
    "end_q",
    "end_pose",
    "approach_duration",
    "max_orientation_residual",
    "max_omega",
    "fd_omega_max",
)


@dataclass(frozen=True, kw_only=True)
class Summary:
    """What a run did: durations, extremes (scheduled and seen by the servo), what binds."""

    scheduler: str
    duration: float
    setpoints: int
    path_length: float
    period: float
    tol: float
    vmax: float
    amax: float | None
    jmax: float | None
    max_chord_error: float
    chord_error_over_tol: int
    max_feed: float
    max_accel: float
    max_jerk: float
    binding_share: dict[str, float]
    time_optimal_bound: float | None
    ratio_to_optimum: float | None
    feed_fluctuation: float
    fd_speed_max: float
    fd_accel_max: float
    fd_jerk_max: float
    binding_spans: dict[str, list[list[float]]]
    scheduled_max_feed: float = 0.0
    scheduled_max_accel: float = 0.0
    scheduled_max_jerk: float = 0.0
    interior_stops: int = 0
    dwell_total: float = 0.0
    joints: JointSummary | None = None
    name: str | None = None
    constant_feed: ConstantFeedSummary | None = field(default=None)
    end_q: list[float] | None = None  # [rad or m] the joints at the last setpoint
    end_pose: EndPose | None = None
    approach_duration: float | None = None  # [s] of the approach move before the path
    max_orientation_residual: float | None = None  # [rad] the IK's, with an orientation
    max_omega: float | None = None  # [rad/s] the larger of scheduled and fd
    fd_omega_max: float | None = None  # [rad/s] angle steps of the quaternions / T

    def to_dict(self) -> dict:
        """The ``summary.json`` document (JSON-ready, SI units)."""
        out = {
            k: getattr(self, k)
            for k in self.__dataclass_fields__
            if k not in ("joints", "name", "constant_feed")
            and not (k in OPTIONAL_KEYS and getattr(self, k) is None)
        }
        if self.end_pose is not None:
            out["end_pose"] = self.end_pose.to_dict()
        out["binding_share"] = dict(self.binding_share)
        out["binding_spans"] = {k: [list(s) for s in v] for k, v in self.binding_spans.items()}
        if self.joints is not None:
            out.update(self.joints.to_dict())
        if self.name is not None:
            out["name"] = self.name
        if self.constant_feed is not None:
            out["constant_feed"] = vars(self.constant_feed).copy()
        return out

    def named(self, name: str, constant_feed: ConstantFeedSummary | None) -> Summary:
        return replace(self, name=name, constant_feed=constant_feed)


def servo_differences(sp: Setpoints, period: float) -> tuple[float, float, float]:
    """What the servo sees: the largest finite differences of the samples.

    Speed |x_{k+1}-x_k|/T, acceleration |second difference of x|/T^2 and
    jerk |third difference of s|/T^3.
    """
    x = sp.xyz
    speed = float(np.max(np.linalg.norm(np.diff(x, axis=0), axis=1)) / period)
    accel = float(np.max(np.linalg.norm(np.diff(x, 2, axis=0), axis=1), initial=0.0) / period**2)
    jerk = float(np.max(np.abs(np.diff(sp.s, 3)), initial=0.0) / period**3)
    return speed, accel, jerk


def feed_fluctuation(arc: np.ndarray, ds: np.ndarray, reference: float) -> float:
    """max_k |arc_k - ds_k| / max(ds_k, reference): how far the servo's real
    advance departs from the scheduled one (reference = vmax*T)."""
    return float(np.max(np.abs(arc - ds) / np.maximum(ds, reference))) if len(ds) else 0.0


def binding_masks(
    sp: Setpoints, limits: Limits, speeds=(), s_grid: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """Where each limit binds: {name: (N,) bool}, within BIND_FRACTION of it.

    ``speeds`` are the planner's named speed limits on the grid ``s_grid``.
    """
    near = 1.0 - BIND_FRACTION
    masks = {"vmax": sp.feed >= near * limits.vmax}
    for speed in speeds:
        if speed.name != "vmax":
            lim = np.interp(sp.s, s_grid, np.minimum(speed.limit, 1e300))
            masks[speed.name] = sp.feed >= near * lim
    if limits.amax is not None:
        masks["amax"] = np.hypot(sp.accel, sp.accel_normal) >= near * limits.amax
    if limits.jmax is not None:
        masks["jmax"] = np.abs(sp.jerk) >= near * limits.jmax
    return masks


def binding_shares(masks: dict) -> dict[str, float]:
    """Share of setpoints at which each limit binds."""
    return {name: float(np.mean(mask)) for name, mask in masks.items()}


def binding_spans(t: np.ndarray, masks: dict, top: int = 3) -> dict[str, list[list[float]]]:
    """For each limit, its longest binding stretches as [t_start, t_end] [s], in time order."""
    spans = {}
    for name, mask in masks.items():
        if not mask.any():
            continue
        edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
        starts = np.flatnonzero(edges == 1)
        ends = np.flatnonzero(edges == -1) - 1
        order = np.argsort(ends - starts)[::-1][:top]
        spans[name] = [[float(t[starts[i]]), float(t[ends[i]])] for i in sorted(order)]
    return spans


def summarize(
    sp: Setpoints,
    limits: Limits,
    *,
    scheduler: str,
    fluctuation: float,
    lower_bound: float | None,
    masks: dict[str, np.ndarray],
    joint_masks: dict[str, np.ndarray] | None = None,
    joints: JointSummary | None = None,
    stops: int = 0,
    dwell_rows: int = 0,
) -> Summary:
    """The summary of one interpolation (SI units).

    Every extreme (feed, |a|, jerk) is the larger of the scheduled value and
    what the servo sees (the finite differences of the samples); both are
    kept (``scheduled_max_*`` and ``fd_*``), so the summary never claims less
    than the samples show.
    """
    amag = np.hypot(sp.accel, sp.accel_normal)
    duration = float(sp.t[-1])
    shares = binding_shares(masks)
    spans = binding_spans(sp.t, masks)
    if joint_masks is not None:
        # the joints' own finite-difference masks win over the planner's
        # joint speed limit, which only says where the plan expected them
        shares.update(binding_shares(joint_masks))
        spans.update(binding_spans(sp.t, joint_masks))
    fd_speed, fd_accel, fd_jerk = servo_differences(sp, limits.period)
    return Summary(
        scheduler=scheduler,
        duration=duration,
        setpoints=int(sp.count),
        path_length=float(sp.s[-1]),
        period=limits.period,
        tol=limits.tol,
        vmax=limits.vmax,
        amax=limits.amax,
        jmax=limits.jmax,
        max_chord_error=float(sp.chord_error.max()),
        chord_error_over_tol=int(np.count_nonzero(sp.chord_error > limits.tol)),
        max_feed=max(float(sp.feed.max()), fd_speed),
        max_accel=max(float(amag.max()), fd_accel),
        max_jerk=max(float(np.abs(sp.jerk).max()), fd_jerk),
        binding_share=shares,
        time_optimal_bound=lower_bound,
        ratio_to_optimum=(duration / lower_bound) if lower_bound else None,
        feed_fluctuation=fluctuation,
        fd_speed_max=fd_speed,
        fd_accel_max=fd_accel,
        fd_jerk_max=fd_jerk,
        binding_spans=spans,
        scheduled_max_feed=float(sp.feed.max()),
        scheduled_max_accel=float(amag.max()),
        scheduled_max_jerk=float(np.abs(sp.jerk).max()),
        interior_stops=stops,
        dwell_total=dwell_rows * limits.period,
        joints=joints,
    )


def human_line(summary: Summary) -> str:
    """One line for stderr."""
    binds = ", ".join(f"{k} {v:.0%}" for k, v in summary.binding_share.items() if v > 0) or "none"
    text = (
        f"{summary.scheduler}: {summary.duration:.3f} s, {summary.setpoints} setpoints, "
        f"{summary.path_length * 1e3:.1f} mm; max chord error {summary.max_chord_error * 1e6:.3f} um "
        f"(tol {summary.tol * 1e6:.3g} um); max feed {summary.max_feed * 1e3:.1f} mm/s, "
        f"|a| {summary.max_accel:.3g} m/s^2, jerk {summary.max_jerk:.3g} m/s^3; binds: {binds}"
    )
    if summary.ratio_to_optimum:
        # the bound has no jerk limit: a jerk-limited run is compared with the
        # acceleration-limited optimum, and says so
        bound = "the no-jerk bound" if summary.jmax else "optimum"
        text += f"; {summary.ratio_to_optimum:.4f}x {bound}"
    text += f"; fluctuation {summary.feed_fluctuation:.1e}"
    return text + start_note(summary)


def run_line(summary: Summary) -> str:
    """The short human summary of `nurbs run`."""

    def stretch(a: float, b: float) -> str:
        first, last = f"{a:.2f}", f"{b:.2f}"
        return f"{first} s" if first == last else f"{first}-{last} s"

    where = (
        "; ".join(
            f"{k} at " + ", ".join(stretch(a, b) for a, b in v)
            for k, v in summary.binding_spans.items()
        )
        or "no limit binds"
    )
    cf = summary.constant_feed
    text = (
        f"{summary.name}: {summary.duration:.3f} s, {summary.setpoints} setpoints, "
        f"max chord error {summary.max_chord_error * 1e6:.3f} um (tol {summary.tol * 1e6:.3g} um"
    )
    if cf is not None:
        text += f"; constant feed: {cf.max_chord_error * 1e6:.3f} um at {cf.time_of_max_chord_error:.3f} s"
    text += f"); binds (longest stretches): {where}"
    return text + start_note(summary)


def start_note(summary: Summary) -> str:
    """'; the robot at home is ... from the first waypoint' when it is far enough
    to matter, or '; approach T s' when the setpoints begin with the approach."""
    if summary.approach_duration:
        return f"; approach {summary.approach_duration:.3f} s"
    start = None if summary.joints is None else summary.joints.start_distance
    if start is None or not start > START_DISTANCE_NOTE:
        return ""
    where = summary.joints.start
    return f"; the robot at {where} is {start * 1e3:.1f} mm from the first waypoint: move it there first"
