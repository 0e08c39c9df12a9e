"""Where the robot starts (formats-2 section 6): ``start_q``, ``start_from`` and ``approach``.

The start is a joint configuration: given (``--start-q``, job key
``start_q``, units allowed per value) or taken from a previous run's
summary (``--start-from``, ``start_from``: its ``end_q``). Without an
approach it chooses the IK's branch (the path is followed from it instead
of from home); with ``approach`` the setpoints begin with a joint-space move
from it to the IK solution at the first waypoint. Errors name their field
(``{start_q}``), which the shell renders as the option or the job key.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.errors import InputError
from nurbscli.robot.model import Robot
from nurbscli.units import parse_quantity

# Where a joint gives no jerk limit, the approach takes this many times its
# amax per second (formats-2 section 6).
DEFAULT_JERK_PER_ACCEL = 10.0


@dataclass(frozen=True, kw_only=True, eq=False)
class Start:
    """The robot's start: joints q (n,) [rad or m], strictly inside the limits,
    and whether the setpoints begin with the approach move from there."""

    q: np.ndarray
    approach: bool = False

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=float).reshape(-1)
        if q.size == 0 or not np.all(np.isfinite(q)):
            raise InputError(f"start joints {self.q!r}", expected="finite joint values")
        q.setflags(write=False)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "approach", bool(self.approach))


def resolve_start(
    robot: Robot | None, *, start_q=None, start_from: str | None = None, approach: bool = False
) -> Start | None:
    """The validated start of a job, or None (from home, no approach).

    Parameters
    ----------
    robot : the job's robot, or None
    start_q : 'Q1,Q2,...' or a list of values (numbers SI, strings with units)
    start_from : a summary.json path, whose ``end_q`` is the start
    approach : begin with the approach move (needs a start, and vmax and amax
        on every joint)

    Raises
    ------
    InputError (exit 2), naming start_q, start_from, approach or robot: both
    starts given, a start without a robot, an approach without a start or
    without a joint's vmax or amax, a wrong number of values, a value that is
    not a joint value or not strictly inside the joint's limits.
    """
    field = "start_q" if start_q is not None else "start_from"
    if start_q is not None and start_from is not None:
        raise InputError(
            "{start_q} and {start_from} both given",
            expected="one start: the joints, or a previous run's summary",
            fields=("start_q", "start_from"),
        )
    if start_q is None and start_from is None:
        if approach:
            raise InputError(
                "{approach} without a start",
                expected="{start_q} Q1,Q2,... or {start_from} SUMMARY.json",
                fields=("approach", "start_q", "start_from"),
            )
        return None
    if robot is None:
        raise InputError(
            f"{{{field}}} without {{robot}}",
            expected="{robot} ROBOT.yaml: the start is a joint configuration",
            fields=(field, "robot"),
        )
    if start_q is not None:
        q = parse_start_q(start_q, robot)
    else:
        from nurbscli.io.summary_file import read_end_q

        what = f"{{start_from}} {start_from}: end_q"
        end_q = _counted(read_end_q(start_from), robot, field, what)
        q = _inside(robot, np.array(end_q), field, what=what)
    if approach:
        approach_limits(robot)
    return Start(q=q, approach=approach)


def parse_start_q(raw, robot: Robot) -> np.ndarray:
    """'Q1,Q2,...' (or a list) to (n,) joints in SI, one per joint, inside the limits."""
    items = [p.strip() for p in raw.split(",")] if isinstance(raw, str) else raw
    if not isinstance(items, list | tuple):
        raise InputError(
            f"{{start_q}} is {raw!r}", expected="Q1,Q2,... one value per joint", fields="start_q"
        )
    items = _counted(list(items), robot, "start_q")
    q = []
    for i, (value, joint, name) in enumerate(
        zip(items, robot.joints, robot.joint_names, strict=True), 1
    ):
        kind = "angle" if joint.revolute else "length"
        try:
            q.append(parse_quantity(value, kind, what=f"{{start_q}} joint {i} ({name})"))
        except InputError as exc:
            exc.fields = ("start_q", *exc.fields)
            raise
    return _inside(robot, np.array(q), "start_q", items)


def _counted(items: list, robot: Robot, field: str, what: str | None = None) -> list:
    """items, when there is one per joint (``what`` names them in the message)."""
    if len(items) != robot.n:
        what = what or f"{{{field}}}"
        raise InputError(
            f"{what} has {len(items)} values for the {robot.n} joints of {robot.name}",
            expected=f"{robot.n} values, one per joint: {', '.join(robot.joint_names)}",
            fields=field,
        )
    return items


def _inside(robot: Robot, q: np.ndarray, field: str, raw=None, what=None) -> np.ndarray:
    """q unchanged when every joint is strictly inside its limits (``raw``: the
    values as given, for the message; ``what`` names them)."""
    what = what or f"{{{field}}}"
    for i, (v, joint, name) in enumerate(zip(q, robot.joints, robot.joint_names, strict=True), 1):
        lo, hi = joint.limits
        if not lo < v < hi:
            scale, unit = (180.0 / np.pi, "deg") if joint.revolute else (1e3, "mm")
            given = f"{raw[i - 1]!r}" if raw is not None else f"{v * scale:.6g} {unit}"
            raise InputError(
                f"{what} joint {i} ({name}) = {given} is outside its limits "
                f"[{lo * scale:.6g}, {hi * scale:.6g}] {unit}",
                expected="a start strictly inside the joint limits",
                fields=field,
            )
    return q


def approach_limits(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """vmax, amax and jmax (n,) of the approach move: vmax and amax from every
    joint (exit 2 naming the joint that lacks one), jmax the joint's own or
    DEFAULT_JERK_PER_ACCEL x amax per second."""
    for i, (joint, name) in enumerate(zip(robot.joints, robot.joint_names, strict=True), 1):
        missing = [k for k in ("vmax", "amax") if getattr(joint, k) is None]
        if missing:
            raise InputError(
                f"{{approach}}: joint {i} ({name}) of {robot.name} has no {' and no '.join(missing)}",
                expected="vmax and amax on every joint of the robot file (the approach is "
                "planned under them)",
                fields="approach",
            )
    jmax = np.where(np.isfinite(robot.jmax), robot.jmax, DEFAULT_JERK_PER_ACCEL * robot.amax)
    return robot.vmax, robot.amax, jmax
