"""Job files (YAML): what `nurbs run` needs to do fit, interpolate, IK and plots."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from nurbscli.errors import InputError, key_label, option_label, warn
from nurbscli.io.atomic import read_text
from nurbscli.io.yamlsafe import key_lines, load_yaml, reject_unknown_keys, require_kind
from nurbscli.modes import (
    AngleUnits,
    Corners,
    EndCondition,
    JointLimitPolicy,
    Orientation,
    Parametrization,
    Scheduler,
    SetpointFormat,
)
from nurbscli.units import QUANTITY_FIELDS, parse_quantity

# the job keys whose values are modes, and their vocabularies
MODE_KEYS = {
    "scheduler": Scheduler,
    "end": EndCondition,
    "param": Parametrization,
    "joint_limits": JointLimitPolicy,
    "corners": Corners,
    "angle_units": AngleUnits,
    "setpoint_format": SetpointFormat,
    "orientation": Orientation,
}

JOB_FORMAT = "nurbs-job/1"
JOB_KEYS = {
    "format",
    "name",
    "waypoints",
    "robot",
    "period",
    "tol",
    "vmax",
    "amax",
    "jmax",
    "scheduler",
    "units",
    "end",
    "param",
    "start_tangent",
    "end_tangent",
    "vstep",
    "joint_limits",
    "corners",
    "blend",
    "corner_angle",
    "fit_tol",
    "angle_units",
    "setpoint_format",
    "start_q",
    "start_from",
    "approach",
    "max_setpoints",
    "orientation",
    "wmax",
    "alphamax",
}


@dataclass(frozen=True, kw_only=True)
class Job:
    """A job, values still as written (strings with units allowed); paths resolved."""

    name: str
    waypoints: str
    robot: str | None = None
    period: object = "2ms"
    tol: object = "2um"
    vmax: object = "500mm/s"
    amax: object = None
    jmax: object = None
    scheduler: Scheduler = Scheduler.LOOKAHEAD
    units: str | None = None
    end: EndCondition = EndCondition.NATURAL
    param: Parametrization = Parametrization.CHORD
    start_tangent: object = None
    end_tangent: object = None
    vstep: object = None
    joint_limits: JointLimitPolicy = JointLimitPolicy.SLOW
    corners: Corners = Corners.SMOOTH
    blend: object = None
    corner_angle: object = None
    fit_tol: object = None
    angle_units: AngleUnits = AngleUnits.RAD
    setpoint_format: SetpointFormat = SetpointFormat.CSV
    start_q: object = None  # 'Q1,Q2,...' or a list; checked against the robot by the job layer
    start_from: str | None = None  # a previous run's summary.json
    approach: bool = False
    max_setpoints: object = None
    orientation: Orientation | None = None  # None: taught with orientations, free without
    wmax: object = None
    alphamax: object = None
    source: str | None = None
    overrides: dict = field(default_factory=dict)  # keys given on the command line
    lines: dict = field(default_factory=dict)  # key -> line in the job file

    def with_overrides(self, **values) -> Job:
        """The job with the values given on the command line (None: not given)."""
        given = {k: v for k, v in values.items() if v is not None}
        for key, mode in MODE_KEYS.items():
            if key in given:
                given[key] = mode.parse(given[key], key)  # errors name the option
        return replace(self, **given, overrides={**self.overrides, **given})

    def label(self, key: str) -> str:
        """How a message names a value: the option when given on the command line."""
        return option_label(key) if key in self.overrides else key_label(key)

    def locate(self, exc: InputError) -> InputError:
        """Render the error's fields as this job spells them, at the key's line."""
        field = exc.field
        if field is None or field in self.overrides or self.source is None:
            return exc.labelled(self.label)
        return exc.labelled(self.label, file=self.source, lines=self.lines)


def load_job(path: str) -> Job:
    """Read a job file; relative paths are relative to the job file."""
    text, name = read_text(path)
    doc = load_yaml(text, name)
    doc = require_kind(doc, "job", name, "a mapping with waypoints, robot, period, ...")
    lines, twice = key_lines(text)
    for key, first, later in twice:  # YAML keeps the last one silently
        warn(
            f"{name}:{later}: key '{key}' given again (first on line {first}): the last one is used"
        )
    reject_unknown_keys(doc, JOB_KEYS, name, lines=lines)  # a misspelt limit is no limit
    try:
        return replace(_job_from_document(doc, path, name), lines=lines)
    except InputError as exc:  # name the line of the key the message is about
        raise exc.labelled(key_label, file=name, lines=lines) from None


def _job_from_document(doc: dict, path: str, name: str) -> Job:
    fmt = doc.get("format", JOB_FORMAT)
    if fmt != JOB_FORMAT:
        raise InputError(f"{{format}} is {fmt!r}", expected=JOB_FORMAT, file=name, fields="format")
    if "waypoints" not in doc:
        raise InputError(
            "missing key 'waypoints'",
            expected="waypoints: a path relative to the job file",
            file=name,
        )
    if doc["waypoints"] is None:  # 'waypoints:' with nothing after it
        raise InputError(
            "{waypoints} is empty",
            expected="waypoints: a path relative to the job file",
            file=name,
            fields="waypoints",
        )
    values: dict = {"source": name, **_paths(doc, path, name)}
    for key, kind in QUANTITY_FIELDS.items():
        if doc.get(key) is not None:
            try:
                parse_quantity(doc[key], kind, what="{" + key + "}", positive=True)
            except InputError as exc:
                exc.fields = (key, *exc.fields)
                raise
            values[key] = doc[key]
    for key, mode in MODE_KEYS.items():
        if key in doc:
            values[key] = mode.parse(doc[key], key)
    for key in ("start_tangent", "end_tangent"):
        if doc.get(key) is not None:
            values[key] = _vector(doc[key], key, name)
    values.update(_start_keys(doc, name))
    if doc.get("max_setpoints") is not None:  # a count, checked with the limits
        values["max_setpoints"] = doc["max_setpoints"]
    if doc.get("units") is not None:
        if not isinstance(doc["units"], str):
            raise InputError(
                f"{{units}} is {doc['units']!r}",
                expected="a length unit such as mm",
                file=name,
                fields="units",
            )
        values["units"] = doc["units"]
    job_name = doc.get("name", Path(path).stem if path != "-" else "job")
    if (
        not isinstance(job_name, str)
        or not job_name
        or "/" in job_name
        or not job_name.isprintable()  # a newline would split the summary line
        or len(job_name) > 200
    ):
        raise InputError(
            f"{{name}} is {_short(job_name)}",
            expected="a plain name (no '/', no control characters, at most 200 characters)",
            file=name,
            fields="name",
        )
    return Job(name=job_name, **values)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."


def _paths(doc: dict, path: str, name: str) -> dict:
    """The job's file keys, resolved relative to the job file and checked to exist."""
    base = Path(path).resolve().parent
    values = {}
    for key in ("waypoints", "robot", "start_from"):
        if doc.get(key) is None:
            continue
        if not isinstance(doc[key], str) or not doc[key]:
            raise InputError(
                f"{{{key}}} is {doc[key]!r}", expected="a file path", file=name, fields=key
            )
        values[key] = (
            str((base / doc[key]).resolve()) if not Path(doc[key]).is_absolute() else doc[key]
        )
        if not Path(values[key]).is_file():
            raise InputError(
                f"{{{key}}}: {doc[key]} (resolved to {values[key]}) is not a file",
                expected="a path relative to the job file",
                file=name,
                fields=key,
            )
    return values


