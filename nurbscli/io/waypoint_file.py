"""Waypoint files: YAML ``{units: mm, points: [[x, y, z], ...]}`` or CSV with an x,y,z header."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from nurbscli.errors import InputError, warn
from nurbscli.io.atomic import read_text
from nurbscli.io.yamlsafe import check_keys, item_lines, load_yaml, require_kind
from nurbscli.units import parse_quantity, parse_unit

# CSV coordinates are metres unless --units says otherwise; beyond this
# (metres, larger than any arm's workspace) they are probably millimetres.
CSV_METRES_NOTE = 10.0


def _looks_like_csv(text: str) -> bool:
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        tokens = [t.strip().lower() for t in stripped.split(",")]
        return len(tokens) >= 3 and {"x", "y", "z"} <= set(tokens)
    return False


def load_waypoints(path: str, units: str | None = None) -> tuple[np.ndarray, str]:
    """Read waypoints.

    Parameters
    ----------
    path : str
        A ``.yaml``/``.yml``/``.csv`` file or ``-`` (stdin; format told by content).
    units : str, optional
        Length unit of CSV coordinates (default m). For YAML, the file's own
        ``units`` key rules; a disagreeing ``units`` argument is an error.

    Returns
    -------
    points : (m, 3) array [m]
    name : str, the display name of the source
    """
    text, name = read_text(path)
    suffix = Path(path).suffix.lower() if path != "-" else ""
    if suffix == ".csv" or (suffix not in (".yaml", ".yml", ".json") and _looks_like_csv(text)):
        points = _parse_csv(text, name, units or "m")
        if units is None and float(np.abs(points).max()) > CSV_METRES_NOTE:
            warn(
                f"{name}: no --units given, so the coordinates are metres (up to {np.abs(points).max():g} m); "
                "if they are millimetres, pass --units mm"
            )
        validate_waypoints(points, name)
    else:
        points = _parse_yaml(text, name, units)
        try:
            validate_waypoints(points, name)
        except InputError:
            # again, with each point's line: composing the file is paid only on failure
            validate_waypoints(points, name, lines=item_lines(text, "points"))
            raise
    return points, name


def _parse_csv(text: str, name: str, units: str) -> np.ndarray:
    try:
        scale = parse_unit(units, "length", what="--units")
    except InputError as exc:
        raise exc.located(file=name) from None
    header: list[str] | None = None
    cols: list[int] = []
    rows: list[list[float]] = []
    row_lines: list[int] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = next(csv.reader(io.StringIO(stripped)))
        cells = [c.strip() for c in cells]
        if header is None:
            header = [c.lower() for c in cells]
            missing = [c for c in ("x", "y", "z") if c not in header]
            if missing:
                raise InputError(
                    f"header {stripped!r} lacks column(s) {', '.join(missing)}",
                    expected="a header row naming x,y,z",
                    file=name,
                    line=lineno,
                )
            cols = [header.index(c) for c in ("x", "y", "z")]
            continue
        if len(cells) != len(header):
            raise InputError(
                f"row has {len(cells)} cells, the header has {len(header)}",
                expected="rows as long as the header",
                file=name,
                line=lineno,
            )
        row = []
        for axis, c in zip("xyz", cols, strict=True):
            try:
                value = float(cells[c])
            except ValueError:
                raise InputError(
                    f"{axis} = {cells[c]!r} is not a number",
                    expected="a number",
                    file=name,
                    line=lineno,
                ) from None
            if not math.isfinite(value):
                raise InputError(
                    f"{axis} = {cells[c]!r} is not finite",
                    expected="a finite number",
                    file=name,
                    line=lineno,
                )
            row.append(value * scale)
        rows.append(row)
        row_lines.append(lineno)
    if header is None:
        raise InputError(
            "no header row and no points",
            expected="a header row x,y,z and at least 2 points",
            file=name,
        )
    if len(rows) < 2:
        raise InputError(f"{len(rows)} point(s)", expected="at least 2 waypoints", file=name)
    points = np.array(rows, dtype=float)
    validate_waypoints(points, name, row_lines)
    return points


def _parse_yaml(text: str, name: str, units: str | None) -> np.ndarray:
    doc = load_yaml(text, name)
    if doc is None:
        raise InputError(
            "the file is empty",
            expected="a mapping {units: mm, points: [[x, y, z], ...]}",
            file=name,
        )
    doc = require_kind(doc, "waypoint", name, "a mapping {units: mm, points: [[x, y, z], ...]}")
    check_keys(doc, {"format", "units", "points", "name"}, name)
    fmt = doc.get("format", "nurbs-waypoints/1")
    if fmt != "nurbs-waypoints/1":
        raise InputError(f"format {fmt!r}", expected="nurbs-waypoints/1", file=name)
    # The file's own units rule; --units applies to a file that names none.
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
    pts = doc.get("points")
    if not isinstance(pts, list):
        raise InputError(
            "'points' is missing or not a list", expected="points: [[x, y, z], ...]", file=name
        )
    if len(pts) < 2:
        raise InputError(f"{len(pts)} point(s)", expected="at least 2 waypoints", file=name)
    out = np.empty((len(pts), 3))
    for i, p in enumerate(pts):
        try:
            if not isinstance(p, list) or len(p) != 3:
                raise InputError(
                    f"points[{i}] is {p!r}", expected="a list of 3 coordinates [x, y, z]"
                )
            for j, v in enumerate(p):
                out[i, j] = parse_quantity(
                    v, "length", what=f"points[{i}][{j}]", default_unit=file_units
                )
        except InputError as exc:
            lines = item_lines(text, "points")
            raise exc.located(file=name, line=lines[i] if i < len(lines) else None) from None
    return out


def validate_waypoints(points: np.ndarray, name: str, lines: list[int] | None = None) -> None:
    """At least 2 finite 3-D points, no two consecutive ones identical.

    ``lines`` are the points' line numbers in the file (CSV), for messages.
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
            line=None if lines is None else lines[int(bad[0])],
        )
    scale = max(1.0, float(np.abs(points).max()))
    # Below 1e150 no difference or squared distance can overflow (nor warn on stderr).
    if not scale < 1e150:
        raise InputError(
            "coordinates too large: distances overflow",
            expected="coordinates below 1e150",
            file=name,
        )
    same = np.flatnonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) <= 1e-12 * scale)
    if same.size:
        i = int(same[0])
        raise InputError(
            f"waypoints #{i + 1} and #{i + 2} (counting from 1) are the same point",
            expected="distinct consecutive waypoints",
            file=name,
            line=None if lines is None else lines[i + 1],
        )
