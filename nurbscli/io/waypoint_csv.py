"""Waypoint CSV: a header naming x, y, z (any order, any case), one point per row.

A line ``# format: nurbs-waypoints/2`` before the header enables the
attribute columns ``stop``, ``dwell``, ``feed``, ``blend``, ``roll,pitch,yaw``
and ``quat_w,quat_x,quat_y,quat_z`` (spec section 1); without it they are
ignored like any other column, so a setpoint CSV fed back is never read as
feeds. The numbers are parsed in bulk (numpy's C parser); a file the bulk
parser refuses is read again row by row, which finds the bad cell and names
its line. Both parse a cell as ``float`` does, so both give the same values.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from nurbscli.curve.taught_program import quaternion_from_rpy
from nurbscli.errors import InputError, WaypointError

CSV_FORMATS = {"nurbs-waypoints/1": 1, "nurbs-waypoints/2": 2}
ATTRIBUTE_COLUMNS = ("stop", "dwell", "feed", "blend")
RPY_COLUMNS = ("roll", "pitch", "yaw")
QUAT_COLUMNS = ("quat_w", "quat_x", "quat_y", "quat_z")
# A waypoint row is x,y,z and a few attributes: a row longer than this is not
# one (and the csv module refuses a cell over 131,072 characters).
MAX_ROW_CHARS = 10_000


@dataclass(frozen=True, kw_only=True, eq=False)
class CsvTable:
    """A CSV file's header and data rows (stripped), with their line numbers."""

    header: list[str]
    rows: list[str]
    lines: np.ndarray
    version: int
    name: str

    def column(self, key: str) -> int | None:
        return self.header.index(key) if key in self.header else None

    def cells(self, col: int) -> list[str]:
        """The stripped cells of one column, a row each."""
        if any('"' in r for r in self.rows):
            return [_split(r)[col] for r in self.rows]
        return [r.split(",")[col].strip() for r in self.rows]


def _split(row: str) -> list[str]:
    try:
        return [c.strip() for c in next(csv.reader(io.StringIO(row)), [])]
    except csv.Error as exc:
        raise InputError(f"malformed CSV row: {exc}", expected="comma-separated cells") from None


def _version(comment: str, name: str, lineno: int) -> int | None:
    """The waypoint format a ``# format: ...`` comment names, or None."""
    key, _, value = comment.lstrip("#").partition(":")
    if key.strip().lower() != "format":
        return None
    value = value.strip().strip('"')
    if value.startswith("nurbs-waypoints/"):
        if value not in CSV_FORMATS:
            raise InputError(
                f"format {value!r}",
                expected="nurbs-waypoints/1 or nurbs-waypoints/2",
                file=name,
                line=lineno,
            )
        return CSV_FORMATS[value]
    return None  # another kind of file (a setpoint CSV): its columns are not attributes


def split_table(text: str, name: str) -> CsvTable:
    """The header, the data rows and the format of a waypoint CSV."""
    lines = text.splitlines()
    stripped = [line.strip() for line in lines]
    data = [i for i, s in enumerate(stripped) if s and s[0] != "#"]
    if not data:
        raise InputError(
            "no header row and no points",
            expected="a header row x,y,z and at least 2 points",
            file=name,
        )
    long = next((i for i in data if len(stripped[i]) > MAX_ROW_CHARS), None)
    if long is not None:  # the csv module's field limit is 131,072 characters
        raise InputError(
            f"a row of {len(stripped[long])} characters",
            expected=f"rows of at most {MAX_ROW_CHARS} characters (x,y,z and the attributes)",
            file=name,
            line=long + 1,
        )
    head = data[0]
    version = 1
    for i in range(head):
        if stripped[i].startswith("#"):
            version = _version(stripped[i], name, i + 1) or version
    header = [c.lower() for c in _split(stripped[head])]
    missing = [c for c in ("x", "y", "z") if c not in header]
    if missing:
        raise InputError(
            f"header {stripped[head]!r} lacks column(s) {', '.join(missing)}",
            expected="a header row naming x,y,z",
            file=name,
            line=head + 1,
        )
    rows = [stripped[i] for i in data[1:]]
    return CsvTable(
        header=header,
        rows=rows,
        lines=np.array(data[1:], dtype=int) + 1,
        version=version,
        name=name,
    )


def numeric_columns(table: CsvTable, keys: tuple[str, ...]) -> np.ndarray:
    """The columns ``keys`` (all present, every cell a finite number), (m, k); every
    row as long as the header. The first fault in file order is reported."""
    cols = [table.header.index(k) for k in keys]
    n = len(table.header)
    bulk = not any('"' in r for r in table.rows) and all(r.count(",") + 1 == n for r in table.rows)
    try:
        if not bulk:
            raise ValueError("quoted cells or ragged rows: read row by row")
        values = np.loadtxt(
            table.rows, delimiter=",", usecols=cols, dtype=float, comments=None, ndmin=2
        )
    except ValueError:
        values = _numeric_rows(table, keys, cols)
    bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
    if bad.size:
        k = int(bad[0])
        j = int(np.flatnonzero(~np.isfinite(values[k]))[0])
        raise InputError(
            f"{keys[j]} = {_split(table.rows[k])[cols[j]]!r} is not finite",
            expected="a finite number",
            file=table.name,
            line=int(table.lines[k]),
        )
    return values