def _vector(value, key: str, name: str) -> list[float]:
    """[x, y, z] from a list or 'X,Y,Z'."""
    vec = [p.strip() for p in value.split(",")] if isinstance(value, str) else value
    try:
        out = [float(x) for x in vec]
    except (TypeError, ValueError):
        raise InputError(
            f"{{{key}}} is {value!r}", expected="[x, y, z]", file=name, fields=key
        ) from None
    if len(out) != 3:
        raise InputError(
            f"{{{key}}} has {len(out)} components", expected="[x, y, z]", file=name, fields=key
        )
    return out


def load_job_or_waypoints(path: str):
    """A job file as a Job, or a waypoint file as a Job with defaults."""
    p = Path(path)
    if path != "-" and p.is_file() and not p.read_text(errors="replace").strip():
        raise InputError(
            "the file is empty",
            expected="a job file (waypoints: ..., robot: ...) or a waypoint file (points: ...)",
            file=path,
        )
    if _is_job_file(path):
        return load_job(path)
    stem = p.stem if path != "-" else "job"
    return Job(name=stem, waypoints=path, source=path)


def _is_job_file(path: str) -> bool:
    """A job file is a YAML mapping of job keys; a waypoint file has 'points'."""
    p = Path(path)
    if path == "-" or p.suffix.lower() not in (".yaml", ".yml") or not p.is_file():
        return False
    try:
        doc = load_yaml(p.read_text(encoding="utf-8", errors="replace"), path)
    except (InputError, OSError):
        return False  # the waypoint loader reports it properly
    return (
        isinstance(doc, dict)
        and "points" not in doc
        and any(k in doc for k in JOB_KEYS - {"format", "name", "units"})
    )


def _start_keys(doc: dict, name: str) -> dict:
    """start_q as written (a list or 'Q1,Q2,...'; the job layer parses it
    against the robot) and approach, a boolean."""
    values = {}
    if doc.get("start_q") is not None:
        if not isinstance(doc["start_q"], list | str):
            raise InputError(
                f"{{start_q}} is {doc['start_q']!r}",
                expected="[Q1, Q2, ...] or 'Q1,Q2,...', one joint value each",
                file=name,
                fields="start_q",
            )
        values["start_q"] = doc["start_q"]
    if doc.get("approach") is not None:
        if not isinstance(doc["approach"], bool):
            raise InputError(
                f"{{approach}} is {doc['approach']!r}",
                expected="true or false",
                file=name,
                fields="approach",
            )
        values["approach"] = doc["approach"]
    return values
