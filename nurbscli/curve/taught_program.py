"""A taught program: waypoints and their optional attributes (spec section 1), validated.

Positions are in metres, dwells in seconds, feeds in m/s, blends in metres;
a quaternion is scalar first. Every attribute is an (m,) array with NaN for
"not given", so the preprocessing runs on arrays, never on per-point objects.
Errors are :class:`~nurbscli.errors.WaypointError`, naming the waypoint by its
number in the taught file; the shell maps that to the file's line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nurbscli.errors import WaypointError

MERGE_FRACTION = 0.01
"""Spec section 1: waypoint N merges into N-1 when closer than this fraction of
the shorter of its other neighbouring segments (a point taught twice)."""

MERGE_ABSOLUTE = 1e-9
"""Spec section 1: ... or closer than this [m], whatever the neighbours (1 nm
is far below any robot's repeatability: such points are the same point)."""

REVERSAL_ANGLE = math.radians(150.0)
"""Spec section 1: a turn by more than this is a reversal, made a stop."""

CORNER_ANGLE_DEFAULT = math.radians(30.0)
"""Spec section 1: the default ``--corner-angle`` of the ``stop``/``blend`` corners."""

BLEND_DEFAULT = 1e-3
"""Spec section 1: the default ``--blend`` [m] when corners is ``blend``."""

QUATERNION_NORM_TOL = 1e-6
"""A taught quaternion must be unit to this: pendants write 6 or more digits;
a larger error is a typing mistake, not round-off."""

ATTRIBUTES = ("stop", "blend", "dwell", "feed")


def _column(name: str, values, m: int) -> np.ndarray:
    """(m,) float array, NaN where not given (None or NaN)."""
    if values is None:
        return np.full(m, np.nan)
    try:
        if isinstance(values, np.ndarray) and values.dtype.kind in "fiu":
            arr = values.astype(float).reshape(-1)
        else:
            arr = np.array([np.nan if v is None else v for v in values], dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise WaypointError(
            f"{name} values are not numeric", expected="numbers or None", attribute=name
        ) from None
    if arr.shape != (m,):
        raise WaypointError(
            f"{len(arr)} {name} values for {m} waypoints",
            expected="one per waypoint",
            attribute=name,
        )
    return arr


def _first_bad(name: str, arr: np.ndarray, bad: np.ndarray, what: str, expected: str) -> None:
    hit = np.flatnonzero(bad)
    if hit.size:
        i = int(hit[0])
        raise WaypointError(
            what.format(name=name, value=float(arr[i])),
            expected=expected,
            waypoint=i + 1,
            attribute=name,
        )


def _check_attributes(cols: dict[str, np.ndarray]) -> None:
    """Values in range, and no attributes that contradict each other."""
    given = {k: ~np.isnan(v) for k, v in cols.items()}
    stop = cols["stop"]
    _first_bad(
        "stop",
        stop,
        given["stop"] & ~np.isin(stop, (0.0, 1.0)),
        "{name} is {value!r}",
        "true or false",
    )
    for name, unit, noun in (
        ("blend", "m", "a length"),
        ("dwell", "s", "a time"),
        ("feed", "m/s", "a speed"),
    ):
        arr = cols[name]
        bad = given[name] & ~((arr > 0) & np.isfinite(arr))
        _first_bad(name, arr, bad, "{name} is {value:g} " + unit, f"{noun} > 0")
    dwell, blend = given["dwell"], given["blend"]
    _first_bad(
        "dwell",
        cols["dwell"],
        dwell & (stop == 0.0),
        "dwell {value:g} s with stop: false",
        "no dwell, or stop: true (a dwell rests at a stop)",
    )
    _first_bad(
        "blend",
        cols["blend"],
        blend & ((stop == 1.0) | dwell),
        "blend with a stop (stop: true or a dwell)",
        "a blended corner or a stop, not both",
    )
    _first_bad(
        "feed",
        cols["feed"],
        (np.arange(len(stop)) == 0) & given["feed"],
        "feed on the first waypoint, which ends no segment",
        "feed on a later waypoint: it limits the segment from the previous one",
    )


def _check_orientation(quat) -> np.ndarray | None:
    """(m, 4) unit quaternions [w, x, y, z], NaN rows where not given, or None."""
    if quat is None:
        return None
    q = np.array(quat, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise WaypointError(f"orientations have shape {q.shape}", expected="(m, 4) [w, x, y, z]")
    given = ~np.isnan(q).all(axis=1)
    norm = np.linalg.norm(q, axis=1)
    bad = given & ~(np.abs(norm - 1.0) <= QUATERNION_NORM_TOL)
    _first_bad(
        "quat",
        norm,
        bad,
        "the orientation's quaternion has norm {value:.9g}",
        "a unit quaternion [w, x, y, z]",
    )
    return q


def quaternion_from_rpy(rpy) -> np.ndarray:
    """Unit quaternions [w, x, y, z] of R = Rz(yaw) Ry(pitch) Rx(roll) (URDF), (m, 4);
    a NaN row stays NaN."""
    r, p, y = (0.5 * np.asarray(rpy, dtype=float).reshape(-1, 3)).T
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=1,
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class TaughtProgram:
    """Taught waypoints and their optional attributes (spec section 1).

    Parameters
    ----------
    points : (m, 3) array [m]
        Positions in file order, m >= 2, finite.
    stop : (m,) sequence of bool or None, optional
        ``True`` an exact stop, ``False`` never a stop (keeps a reversal
        smooth), ``None`` automatic.
    blend : (m,) sequence of float or None, optional
        The point's own corner tolerance [m], > 0.
    dwell : (m,) sequence of float or None, optional
        Rest [s] > 0 at the point; implies a stop.
    feed : (m,) sequence of float or None, optional
        Speed limit [m/s] > 0 on the segment from the previous waypoint to this one.
    orientation : (m, 4) array or None, optional
        Tool orientations as unit quaternions [w, x, y, z], NaN rows where not
        given. Read and kept; the fit does not support them yet.
    names : (m,) sequence of str or None, optional
        Labels of the points.

    Notes
    -----
    After construction every attribute is a read-only (m,) float array with
    NaN for "not given" (``stop``: 1.0, 0.0 or NaN).
    """

    points: np.ndarray
    stop: np.ndarray | None = None
    blend: np.ndarray | None = None
    dwell: np.ndarray | None = None
    feed: np.ndarray | None = None
    orientation: np.ndarray | None = None
    names: tuple[str | None, ...] | None = None

    def __post_init__(self) -> None:
        try:
            q = np.array(self.points, dtype=float)
        except (TypeError, ValueError):
            raise WaypointError(
                "waypoints are not numeric", expected="(m, 3) numbers", attribute="p"
            ) from None
        if q.ndim != 2 or q.shape[1] != 3 or len(q) < 2:
            raise WaypointError(
                f"waypoints have shape {q.shape}",
                expected="at least 2 points of 3 coordinates",
                attribute="p",
            )
        finite = np.isfinite(q).all(axis=1)
        _first_bad("p", q[:, 0], ~finite, "the position is not finite", "finite coordinates")
        m = len(q)
        cols = {k: _column(k, getattr(self, k), m) for k in ATTRIBUTES}
        cols["stop"] = _column("stop", _stops(self.stop), m)
        _check_attributes(cols)
        orientation = _check_orientation(self.orientation)
        for arr in (q, *cols.values(), *([] if orientation is None else [orientation])):
            arr.setflags(write=False)
        object.__setattr__(self, "points", q)
        for k, v in cols.items():
            object.__setattr__(self, k, v)
        object.__setattr__(self, "orientation", orientation)

    @property
    def oriented(self) -> np.ndarray:
        """Indices of the waypoints that carry an orientation, (k,) int."""
        if self.orientation is None:
            return np.zeros(0, dtype=int)
        return np.flatnonzero(~np.isnan(self.orientation).all(axis=1))


def _stops(stop):
    """True/False/None (or 1/0/NaN) as 1.0/0.0/NaN; other values pass through to be rejected."""
    if stop is None or (isinstance(stop, np.ndarray) and stop.dtype.kind in "fiu"):
        return stop
    return [
        np.nan if s is None else (float(s) if isinstance(s, bool | np.bool_) else s) for s in stop
    ]
