"""What a taught program's fit reports: warning records and the ``fit`` block (spec sections 2, 9).

Numbers are SI (m, rad, s); waypoints are numbered from 1 in the taught
file's order, merged ones included. Nothing here prints: the job layer
formats the warnings (``waypoint N merged into waypoint N-1 (D mm apart)``)
with each waypoint's file and line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, kw_only=True)
class Merged:
    """Waypoint ``waypoint`` merged into ``into`` (its predecessor), ``distance`` [m] apart."""

    waypoint: int
    into: int
    distance: float


@dataclass(frozen=True, kw_only=True)
class Reversal:
    """Waypoint ``waypoint`` turns the path back by ``turn`` [rad] > 150 deg: made a stop."""

    waypoint: int
    turn: float


@dataclass(frozen=True, kw_only=True)
class BlendReduced:
    """The blend at ``waypoint`` reduced from ``requested`` to ``used`` [m]: its zone
    would have passed half a neighbouring segment."""

    waypoint: int
    requested: float
    used: float


@dataclass(frozen=True, kw_only=True)
class Stray:
    """The curve between waypoints ``first`` and ``last`` leaves their segment by
    ``deviation`` [m], more than both 0.1 x the segment and 1 mm."""

    first: int
    last: int
    deviation: float


FitWarning = Merged | Reversal | BlendReduced | Stray


@dataclass(frozen=True, kw_only=True)
class FitStop:
    """An interior stop of the fit: at waypoint ``waypoint``, parameter ``u`` (a knot
    of multiplicity 3), resting ``dwell`` [s]; ``reason`` is ``stop`` (taught
    ``stop: true``), ``dwell``, ``reversal`` or ``corner`` (``--corners stop``)."""

    waypoint: int
    u: float
    dwell: float
    reason: str


@dataclass(frozen=True, kw_only=True)
class Blend:
    """A blended corner at ``waypoint``.

    Attributes
    ----------
    waypoint : int
    u : float
        Parameter of the blend's point nearest the corner.
    requested, used : float [m]
        The tolerance asked for and the one used (the closest approach).
    turn : float [rad]
        The corner's turn angle.
    u_start, u_end : float
        The blend's parameter interval (its ends join the neighbouring pieces
        at knots of multiplicity 3).
    zone : float [m]
        |A - P| = |B - P|: how far along each segment the blend starts.
    """

    waypoint: int
    u: float
    requested: float
    used: float
    turn: float
    u_start: float
    u_end: float
    zone: float


class RecordTable:
    """Columnar records: one read-only array per field, so that a program with
    1e5 blends costs arrays, not 1e5 Python objects. ``len``, indexing and
    iteration give the record dataclass (:attr:`record`)."""

    record: type
    fields: tuple[str, ...]

    def __init__(self, **columns) -> None:
        n = {len(v) for v in columns.values()}
        if len(n) > 1 or set(columns) != set(self.fields):
            raise ValueError(f"{type(self).__name__} needs equal-length columns {self.fields}")
        for name, value in columns.items():
            arr = np.array(value)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __setattr__(self, name, value) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __len__(self) -> int:
        return len(getattr(self, self.fields[0]))

    def __getitem__(self, i):
        """The i-th record; a slice gives a list of records."""
        if isinstance(i, slice):
            return [self[k] for k in range(len(self))[i]]
        return self.record(**{f: getattr(self, f)[i].item() for f in self.fields})

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __eq__(self, other) -> bool:
        return isinstance(other, type(self)) and list(self) == list(other)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({list(self)!r})"

    @classmethod
    def empty(cls):
        return cls(**{f: [] for f in cls.fields})


class FitStops(RecordTable):
    """Columns of :class:`FitStop`."""

    record = FitStop
    fields = ("waypoint", "u", "dwell", "reason")


class Blends(RecordTable):
    """Columns of :class:`Blend`."""

    record = Blend
    fields = ("waypoint", "u", "requested", "used", "turn", "u_start", "u_end", "zone")


@dataclass(frozen=True, kw_only=True, eq=False)
class FitReport:
    """What the fit reports: the curve file's ``fit`` block, and the warnings' records.

    Attributes
    ----------
    polyline_deviation : float [m]
        The curve's largest distance from the taught polyline.
    waypoint_deviation : float [m]
        The fitted waypoints' largest distance from the curve; 0 when interpolating.
    n_control_points : int
    merged : tuple of Merged
    stops : FitStops
        The interior stops, in order.
    blends : Blends
    reversals : tuple of Reversal
        The automatic reversal stops (each a warning).
    strays : tuple of Stray
    approximating : bool
        Fitted with a tolerance (``--fit-tol``).
    trials : int
        Least-squares solves of the control-point search (0 when interpolating).
    """

    polyline_deviation: float
    waypoint_deviation: float
    n_control_points: int
    merged: tuple[Merged, ...] = ()
    stops: FitStops = field(default_factory=FitStops.empty)
    blends: Blends = field(default_factory=Blends.empty)
    reversals: tuple[Reversal, ...] = ()
    strays: tuple[Stray, ...] = ()
    approximating: bool = False
    trials: int = 0

    @property
    def reduced(self) -> tuple[BlendReduced, ...]:
        """The blends whose tolerance the half-segment rule reduced."""
        b = self.blends
        return tuple(
            BlendReduced(
                waypoint=int(b.waypoint[j]), requested=float(b.requested[j]), used=float(b.used[j])
            )
            for j in np.flatnonzero(b.used < b.requested)
        )

    @property
    def warnings(self) -> tuple[FitWarning, ...]:
        """Merged, Reversal, BlendReduced and Stray records, in that order."""
        return (*self.merged, *self.reversals, *self.reduced, *self.strays)
