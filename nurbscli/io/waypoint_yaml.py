"""Waypoint YAML: ``{units: mm, points: [...]}``, a point ``[x, y, z]`` or, in format 2,
a mapping ``{p: [x, y, z], stop: true, dwell: 0.5s, feed: 100mm/s, blend: 1mm, ...}``.

Bare numbers are in the file's ``units`` (coordinates, ``blend``; ``feed`` in
units per second); ``dwell`` bare is seconds, ``rpy`` bare is radians. The
document is parsed once, with its node tree, so every waypoint's line is
known for messages.
"""

from __future__ import annotations

import numpy as np

from nurbscli.curve.taught_program import quaternion_from_rpy
from nurbscli.errors import InputError, WaypointError
from nurbscli.io.yamlsafe import check_keys, load_yaml_node, require_kind, sequence_item_lines
from nurbscli.units import parse_quantity, parse_unit

WAYPOINT_FORMATS = {"nurbs-waypoints/1": 1, "nurbs-waypoints/2": 2}
POINT_KEYS = {"p", "stop", "dwell", "feed", "blend", "rpy", "quat", "name"}
_SHAPE = "a mapping {units: mm, points: [[x, y, z], ...]}"


def read_yaml_program(text: str, name: str, units: str | None):
    """The program of a waypoint YAML document, not yet validated.

    Returns
    -------
    fields : dict
        Keyword arguments of :class:`~nurbscli.curve.TaughtProgram`: points [m]
        and the attributes in SI.
    lines : (m,) int array, each waypoint's line (its item in ``points``)
    version : 1 or 2
    label : str or None, the file's ``name`` (the program's label)
    """
    doc, node = load_yaml_node(text, name)
    if doc is None:
        raise InputError("the file is empty", expected=_SHAPE, file=name)
    doc = require_kind(doc, "waypoint", name, _SHAPE)
    check_keys(doc, {"format", "units", "points", "name"}, name)
    fmt = doc.get("format")
    if fmt is not None and (not isinstance(fmt, str) or fmt not in WAYPOINT_FORMATS):
        raise InputError(
            f"format {fmt!r}", expected="nurbs-waypoints/1 or nurbs-waypoints/2", file=name
        )
    file_units = _file_units(doc, units, name)
    pts = doc.get("points")
    if not isinstance(pts, list):
        raise InputError(
            "'points' is missing or not a list", expected="points: [[x, y, z], ...]", file=name
        )
    if len(pts) < 2:
        raise InputError(f"{len(pts)} point(s)", expected="at least 2 waypoints", file=name)
    lines = np.array(sequence_item_lines(node, "points") or [0] * len(pts), dtype=int)
    mappings = any(isinstance(p, dict) for p in pts)
    if mappings and fmt == "nurbs-waypoints/1":
        i = next(i for i, p in enumerate(pts) if isinstance(p, dict))
        raise InputError(
            f"points[{i}] is a mapping of attributes",
            expected="[x, y, z] in format 1, or format: nurbs-waypoints/2",
            file=name,
            line=int(lines[i]),
        )
    version = 2 if mappings or fmt == "nurbs-waypoints/2" else 1
    try:
        fields = _program(pts, file_units, name, lines)
    except WaypointError as exc:
        raise exc.located(file=name, line=int(lines[exc.waypoint - 1])) from None
    label = doc.get("name")
    if label is not None and not isinstance(label, str | int | float):
        raise InputError(
            f"'name' is a {type(label).__name__}", expected="a name (a string)", file=name
        )
    return fields, lines, version, None if label is None else str(label)


def _file_units(doc: dict, units: str | None, name: str) -> str:
    """The file's own units rule; ``--units`` applies to a file that names none."""
    file_units = doc.get("units", "m" if units is None else units)
    try:
        file_scale = parse_unit(file_units, "length", what="units" if "units" in doc else "--units")
        if (
            units is not None
            and "units" in doc
            and parse_unit(units, "length", what="--units") != file_scale
        ):
            raise InputError(
                f"--units {units} disagrees with the file's units {file_units}",
                expected="the same units or no --units",
            )
    except InputError as exc:
        raise exc.located(file=name) from None
    return file_units


def _plain(pts: list) -> bool:
    """Every point a list of three plain numbers (the bulk path)."""
    return all(
        type(p) is list and len(p) == 3 and all(type(v) in (int, float) for v in p) for p in pts
    )


