"""Reading what the plots need from the columns and metadata, with checks."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import numpy as np

from nurbscli.errors import InputError
from nurbscli.plotting.style import DPI_MAX, DPI_MIN, FORMATS


def check_format(fmt) -> str:
    if not isinstance(fmt, str) or fmt.strip().lstrip(".").lower() not in FORMATS:
        raise InputError(f"plot format {fmt!r}", expected=" or ".join(FORMATS))
    return fmt.strip().lstrip(".").lower()


def check_dpi(dpi) -> float:
    if isinstance(dpi, bool) or not isinstance(dpi, numbers.Real) or not math.isfinite(dpi):
        raise InputError(f"dpi {dpi!r}", expected=f"a number from {DPI_MIN} to {DPI_MAX}")
    if not DPI_MIN <= dpi <= DPI_MAX:
        raise InputError(f"dpi {dpi!r}", expected=f"a number from {DPI_MIN} to {DPI_MAX}")
    return float(dpi)


def check_columns(columns, what: str, need=("t", "x", "y", "z")) -> dict[str, np.ndarray]:
    if not isinstance(columns, Mapping):
        raise InputError(
            f"{what}: columns are a {type(columns).__name__}", expected="a dict of columns"
        )
    for key in need:
        if key not in columns:
            raise InputError(f"{what}: no column {key!r}", expected=f"columns {', '.join(need)}")
    cols: dict[str, np.ndarray] = {}
    n = None
    for key, value in columns.items():
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{what}: column {key!r} is not numeric", expected="numbers") from None
        if arr.ndim != 1:
            raise InputError(
                f"{what}: column {key!r} has shape {arr.shape}", expected="a 1-D column"
            )
        if n is None:
            n = len(arr)
        elif len(arr) != n:
            raise InputError(
                f"{what}: column {key!r} has {len(arr)} rows, others {n}", expected="equal lengths"
            )
        if not np.all(np.isfinite(arr)):
            raise InputError(
                f"{what}: column {key!r} has a value that is not finite", expected="finite numbers"
            )
        cols[str(key)] = arr
    if n is None or n < 2:
        raise InputError(f"{what}: {n or 0} rows", expected="at least 2 rows")
    if "s" not in cols:  # arc length from the positions
        xyz = np.column_stack([cols["x"], cols["y"], cols["z"]])
        cols["s"] = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
    return cols


def job_title(job, meta: dict) -> str:
    for name in (job, meta.get("name")):
        if isinstance(name, str) and name.strip():
            return name.strip()
    return "nurbs job"


def finite_or_none(value) -> float | None:
    """A finite number (any sign), else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) else None


def positive_limit(meta: dict, key: str) -> float | None:
    """A positive finite number from the metadata, else None."""
    value = meta.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) and value > 0 else None


def meta_points(meta: dict, key: str) -> np.ndarray | None:
    """An (k, 3) array of finite points from the metadata, else None."""
    value = meta.get(key)
    if not isinstance(value, list) or not value:
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.ndim != 2 or arr.shape[1] != 3 or not np.all(np.isfinite(arr)):
        return None
    return arr


def meta_list(meta: dict, key: str, n: int) -> list | None:
    value = meta.get(key)
    return value if isinstance(value, list) and len(value) == n else None


def approach_rows(meta: dict, n: int) -> int:
    """The number of approach rows at the start (metadata ``approach_rows``;
    0 when absent or not a count below n)."""
    value = meta.get("approach_rows")
    if isinstance(value, bool) or not isinstance(value, int) or not 0 < value < n:
        return 0
    return value


def setpoint_counts(meta: dict, n: int, rows: int) -> tuple[int, int]:
    """(setpoints, approach setpoints) of the run whose ``n`` plotted rows hold
    ``rows`` approach rows: a long run's own counts (metadata ``setpoint_rows``,
    :mod:`nurbscli.plotting.reduce`) when given, else n and rows."""
    counts = meta.get("setpoint_rows")
    if isinstance(counts, dict) and {"total", "approach"} <= set(counts):
        return int(counts["total"]), int(counts["approach"])
    return n, rows
