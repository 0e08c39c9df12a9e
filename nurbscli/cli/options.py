"""Options shared by the commands, declared once (spelling, metavar, help).

Values stay text here: the commands parse them through the one unit parser
(``nurbscli.job.parse_limits``) and the modes' own parsers, whose errors
name the field; the shell renders the field as the option.
"""

from __future__ import annotations

from typing import Annotated

import typer

from nurbscli.modes import (
    AngleUnits,
    Corners,
    EndCondition,
    JointLimitPolicy,
    Orientation,
    Parametrization,
    PlotFormat,
    Scheduler,
    SetpointFormat,
)

# The defaults of the limits, shared with the job file.
DEFAULT_PERIOD = "2ms"
DEFAULT_TOL = "2um"
DEFAULT_VMAX = "500mm/s"


def _opt(flag: str, metavar: str | None, help_text: str, *more: str):
    return typer.Option(flag, *more, metavar=metavar, help=help_text)


Output = Annotated[
    str | None, _opt("-o", "PATH", "Output file; '-' or omitted: stdout.", "--output")
]
Units = Annotated[
    str | None,
    _opt(
        "--units",
        "UNIT",
        "Length unit of the coordinates (default m), e.g. mm; a YAML file's own units key must agree.",
    ),
]
Param = Annotated[
    str | None,
    _opt(
        "--param",
        Parametrization.metavar(),
        "Parametrization: chord (paper eq. 6, default), centripetal or uniform.",
    ),
]
End = Annotated[
    str | None,
    _opt("--end", EndCondition.metavar(), "End conditions: natural (C''=0, default) or tangent."),
]
StartTangent = Annotated[
    str | None, _opt("--start-tangent", "X,Y,Z", "Start direction X,Y,Z (with --end tangent).")
]
EndTangent = Annotated[
    str | None, _opt("--end-tangent", "X,Y,Z", "End direction X,Y,Z (with --end tangent).")
]
CornersOpt = Annotated[
    str | None,
    _opt(
        "--corners",
        Corners.metavar(),
        "What a corner sharper than --corner-angle becomes: smooth (default), stop (an exact stop) "
        "or blend (a curvature-continuous blend within --blend).",
    ),
]
Blend = Annotated[
    str | None,
    _opt(
        "--blend",
        "LENGTH",
        "Corner tolerance of --corners blend: how far from the corner the path passes (default 1mm).",
    ),
]
CornerAngle = Annotated[
    str | None,
    _opt(
        "--corner-angle",
        "ANGLE",
        "A turn above this is a corner for --corners stop/blend (default 30deg).",
    ),
]
FitTol = Annotated[
    str | None,
    _opt(
        "--fit-tol",
        "LENGTH",
        "Approximate the waypoints within this distance (fewer control points), e.g. 0.05mm; "
        "default: interpolate every waypoint.",
    ),
]
AngleUnitsOpt = Annotated[
    str | None,
    _opt(
        "--angle-units",
        AngleUnits.metavar(),
        "Unit of a format-2 CSV's roll,pitch,yaw columns (default rad).",
    ),
]
OrientationOpt = Annotated[
    str | None,
    _opt(
        "--orientation",
        Orientation.metavar(),
        "Tool orientation along the path: free (position only; the default without "
        "orientations), fixed, taught (the default with rpy/quat on the waypoints) or tangent "
        "(held relative to the path's rotation-minimizing frame).",
    ),
]
Wmax = Annotated[
    str | None,
    _opt("--wmax", "ANGULAR_SPEED", "Bound on the tool's angular speed, e.g. 60deg/s."),
]
Alphamax = Annotated[
    str | None,
    _opt(
        "--alphamax",
        "ANGULAR_ACCEL",
        "Bound on the tool's angular acceleration, e.g. 300deg/s^2.",
    ),
]
Period = Annotated[
    str | None, _opt("--period", "TIME", f"Servo period T, e.g. 2ms (default {DEFAULT_PERIOD}).")
]
Tol = Annotated[
    str | None, _opt("--tol", "LENGTH", f"Chord tolerance, e.g. 2um (default {DEFAULT_TOL}).")
]
Vmax = Annotated[
    str | None,
    _opt("--vmax", "SPEED", f"Path speed limit, e.g. 500mm/s (default {DEFAULT_VMAX})."),
]
Amax = Annotated[
    str | None,
    _opt(
        "--amax",
        "ACCEL",
        "Bound on |tool acceleration| (tangential and centripetal), e.g. 5m/s^2. Off unless given.",
    ),
]
Jmax = Annotated[
    str | None, _opt("--jmax", "JERK", "Bound on the tangential jerk, e.g. 200m/s^3; needs --amax.")
]
SchedulerOpt = Annotated[
    str | None,
    _opt(
        "--scheduler",
        Scheduler.metavar(),
        "lookahead (default: time-optimal, chord error guaranteed) or paper (the seed paper's baseline).",
    ),
]
RobotOpt = Annotated[
    str | None,
    _opt("--robot", "ROBOT", "Robot file (D-H): add joint setpoints and honour joint limits."),
]
JointLimits = Annotated[
    str | None,
    _opt(
        "--joint-limits",
        JointLimitPolicy.metavar(),
        "slow (default: lower the feed where a joint needs it) or error (exit 1 at the first violation).",
    ),
]
SetpointFormatOpt = Annotated[
    str | None,
    _opt(
        "--setpoint-format",
        SetpointFormat.metavar(),
        "Setpoint file format: csv (default), npz, or a ROS 2 JointTrajectory as ros2-yaml or "
        "ros2-json (with --robot).",
    ),
]
StartQ = Annotated[
    str | None,
    _opt(
        "--start-q",
        "Q1,Q2,...",
        "The robot's joints at the start, e.g. 0,-90deg,90deg (units allowed; bare numbers "
        "rad or m): the IK follows the path from this branch (with --robot).",
    ),
]
StartFrom = Annotated[
    str | None,
    _opt(
        "--start-from",
        "SUMMARY.json",
        "Start where a previous run ended: its summary's end_q (with --robot).",
    ),
]
Approach = Annotated[
    bool,
    typer.Option(
        "--approach",
        help="Begin with a jerk-limited joint-space move from the start (--start-q or "
        "--start-from) to the first waypoint, at rest at both ends.",
    ),
]
MaxSetpoints = Annotated[
    str | None,
    _opt(
        "--max-setpoints",
        "N",
        "Refuse a schedule of more setpoints than this (default 2e7), before any work.",
    ),
]
Name = Annotated[
    str | None,
    _opt("--name", "NAME", "Job name written into the metadata (titles of plots)."),
]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="No summary line on stderr.")]
PlotFormatOpt = Annotated[
    str, _opt("--format", PlotFormat.metavar(), "Plot format: png (default) or svg.")
]
Dpi = Annotated[
    int, _opt("--dpi", "N", "Resolution of the plots; at 100 each figure is 1100x650 px.")
]


def parse_vector(text: str | None, field: str) -> list[float] | None:
    """Parse 'X,Y,Z' into a 3-vector (or None)."""
    from nurbscli.errors import InputError

    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(
            f"{{{field}}} {text!r} is not three numbers",
            expected="X,Y,Z, e.g. 1,0,0",
            fields=field,
        ) from None
    if len(values) != 3:
        raise InputError(
            f"{{{field}}} {text!r} has {len(values)} components", expected="X,Y,Z", fields=field
        )
    return values