def _program(pts: list, file_units: str, name: str, lines: np.ndarray) -> dict:
    if _plain(pts):
        try:
            return {"points": np.array(pts, dtype=float) * parse_unit(file_units, "length")}
        except OverflowError:
            pass  # an int beyond the float range: named below
    m = len(pts)
    points = np.empty((m, 3))
    attrs = {k: [None] * m for k in ("stop", "dwell", "feed", "blend")}
    quat = np.full((m, 4), np.nan)
    names: list[str | None] = [None] * m
    for i, p in enumerate(pts):
        try:
            if isinstance(p, dict):
                check_keys(p, POINT_KEYS, name, "waypoint key", {str(k): int(lines[i]) for k in p})
                points[i], quat[i], names[i] = _mapping(p, i, file_units, attrs)
            else:
                points[i] = _position(p, f"points[{i}]", file_units)
        except WaypointError:
            raise
        except InputError as exc:
            raise exc.located(file=name, line=int(lines[i])) from None
    oriented = not np.isnan(quat).all()
    return {
        "points": points,
        **attrs,
        "orientation": quat if oriented else None,
        "names": tuple(names),
    }


def _position(p, what: str, file_units: str) -> np.ndarray:
    if not isinstance(p, list) or len(p) != 3:
        raise InputError(f"{what} is {p!r}", expected="a list of 3 coordinates [x, y, z]")
    return np.array(
        [
            parse_quantity(v, "length", what=f"{what}[{j}]", default_unit=file_units)
            for j, v in enumerate(p)
        ]
    )


def _attribute(i: int, key: str, parse):
    """``parse()``, its InputError as a WaypointError naming waypoint i+1 and the key."""
    try:
        return parse()
    except InputError as exc:
        if isinstance(exc, WaypointError):
            raise
        raise WaypointError(
            exc.what, expected=exc.expected, waypoint=i + 1, attribute=key
        ) from None


def _mapping(p: dict, i: int, file_units: str, attrs: dict):
    """Position, quaternion (NaN when none) and name of a mapping point; its
    attributes into ``attrs``."""
    if "p" not in p:
        raise WaypointError(
            "has no position 'p'", expected="p: [x, y, z]", waypoint=i + 1, attribute="p"
        )
    position = _attribute(i, "p", lambda: _position(p["p"], "p", file_units))
    stop = p.get("stop")
    if stop is not None and not isinstance(stop, bool):
        raise WaypointError(
            f"stop is {stop!r}", expected="true or false", waypoint=i + 1, attribute="stop"
        )
    attrs["stop"][i] = stop
    kinds = {
        "dwell": ("time", None),
        "feed": ("speed", f"{file_units}/s"),
        "blend": ("length", file_units),
    }
    for key, (kind, unit) in kinds.items():
        if p.get(key) is not None:
            attrs[key][i] = _attribute(
                i,
                key,
                lambda key=key, kind=kind, unit=unit: parse_quantity(
                    p[key], kind, what=key, default_unit=unit, positive=True
                ),
            )
    label = p.get("name")
    if label is not None and not isinstance(label, str):
        raise WaypointError(
            f"name is {label!r}", expected="a string", waypoint=i + 1, attribute="name"
        )
    return position, _orientation(p, i), label


def _orientation(p: dict, i: int) -> np.ndarray:
    """The point's rpy or quat as a quaternion [w, x, y, z]; NaN when it has none."""
    if p.get("rpy") is not None and p.get("quat") is not None:
        raise WaypointError(
            "has both rpy and quat", expected="one orientation", waypoint=i + 1, attribute="rpy"
        )
    for key, n, kind in (("rpy", 3, "angle"), ("quat", 4, "dimensionless")):
        value = p.get(key)
        if value is None:
            continue
        if not isinstance(value, list) or len(value) != n:
            shape = "[roll, pitch, yaw]" if n == 3 else "[w, x, y, z]"
            raise WaypointError(
                f"{key} is {value!r}", expected=shape, waypoint=i + 1, attribute=key
            )
        numbers = [
            _attribute(
                i, key, lambda v=v, j=j, k=key, d=kind: parse_quantity(v, d, what=f"{k}[{j}]")
            )
            for j, v in enumerate(value)
        ]
        return quaternion_from_rpy(numbers)[0] if key == "rpy" else np.array(numbers)
    return np.full(4, np.nan)
