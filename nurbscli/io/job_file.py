"""Job files (YAML): what `nurbs run` needs to do fit, interpolate, IK and plots."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from nurbscli.errors import InputError, warn
from nurbscli.io.atomic import read_text
from nurbscli.io.yamlsafe import check_keys, key_lines, load_yaml, require_kind
from nurbscli.units import parse_quantity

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
    scheduler: str = "lookahead"
    units: str | None = None
    end: str = "natural"
    param: str = "chord"
    start_tangent: object = None
    end_tangent: object = None
    vstep: object = None
    joint_limits: str = "slow"
    source: str | None = None
    overrides: dict = field(default_factory=dict)  # keys given on the command line
    lines: dict = field(default_factory=dict)  # key -> line in the job file

    def with_overrides(self, **values) -> Job:
        given = {k: v for k, v in values.items() if v is not None}
        return replace(self, **given, overrides={**self.overrides, **given})

    def label(self, key: str) -> str:
        """How a message names a value: the option when given on the command line."""
        return f"--{key.replace('_', '-')}" if key in self.overrides else f"key '{key}'"

    def locate(self, exc: InputError) -> InputError:
        """Put the job file and the line of the key an error names on it."""
        if self.source is None or not self.lines:
            return exc
        key = next((k for k in self.lines if f"key '{k}'" in exc.what), None)
        return exc.located(file=self.source, line=self.lines.get(key)) if key else exc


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
    check_keys(doc, JOB_KEYS, name, lines=lines)
    try:
        return replace(_job_from_document(doc, path, name), lines=lines)
    except InputError as exc:  # name the line of the key the message is about
        key = next((k for k in lines if f"key '{k}'" in exc.what), None)
        raise exc.located(file=name, line=lines.get(key) if key else None) from None


def _job_from_document(doc: dict, path: str, name: str) -> Job:
    fmt = doc.get("format", JOB_FORMAT)
    if fmt != JOB_FORMAT:
        raise InputError(f"key 'format' is {fmt!r}", expected=JOB_FORMAT, file=name)
    if "waypoints" not in doc:
        raise InputError(
            "missing key 'waypoints'",
            expected="waypoints: a path relative to the job file",
            file=name,
        )
    base = Path(path).resolve().parent
    values: dict = {"source": name}
    for key in ("waypoints", "robot"):
        if doc.get(key) is None:
            continue
        if not isinstance(doc[key], str) or not doc[key]:
            raise InputError(f"key '{key}' is {doc[key]!r}", expected="a file path", file=name)
        values[key] = (
            str((base / doc[key]).resolve()) if not Path(doc[key]).is_absolute() else doc[key]
        )
        if not Path(values[key]).is_file():
            raise InputError(
                f"key '{key}': {doc[key]} (resolved to {values[key]}) is not a file",
                expected="a path relative to the job file",
                file=name,
            )
    kinds = {
        "period": "time",
        "tol": "length",
        "vmax": "speed",
        "amax": "accel",
        "jmax": "jerk",
        "vstep": "speed",
    }
    for key, kind in kinds.items():
        if doc.get(key) is not None:
            parse_quantity(doc[key], kind, what=f"key '{key}'", positive=True)
            values[key] = doc[key]
    choices = {
        "scheduler": ("lookahead", "paper"),
        "end": ("natural", "tangent"),
        "param": ("chord", "centripetal", "uniform"),
        "joint_limits": ("slow", "error"),
    }
    for key, allowed in choices.items():
        if key in doc:
            if doc[key] not in allowed:
                raise InputError(
                    f"key '{key}' is {doc[key]!r}", expected=" or ".join(allowed), file=name
                )
            values[key] = doc[key]
    for key in ("start_tangent", "end_tangent"):
        if doc.get(key) is not None:
            vec = doc[key]
            if isinstance(vec, str):
                vec = [p.strip() for p in vec.split(",")]
            try:
                values[key] = [float(x) for x in vec]
            except (TypeError, ValueError):
                raise InputError(
                    f"key '{key}' is {doc[key]!r}", expected="[x, y, z]", file=name
                ) from None
            if len(values[key]) != 3:
                raise InputError(
                    f"key '{key}' has {len(values[key])} components",
                    expected="[x, y, z]",
                    file=name,
                )
    if doc.get("units") is not None:
        if not isinstance(doc["units"], str):
            raise InputError(
                f"key 'units' is {doc['units']!r}", expected="a length unit such as mm", file=name
            )
        values["units"] = doc["units"]
    job_name = doc.get("name", Path(path).stem if path != "-" else "job")
    if not isinstance(job_name, str) or not job_name or "/" in job_name:
        raise InputError(f"key 'name' is {job_name!r}", expected="a plain name (no '/')", file=name)
    return Job(name=job_name, **values)
