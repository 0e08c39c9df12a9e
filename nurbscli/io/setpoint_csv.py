"""The setpoint CSV: ``# key: value`` metadata lines, one header, SI columns.

Metadata values are JSON (numbers, strings, lists, null), so limits, the
waypoints and the job name travel with the data and plots can show them.
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterator

import numpy as np

from nurbscli.constants import MAX_COORDINATE
from nurbscli.errors import InputError
from nurbscli.io.atomic import read_text, write_output
from nurbscli.io.numformat import format_columns, format_pieces
from nurbscli.plan.setpoints import SetpointMeta, Setpoints

SETPOINTS_FORMAT = "nurbs-setpoints/1"
# Written when the run holds something format 1 cannot say: stops (with their
# dwell rows), approach rows or orientation columns; format 1 stays byte-identical.
SETPOINTS_FORMAT_2 = "nurbs-setpoints/2"
FORMATS = (SETPOINTS_FORMAT, SETPOINTS_FORMAT_2)
FORMAT_2_KEYS = ("stops", "approach_rows", "orientation")


def setpoints_format(meta: dict) -> str:
    """The format a run's metadata asks for."""
    return SETPOINTS_FORMAT_2 if any(meta.get(k) for k in FORMAT_2_KEYS) else SETPOINTS_FORMAT


ROUNDTRIP = ("roundtrip",)
POSITION = ("fixed", 11)
DERIVED = ("sig", 9)

# The columns' styles (see nurbscli.io.numformat): t and u round-trip;
# positions resolve 1e-11 m; derived quantities carry 9 significant digits.
_STYLES = {
    "t": ROUNDTRIP,
    "u": ROUNDTRIP,
    "s": POSITION,
    "x": POSITION,
    "y": POSITION,
    "z": POSITION,
}


def _style(name: str) -> tuple:
    if name in _STYLES:
        return _STYLES[name]
    if name.startswith("quat_"):
        return ROUNDTRIP  # 17 significant digits (formats-2 section 4)
    if name == "omega":
        return DERIVED
    return POSITION if name.startswith("q") else DERIVED


def setpoint_table(sp: Setpoints) -> tuple[list[str], list[tuple], np.ndarray]:
    """Column names, styles and the (N, ncol) data matrix."""
    columns = sp.columns()
    names = list(columns)
    data = np.column_stack(list(columns.values()))
    data += 0.0  # turns -0.0 (a joint at rest) into 0.0, which prints without a sign
    return names, [_style(n) for n in names], data


def _chunk_rows(sp: Setpoints, styles: list[tuple]) -> list[bytes]:
    """A chunk's rows as :func:`setpoint_table`'s matrix would print, from its
    columns as they are (-0.0 written as 0.0 there too)."""
    return format_columns(list(sp.columns().values()), styles, unsigned_zero=True)


def format_setpoints(sp: Setpoints, meta: SetpointMeta | dict) -> bytes:
    """The whole CSV as UTF-8; rows are formatted in bulk, not one by one."""
    return b"".join(setpoint_pieces(sp, meta))


def setpoint_pieces(sp, meta: SetpointMeta | dict) -> Iterator[bytes]:
    """The CSV as consecutive pieces of UTF-8 (header first), produced as written.

    ``sp`` is the Setpoints, or their rows chunk by chunk (an object with
    ``chunks()``, e.g. :class:`nurbscli.job.path_stream.SetpointStream`):
    the bytes are the same, a row's text not depending on its chunk.
    """
    chunks = iter(sp.chunks()) if hasattr(sp, "chunks") else iter([sp])
    first = next(chunks)
    names = list(first.columns())
    styles = [_style(n) for n in names]
    doc = metadata_document(first, meta)
    head = [f"# format: {doc.pop('format')}"]
    for key, value in doc.items():
        if key in ("joint_names", "joint_units"):
            head.append(f"# {key}: {json.dumps(value)}")
        else:
            head.append(f"# {key}: {json.dumps(value, separators=(',', ':'))}")
    yield "".join(["\n".join(head), "\n", ",".join(names), "\n"]).encode("utf-8")
    yield from _chunk_rows(first, styles)
    for chunk in chunks:
        yield from _chunk_rows(chunk, styles)


def metadata_document(sp: Setpoints, meta: SetpointMeta | dict) -> dict:
    """The metadata lines as one mapping, in the file's order: ``format``
    first (:func:`setpoints_format`), the metadata's keys, then the
    joints' names and units with joints. The npz holds it as JSON."""
    if isinstance(meta, SetpointMeta):
        meta = meta.to_dict()
    doc = {"format": setpoints_format(meta), **{k: v for k, v in meta.items() if k != "format"}}
    if sp.q is not None:
        doc["joint_names"] = list(sp.joint_names)
        doc["joint_units"] = list(sp.joint_units)
    return doc