def _numeric_rows(table: CsvTable, keys, cols) -> np.ndarray:
    """Row by row with ``float``: the first bad row or cell named at its line."""
    out = np.empty((len(table.rows), len(cols)))
    for k, row in enumerate(table.rows):
        cells = _split(row)
        line = int(table.lines[k])
        if len(cells) != len(table.header):
            raise InputError(
                f"row has {len(cells)} cells, the header has {len(table.header)}",
                expected="rows as long as the header",
                file=table.name,
                line=line,
            )
        for j, (key, c) in enumerate(zip(keys, cols, strict=True)):
            try:
                out[k, j] = float(cells[c])
            except ValueError:
                raise InputError(
                    f"{key} = {cells[c]!r} is not a number",
                    expected="a number",
                    file=table.name,
                    line=line,
                ) from None
            if not math.isfinite(out[k, j]):
                raise InputError(
                    f"{key} = {cells[c]!r} is not finite",
                    expected="a finite number",
                    file=table.name,
                    line=line,
                )
    return out


def optional_column(table: CsvTable, key: str, expected: str, positive: bool = False) -> np.ndarray:
    """An attribute column as floats, NaN where the cell is empty or the column absent;
    with ``positive``, a cell <= 0 is an error naming the cell as written."""
    col = table.column(key)
    out = np.full(len(table.rows), np.nan)
    if col is None:
        return out
    cells = table.cells(col)
    given = [k for k, c in enumerate(cells) if c]
    for k in given:
        try:
            out[k] = float(cells[k])
        except ValueError:
            raise WaypointError(
                f"{key} {cells[k]!r} is not a number",
                expected=expected,
                waypoint=k + 1,
                attribute=key,
            ) from None
        if not math.isfinite(out[k]):
            raise WaypointError(
                f"{key} {cells[k]!r} is not finite",
                expected=expected,
                waypoint=k + 1,
                attribute=key,
            )
        if positive and not out[k] > 0:
            raise WaypointError(
                f"{key} {cells[k]!r} is not positive",
                expected="a value > 0",
                waypoint=k + 1,
                attribute=key,
            )
    return out


def stop_column(table: CsvTable) -> np.ndarray:
    """The ``stop`` column: 1, 0 or empty (automatic) as 1.0, 0.0, NaN."""
    col = table.column("stop")
    out = np.full(len(table.rows), np.nan)
    if col is None:
        return out
    for k, cell in enumerate(table.cells(col)):
        if cell in ("1", "0"):
            out[k] = float(cell)
        elif cell:
            raise WaypointError(
                f"stop {cell!r} is not 1, 0 or empty",
                expected="stop 1 (an exact stop), 0 (never a stop) or an empty cell (automatic)",
                waypoint=k + 1,
                attribute="stop",
            )
    return out


def attribute_fields(table: CsvTable, scale: float, angle_scale: float) -> dict:
    """The attribute columns of a format-2 CSV as TaughtProgram keyword arguments:
    dwell [s], feed [file units per s -> m/s], blend [file units -> m], the
    orientation from roll,pitch,yaw [angle units] or quat_w..quat_z."""
    fields = {
        "stop": stop_column(table),
        "dwell": optional_column(table, "dwell", "a time in s", positive=True),
        "feed": optional_column(table, "feed", "a speed in file units per s", True) * scale,
        "blend": optional_column(table, "blend", "a length in file units", True) * scale,
    }
    rpy = [table.column(c) is not None for c in RPY_COLUMNS]
    quat = [table.column(c) is not None for c in QUAT_COLUMNS]
    if any(rpy) and any(quat):
        raise InputError(
            "both roll,pitch,yaw and quat_* columns",
            expected="one orientation: roll,pitch,yaw or quat_w,quat_x,quat_y,quat_z",
            file=table.name,
        )
    for present, columns in ((rpy, RPY_COLUMNS), (quat, QUAT_COLUMNS)):
        if any(present) and not all(present):
            raise InputError(
                f"orientation columns {', '.join(c for c, p in zip(columns, present, strict=True) if p)} "
                f"without {', '.join(c for c, p in zip(columns, present, strict=True) if not p)}",
                expected="all of " + ",".join(columns),
                file=table.name,
            )
    if all(rpy) or all(quat):
        columns = RPY_COLUMNS if all(rpy) else QUAT_COLUMNS
        values = np.stack([optional_column(table, c, "a number") for c in columns], axis=1)
        partial = np.flatnonzero(np.isnan(values).any(axis=1) & ~np.isnan(values).all(axis=1))
        if partial.size:
            raise WaypointError(
                f"{','.join(columns)}: some cells empty",
                expected="all of them or none",
                waypoint=int(partial[0]) + 1,
                attribute=columns[0],
            )
        fields["orientation"] = quaternion_from_rpy(values * angle_scale) if all(rpy) else values
    return fields
