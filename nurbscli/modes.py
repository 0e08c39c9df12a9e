"""The modes of the tool as Enums: one vocabulary for the CLI, the job file and the core.

Each mode's values are its spelling everywhere (``--scheduler paper``,
``scheduler: paper``); :meth:`Mode.parse` turns text into the member or
raises an InputError about the field, which the shell renders as the option
or the job-file key. Adding a mode is adding a member here.
"""

from __future__ import annotations

from enum import StrEnum

from nurbscli.errors import InputError


class Mode(StrEnum):
    """Base of the modes: a str value, parsed with a field-aware error."""

    @classmethod
    def parse(cls, value: object, field: str) -> Mode:
        """The member spelled ``value`` (a member passes through)."""
        if isinstance(value, cls):
            return value
        for member in cls:
            if value == member.value:
                return member
        raise InputError(
            f"{{{field}}} is {shown if len(shown := repr(value)) <= 60 else shown[:57] + '...'}, "
            f"not {cls.noun()}",
            expected=cls.expected(),
            fields=field,
        )

    @classmethod
    def noun(cls) -> str:
        """What a member is, for messages ('a scheduler')."""
        return "a mode"

    @classmethod
    def metavar(cls) -> str:
        """``lookahead|paper``, for help texts."""
        return "|".join(m.value for m in cls)

    @classmethod
    def expected(cls) -> str:
        """``lookahead or paper``, ``chord, centripetal or uniform``."""
        names = [m.value for m in cls]
        return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


class Scheduler(Mode):
    """How the feed is scheduled."""

    LOOKAHEAD = "lookahead"  # time-optimal, every limit guaranteed
    PAPER = "paper"  # the seed paper's per-cycle loop, the baseline

    @classmethod
    def noun(cls) -> str:
        return "a scheduler"


class JointLimitPolicy(Mode):
    """What a joint over its limit does."""

    SLOW = "slow"  # lower the feed where a joint needs it
    ERROR = "error"  # exit 1 at the first violation

    @classmethod
    def noun(cls) -> str:
        return "a joint-limit policy"


class Parametrization(Mode):
    """How waypoints get their curve parameters."""

    CHORD = "chord"  # paper eq. (6)
    CENTRIPETAL = "centripetal"  # Lee 1989
    UNIFORM = "uniform"

    @classmethod
    def noun(cls) -> str:
        return "a parametrization"


class EndCondition(Mode):
    """The fit's end conditions."""

    NATURAL = "natural"  # C'' = 0
    TANGENT = "tangent"  # C' along given (or estimated) directions

    @classmethod
    def noun(cls) -> str:
        return "an end condition"


class PlotFormat(Mode):
    """The plots' file format."""

    PNG = "png"
    SVG = "svg"

    @classmethod
    def noun(cls) -> str:
        return "a plot format"


class Corners(Mode):
    """What a taught corner (a turn above the corner angle) becomes."""

    SMOOTH = "smooth"  # passed smoothly, as any other waypoint
    STOP = "stop"  # an exact stop: the path is C0 there and the feed 0
    BLEND = "blend"  # a curvature-continuous blend within the blend tolerance

    @classmethod
    def noun(cls) -> str:
        return "a corner mode"


class AngleUnits(Mode):
    """The unit of bare angles in a waypoint CSV's orientation columns."""

    RAD = "rad"
    DEG = "deg"

    @classmethod
    def noun(cls) -> str:
        return "an angle unit"


class SetpointFormat(Mode):
    """The setpoint file's format (formats-2 section 5)."""

    CSV = "csv"  # nurbs-setpoints, the default
    NPZ = "npz"  # one float64 array per CSV column, unrounded, and the metadata
    ROS2_YAML = "ros2-yaml"  # trajectory_msgs/msg/JointTrajectory as YAML
    ROS2_JSON = "ros2-json"  # the same message as JSON

    @classmethod
    def noun(cls) -> str:
        return "a setpoint format"

    @property
    def suffix(self) -> str:
        """The file name's extension: ``.csv``, ``.npz``, ``.yaml``, ``.json``."""
        return {"csv": ".csv", "npz": ".npz", "ros2-yaml": ".yaml", "ros2-json": ".json"}[self]

    @property
    def needs_robot(self) -> bool:
        """A JointTrajectory holds joints: the ROS 2 formats need a robot."""
        return self in (SetpointFormat.ROS2_YAML, SetpointFormat.ROS2_JSON)

    @classmethod
    def of_suffix(cls, suffix: str) -> SetpointFormat | None:
        """The format an output file's extension names (``.yml`` too), or None."""
        names = {".csv": cls.CSV, ".npz": cls.NPZ, ".yaml": cls.ROS2_YAML, ".yml": cls.ROS2_YAML}
        return {**names, ".json": cls.ROS2_JSON}.get(suffix.lower())


class Orientation(Mode):
    """How the tool's orientation follows the path (formats-2 sections 1 and 2)."""

    FREE = "free"  # position only: the orientation is the IK criterion's
    FIXED = "fixed"  # the first waypoint's orientation (or the robot's at home) throughout
    TAUGHT = "taught"  # each taught orientation at its waypoint, C2 in arc length between
    TANGENT = "tangent"  # held relative to the path's rotation-minimizing frame

    @classmethod
    def noun(cls) -> str:
        return "an orientation mode"
