"""A taught program's preprocessing, in the order of spec section 1.

1. Merge near-duplicate waypoints (:func:`merge_near_duplicates`).
2. With a fit tolerance, simplify the polyline by Douglas-Peucker
   (:func:`~nurbscli.curve.douglas_peucker.douglas_peucker`) for the corner
   and reversal tests only.
3. Classify each waypoint as stop, blended corner or smooth (:func:`classify`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.douglas_peucker import douglas_peucker, merge_close_vertices
from nurbscli.curve.fit_records import Merged, Reversal
from nurbscli.curve.taught_program import (
    MERGE_ABSOLUTE,
    MERGE_FRACTION,
    REVERSAL_ANGLE,
    TaughtProgram,
)
from nurbscli.errors import WaypointError
from nurbscli.modes import Corners

SMOOTH, STOP, BLEND = 0, 1, 2
"""Waypoint kinds (int8 codes in :attr:`Classified.kind`)."""

STOP_REASONS = ("", "stop", "dwell", "reversal", "corner")
"""Why a waypoint stops (codes in :attr:`Classified.reason`; 0: it does not, or it
is one of the path's ends)."""

TURN_EPSILON = 1e-6
"""A point with its own ``blend`` is a corner when it turns by more than this
[rad]: below any taught corner, above the round-off of the angle of two
segments (~1e-16 / their relative length)."""

CORNER_SEGMENT = 20.0
"""With ``fit_tol``, turns are measured on simplified segments at least this
many fit tolerances long (shorter runs of vertices are thinned): a vertex is
uncertain by ~fit_tol, so a segment of 20 fit_tol turns by at most ~0.1 rad
of noise at each end -- far below the 30 deg corner and 150 deg reversal tests."""


@dataclass(frozen=True, kw_only=True, eq=False)
class MergedProgram:
    """The program after merging (spec section 1).

    Attributes
    ----------
    points : (k, 3) array [m]
        Kept positions (the earliest of each merged run).
    numbers : (k,) int array
        Number of each kept point in the taught file (1-based).
    group : (m,) int array
        Kept index of every taught waypoint.
    stop, blend, dwell, feed : (k,) arrays
        Merged attributes: a stop if any of the run was one (1 > 0 > NaN; a
        dwell counts as a stop), the largest dwell, the smallest feed, the
        smallest blend.
    merged : tuple of Merged
        (N, N-1, distance), in the taught numbering.
    orientation, departure : (k, 4) arrays or None
        The run's first and last taught orientation [w, x, y, z] (NaN rows
        where none is given); None without orientations. A run whose two
        differ is a stop with a rest-to-rest reorientation (spec section 1).
    """

    points: np.ndarray
    numbers: np.ndarray
    group: np.ndarray
    stop: np.ndarray
    blend: np.ndarray
    dwell: np.ndarray
    feed: np.ndarray
    merged: tuple[Merged, ...]
    orientation: np.ndarray | None = None
    departure: np.ndarray | None = None


REORIENT_ANGLE = 1e-9
"""Merged points whose orientations differ by more than this [rad] stop and
reorient there (below it the two are the same orientation, to round-off)."""


def _merged_orientations(quat, starts: np.ndarray):
    """Each run's first and last given orientation, (k, 4) each (NaN: none given)."""
    if quat is None:
        return None, None
    m = len(quat)
    given = ~np.isnan(quat).all(axis=1)
    idx = np.arange(m)
    first = np.minimum.reduceat(np.where(given, idx, m), starts)
    last = np.maximum.reduceat(np.where(given, idx, -1), starts)
    padded = np.vstack([quat, np.full((1, 4), np.nan)])
    return padded[first], padded[np.where(last < 0, m, last)]


def reorients(arrival: np.ndarray | None, departure: np.ndarray | None) -> np.ndarray:
    """(k,) bool: the kept points whose run turns the tool (arrival != departure)."""
    if arrival is None:
        return np.zeros(0, dtype=bool)
    dot = np.abs(np.einsum("ij,ij->i", arrival, departure))
    angle = 2.0 * np.arccos(np.clip(np.nan_to_num(dot, nan=1.0), 0.0, 1.0))
    return angle > REORIENT_ANGLE


def merge_near_duplicates(program: TaughtProgram) -> MergedProgram:
    """Merge waypoint N into N-1 when |P_N - P_{N-1}| is below 0.01 x the
    shorter of its other neighbouring segments, or below 1e-9 m (spec section 1).

    Vectorized over the taught points: each test reads the taught neighbouring
    segments, so a run of several near-equal points is merged only where the
    rule holds for each pair. In a run, the earliest position is kept.
    """
    q = program.points
    m = len(q)
    d = np.linalg.norm(np.diff(q, axis=0), axis=1)  # d[k] = |P_{k+2} - P_{k+1}|, 1-based
    prev = np.concatenate([[np.inf], d[:-1]])
    nxt = np.concatenate([d[1:], [np.inf]])
    shorter = np.minimum(prev, nxt)
    threshold = np.where(np.isfinite(shorter), MERGE_FRACTION * shorter, 0.0)
    merge = (d < threshold) | (d < MERGE_ABSOLUTE)
    new = np.concatenate([[True], ~merge])
    starts = np.flatnonzero(new)
    if len(starts) < 2:
        raise WaypointError(
            f"all {m} waypoints merge into one point",
            expected="at least 2 distinct waypoints",
            waypoint=1,
            attribute="p",
        )
    stop = np.where(np.isnan(program.stop), -1.0, program.stop)
    stop = np.maximum(stop, np.where(np.isnan(program.dwell), -1.0, 1.0))  # dwell implies stop
    stop = np.maximum.reduceat(stop, starts)
    arrival, departure = _merged_orientations(program.orientation, starts)
    turning = reorients(arrival, departure)
    if turning.size:
        stop = np.where(turning, 1.0, stop)
    records = tuple(
        Merged(waypoint=int(k) + 2, into=int(k) + 1, distance=float(d[k]))
        for k in np.flatnonzero(merge)
    )
    return MergedProgram(
        points=q[starts],
        numbers=starts + 1,
        group=np.cumsum(new) - 1,
        stop=np.where(stop < 0, np.nan, stop),
        blend=np.fmin.reduceat(program.blend, starts),
        dwell=np.fmax.reduceat(program.dwell, starts),
        feed=np.fmin.reduceat(program.feed, starts),
        merged=records,
        orientation=arrival,
        departure=departure,
    )


def turn_angles(points: np.ndarray) -> np.ndarray:
    """Turn angle at each point of a polyline, (n,) [rad] in [0, pi]; 0 at the ends.

    The angle between the incoming and outgoing segments, by
    atan2(|a x b|, a . b) (accurate for small and near-pi turns alike).
    """
    turn = np.zeros(len(points))
    if len(points) > 2:
        a = points[1:-1] - points[:-2]
        b = points[2:] - points[1:-1]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        turn[1:-1] = np.arctan2(cross, np.einsum("ij,ij->i", a, b))
    return turn


@dataclass(frozen=True, kw_only=True, eq=False)
class Classified:
    """Each kept waypoint's role.

    Attributes
    ----------
    kind : (k,) int8 array
        SMOOTH, STOP or BLEND; the two ends are STOP (they always end a piece).
    reason : (k,) int8 array
        Why a STOP point inside the path stops (an index into STOP_REASONS).
    tolerance : (k,) array [m]
        Requested blend tolerance of each BLEND point, NaN elsewhere.
    turn : (k,) array [rad]
        Turn angle on the (simplified) polyline; 0 off its vertices.
    vertices : (V,) int array
        The simplified polyline's vertices (every point without ``fit_tol``).
    reversals : tuple of Reversal
        Automatic reversal stops, in the taught numbering (each a warning).
    """

    kind: np.ndarray
    reason: np.ndarray
    tolerance: np.ndarray
    turn: np.ndarray
    vertices: np.ndarray
    reversals: tuple[Reversal, ...]


def polyline_vertices(merged: MergedProgram, keep: np.ndarray, fit_tol: float | None):
    """The vertices the corner tests measure turns on: every point, or with
    ``fit_tol`` the Douglas-Peucker polyline, thinned where its segments are
    shorter than CORNER_SEGMENT x fit_tol."""
    q = merged.points
    if fit_tol is None:
        return np.arange(len(q))
    vertices = douglas_peucker(q, fit_tol, keep=keep)
    return merge_close_vertices(q, vertices, CORNER_SEGMENT * fit_tol, keep=keep)


def classify(
    merged: MergedProgram,
    *,
    corners: Corners,
    blend: float,
    corner_angle: float,
    fit_tol: float | None,
) -> Classified:
    """Stop / blend / smooth for each kept waypoint (spec section 1).

    In order: ``stop: true`` (or a dwell) is a stop; a turn above 150 deg is a
    stop unless the point says ``stop: false`` (recorded for the warning); a
    point with its own ``blend`` that turns at all (> 1e-6 rad) is a blended
    corner; corners ``stop`` makes a turn above ``corner_angle`` a stop
    (unless the point says ``stop: false``); corners ``blend`` makes it a
    blended corner of tolerance ``blend``; everything else is smooth.

    Parameters
    ----------
    merged : MergedProgram
    corners : Corners
    blend : float [m]
        The program's tolerance for corners ``blend``.
    corner_angle : float [rad]
    fit_tol : float or None [m]
        With a value, turns are measured on the simplified polyline
        (:func:`polyline_vertices`).
    """
    stop_true = merged.stop == 1.0
    stop_false = merged.stop == 0.0
    own = ~np.isnan(merged.blend)
    vertices = polyline_vertices(merged, stop_true | own, fit_tol)
    turn = np.zeros(len(merged.points))
    turn[vertices] = turn_angles(merged.points[vertices])
    automatic = np.isnan(merged.stop)
    reversal = (turn > REVERSAL_ANGLE) & automatic
    sharp = turn > corner_angle
    corner_stop = (corners is Corners.STOP) & sharp & ~stop_false & ~own
    is_stop = stop_true | reversal | corner_stop
    is_blend = ~is_stop & ((own & (turn > TURN_EPSILON)) | ((corners is Corners.BLEND) & sharp))
    kind = np.where(is_stop, STOP, np.where(is_blend, BLEND, SMOOTH)).astype(np.int8)
    dwell = ~np.isnan(merged.dwell)
    reason = np.select([dwell, stop_true, reversal, corner_stop], [2, 1, 3, 4], default=0).astype(
        np.int8
    )
    kind[[0, -1]] = STOP
    reason[[0, -1]] = 0
    tolerance = np.where(kind == BLEND, np.where(own, merged.blend, blend), np.nan)
    records = tuple(
        Reversal(waypoint=int(merged.numbers[i]), turn=float(turn[i]))
        for i in np.flatnonzero(reversal[1:-1]) + 1
    )
    return Classified(
        kind=kind,
        reason=reason,
        tolerance=tolerance,
        turn=turn,
        vertices=vertices,
        reversals=records,
    )
