"""Waypoint files: YAML (``{units: mm, points: [...]}``) or CSV with an x,y,z header,
formats ``nurbs-waypoints/1`` and ``/2`` (spec section 1), read into a taught program.

The format is told by the name (``.csv``, ``.yaml``/``.yml``) or, for stdin
and other names, by the content. :mod:`nurbscli.io.waypoint_csv` and
:mod:`nurbscli.io.waypoint_yaml` parse; this module validates, builds the
:class:`~nurbscli.curve.TaughtProgram` and locates every error at its line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nurbscli.constants import MAX_COORDINATE
from nurbscli.curve.taught_program import TaughtProgram
from nurbscli.errors import InputError, WaypointError, warn
from nurbscli.io.atomic import read_text
from nurbscli.io.waypoint_csv import attribute_fields, numeric_columns, split_table
from nurbscli.io.waypoint_yaml import read_yaml_program
from nurbscli.modes import AngleUnits
from nurbscli.units import parse_unit

# CSV coordinates are metres unless --units says otherwise; beyond this
# (metres, larger than any arm's workspace) they are probably millimetres.
CSV_METRES_NOTE = 10.0

ANGLE_SCALES = {AngleUnits.RAD: 1.0, AngleUnits.DEG: np.pi / 180.0}


@dataclass(frozen=True, kw_only=True, eq=False)
class WaypointFile:
    """A waypoint file read: the program, and where each waypoint came from.

    Attributes
    ----------
    program : TaughtProgram
        Positions [m] and attributes (SI), validated.
    source : str
        The file's display name (``<stdin>`` for ``-``).
    lines : (m,) int array
        Each waypoint's line in the file (its YAML item, its CSV row).
    version : int
        1 or 2: the format read (2: YAML mapping points, or a format line).
    label : str or None
        The file's own ``name`` (a YAML file's key), the program's label.
    """

    program: TaughtProgram
    source: str
    lines: np.ndarray
    version: int
    label: str | None = None

    def line_of(self, waypoint: int | None) -> int | None:
        """The line of waypoint ``waypoint`` (1-based), or None."""
        if waypoint is None or not 1 <= waypoint <= len(self.lines):
            return None
        return int(self.lines[waypoint - 1]) or None


def _looks_like_csv(text: str) -> bool:
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        tokens = [t.strip().lower() for t in stripped.split(",")]
        return len(tokens) >= 3 and {"x", "y", "z"} <= set(tokens)
    return False


def load_program(
    path: str, units: str | None = None, angle_units: AngleUnits | str = AngleUnits.RAD
) -> WaypointFile:
    """Read a waypoint file into a taught program.

    Parameters
    ----------
    path : str
        A ``.yaml``/``.yml``/``.csv`` file or ``-`` (stdin; format told by content).
    units : str, optional
        Length unit of CSV coordinates (default m). For YAML, the file's own
        ``units`` key rules; a disagreeing ``units`` argument is an error.
    angle_units : AngleUnits
        Unit of a format-2 CSV's roll, pitch, yaw cells.
    """
    angle_units = AngleUnits.parse(angle_units, "angle_units")
    text, name = read_text(path)
    suffix = Path(path).suffix.lower() if path != "-" else ""
    if suffix == ".csv" or (suffix not in (".yaml", ".yml", ".json") and _looks_like_csv(text)):
        fields, lines, version = _read_csv(text, name, units, ANGLE_SCALES[angle_units])
        label = None
    else:
        fields, lines, version, label = read_yaml_program(text, name, units)
    validate_waypoints(fields["points"], name, lines)
    try:
        program = TaughtProgram(**fields)
    except WaypointError as exc:
        line = int(lines[exc.waypoint - 1]) if exc.waypoint else None
        raise exc.located(file=name, line=line or None) from None
    return WaypointFile(program=program, source=name, lines=lines, version=version, label=label)


def load_waypoints(path: str, units: str | None = None) -> tuple[np.ndarray, str]:
    """The positions of a waypoint file: (m, 3) [m], and its display name."""
    loaded = load_program(path, units)
    return loaded.program.points, loaded.source


def _read_csv(text: str, name: str, units: str | None, angle_scale: float):
    try:
        scale = parse_unit(units or "m", "length", what="--units")
    except InputError as exc:
        raise exc.located(file=name) from None
    table = split_table(text, name)
    xyz = numeric_columns(table, ("x", "y", "z")) if table.rows else np.zeros((0, 3))
    if len(table.rows) < 2:
        raise InputError(f"{len(table.rows)} point(s)", expected="at least 2 waypoints", file=name)
    points = xyz * scale
    if units is None and float(np.abs(points).max()) > CSV_METRES_NOTE:
        warn(
            f"{name}: no --units given, so the coordinates are metres (up to {np.abs(points).max():g} m); "
            "if they are millimetres, pass --units mm"
        )
    fields = {"points": points}
    if table.version == 2:
        try:
            fields.update(attribute_fields(table, scale, angle_scale))
        except WaypointError as exc:
            raise exc.located(file=name, line=int(table.lines[exc.waypoint - 1])) from None
    return fields, table.lines, table.version


def validate_waypoints(points: np.ndarray, name: str, lines=None) -> None:
    """At least 2 finite 3-D points whose differences cannot overflow.

    ``lines`` are the points' line numbers in the file, for messages. Points
    taught twice are not an error: the fit merges them (spec section 1).
    """
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
        raise InputError(
            f"waypoints have shape {points.shape}",
            expected="at least 2 points of 3 coordinates",
            file=name,
        )
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise InputError(
            f"waypoint #{int(bad[0]) + 1} is not finite",
            expected="finite coordinates",
            file=name,
            line=None if lines is None else int(lines[int(bad[0])]) or None,
        )
    far = np.abs(points).max(axis=1)
    if far.max() > MAX_COORDINATE:  # no distance overflows, no spread defeats the fit
        i = int(np.argmax(far))
        raise InputError(
            f"waypoint #{i + 1} is {float(far[i]):g} m out",
            expected="coordinates within 1000 km (1e6 m)",
            file=name,
            line=None if lines is None else int(lines[i]) or None,
        )