def format_rows(data: np.ndarray, styles: list[tuple]) -> list[bytes]:
    """All rows, in bulk, in this process (nurbscli.io.numformat).

    Formatting once ran its second half in a forked child; forking a
    process that holds numpy's and scipy's threads can deadlock (Python
    3.12 warns), so it is one process, chunk by chunk.
    """
    return format_pieces(data, styles)


def write_setpoints(path: str | None, sp: Setpoints, meta: SetpointMeta | dict) -> None:
    write_output(path, setpoint_pieces(sp, meta))


def parse_metadata(lines: list[str]) -> dict:
    meta: dict = {}
    for line in lines:
        body = line[1:].strip()
        key, sep, value = body.partition(":")
        if not sep or not key.strip() or " " in key.strip():
            continue
        value = value.strip()
        try:
            meta[key.strip()] = json.loads(value)
        except (ValueError, RecursionError):  # not JSON, a 5,000-digit integer, too deep
            meta[key.strip()] = value
    return meta


def check_setpoint_format(meta: dict, name: str) -> None:
    """The metadata's format is one this reader knows (/1 or /2)."""
    fmt = meta.get("format", SETPOINTS_FORMAT)
    if not isinstance(fmt, str) or fmt not in FORMATS:
        raise InputError(f"format {fmt!r}", expected=" or ".join(FORMATS), file=name)


def read_setpoints(path: str) -> tuple[dict[str, np.ndarray], dict]:
    """Read a setpoint CSV: ({column: (N,) array}, metadata)."""
    text, name = read_text(path)
    return parse_setpoints(text, name)


def parse_setpoints(text: str, name: str) -> tuple[dict[str, np.ndarray], dict]:
    """Parse setpoint CSV text: ({column: (N,) array}, metadata)."""
    lines = text.splitlines()
    i = 0
    comments = []
    while i < len(lines) and (not lines[i].strip() or lines[i].lstrip().startswith("#")):
        comments.append(lines[i])
        i += 1
    if i >= len(lines):
        raise InputError(
            "no header row", expected="a setpoint CSV from nurbs interpolate", file=name
        )
    header = [h.strip() for h in lines[i].split(",")]
    meta = parse_metadata([c for c in comments if c.strip()])
    check_setpoint_format(meta, name)
    for col in ("t", "x", "y", "z"):
        if col not in header:
            raise InputError(
                f"header lacks column {col!r}",
                expected="t,u,s,x,y,z,feed,... columns",
                file=name,
                line=i + 1,
            )
    body = "\n".join(lines[i + 1 :])
    if not body.strip():  # (numpy's loadtxt would warn on it)
        raise InputError(
            "no rows after the header", expected=f"at least 2 rows of {len(header)}", file=name
        )
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, comments="#")
    except ValueError as exc:
        raise InputError(
            f"malformed row: {exc}", expected=f"{len(header)} numbers per row", file=name
        ) from None
    if data.shape[0] < 2 or data.shape[1] != len(header):
        raise InputError(
            f"{data.shape[0]} rows of {data.shape[1]} columns",
            expected=f"at least 2 rows of {len(header)}",
            file=name,
        )
    if not np.all(np.isfinite(data)):
        raise InputError("a value is not finite", expected="finite numbers", file=name)
    columns = {h: data[:, k] for k, h in enumerate(header)}
    check_setpoint_values(columns, name, first_line=i + 2)
    return columns, meta


# The largest magnitude of a position column [m] (as waypoints) and of any other
# column: past these the plots' axes and 3-D projection overflow (x = 1e300 was
# a LinAlgError in matplotlib).
POSITION_COLUMNS = ("x", "y", "z", "s")
MAX_VALUE = 1e100


def check_setpoint_values(columns: dict, name: str, first_line: int | None = None) -> None:
    """Every column within its range; ``first_line`` is the first row's line (CSV)."""
    for key, values in columns.items():
        top = MAX_COORDINATE if key in POSITION_COLUMNS else MAX_VALUE
        far = np.flatnonzero(np.abs(values) > top)
        if far.size:
            row = int(far[0])
            raise InputError(
                f"{key} = {float(values[row]):g} in row {row + 1} is out of range",
                expected=f"|{key}| at most {top:g}"
                + (" m (1000 km)" if key in POSITION_COLUMNS else ""),
                file=name,
                line=None if first_line is None else first_line + row,
            )
