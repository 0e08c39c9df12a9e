"""The setpoint CSV: ``# key: value`` metadata lines, one header, SI columns.

Metadata values are JSON (numbers, strings, lists, null), so limits, the
waypoints and the job name travel with the data and plots can show them.
"""

from __future__ import annotations

import io
import json
import os

import numpy as np

from nurbscli.errors import InputError
from nurbscli.io.atomic import read_text, write_output
from nurbscli.io.numformat import format_pieces
from nurbscli.plan.setpoints import SetpointMeta, Setpoints

SETPOINTS_FORMAT = "nurbs-setpoints/1"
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
PARALLEL_FORMAT_ROWS = 100_000  # below this a worker costs more than it saves


def _style(name: str) -> tuple:
    if name in _STYLES:
        return _STYLES[name]
    return POSITION if name.startswith("q") else DERIVED


def setpoint_table(sp: Setpoints) -> tuple[list[str], list[tuple], np.ndarray]:
    """Column names, styles and the (N, ncol) data matrix."""
    columns = sp.columns()
    names = list(columns)
    data = np.column_stack(list(columns.values()))
    data += 0.0  # turns -0.0 (a joint at rest) into 0.0, which prints without a sign
    return names, [_style(n) for n in names], data


def format_setpoints(sp: Setpoints, meta: SetpointMeta | dict) -> bytes:
    """The whole CSV as UTF-8; rows are formatted in bulk, not one by one."""
    return b"".join(setpoint_pieces(sp, meta))


def setpoint_pieces(sp: Setpoints, meta: SetpointMeta | dict) -> list[bytes]:
    """The CSV as consecutive pieces of UTF-8 (header first)."""
    names, styles, data = setpoint_table(sp)
    if isinstance(meta, SetpointMeta):
        meta = meta.to_dict()
    head = [f"# format: {SETPOINTS_FORMAT}"]
    for key, value in meta.items():
        if key == "format":
            continue
        head.append(f"# {key}: {json.dumps(value, separators=(',', ':'))}")
    if sp.q is not None:
        head.append(f"# joint_names: {json.dumps(list(sp.joint_names))}")
        head.append(f"# joint_units: {json.dumps(list(sp.joint_units))}")
    text = "".join(["\n".join(head), "\n", ",".join(names), "\n"])
    return [text.encode("utf-8"), *format_rows(data, styles)]


def format_rows(data: np.ndarray, styles: list[tuple]) -> list[bytes]:
    """All rows, in bulk (nurbscli.io.numformat).

    Above PARALLEL_FORMAT_ROWS rows the second half is formatted in a forked
    child (which inherits the data, so nothing is pickled) and sent back
    through a pipe while this process does the first half (2 cores here).
    """
    n = len(data)
    if n < PARALLEL_FORMAT_ROWS or (os.cpu_count() or 1) < 2 or not hasattr(os, "fork"):
        return format_pieces(data, styles)
    half = n // 2
    try:
        read_end, write_end = os.pipe()
    except OSError:
        return format_pieces(data, styles)
    try:
        pid = os.fork()
    except OSError:  # no fork here: do it all in this process
        os.close(read_end)
        os.close(write_end)
        return format_pieces(data, styles)
    if pid == 0:  # the child: format, send, and leave without any cleanup of the parent's
        status = 1
        try:
            os.close(read_end)
            with os.fdopen(write_end, "wb") as out:
                for piece in format_pieces(data[half:], styles):
                    out.write(piece)
            status = 0
        finally:
            os._exit(status)
    os.close(write_end)
    inp = os.fdopen(read_end, "rb")
    try:
        first = format_pieces(data[:half], styles)
        second = inp.read()
    finally:  # also when this half fails: never leave the child blocked on the pipe
        inp.close()
        _, status = os.waitpid(pid, 0)
    if status != 0:  # the child failed: do its half here
        return first + format_pieces(data[half:], styles)
    return [*first, second]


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
        except json.JSONDecodeError:
            meta[key.strip()] = value
    return meta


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
    fmt = meta.get("format", SETPOINTS_FORMAT)
    if fmt != SETPOINTS_FORMAT:
        raise InputError(f"format {fmt!r}", expected=SETPOINTS_FORMAT, file=name)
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
    return {h: data[:, k] for k, h in enumerate(header)}, meta
