"""A path of several pieces: the pieces' plans joined into one run of setpoints.

Each piece between two stops is planned and period-locked on its own (its
own stretch lambda >= 1), so a setpoint lands exactly on every stop. The
runs are joined end to start (the stop's setpoint once), with the dwell at
each stop as repeated setpoints at rest, rounded up to whole periods.
Every per-row quantity of the pieces (joints, binding masks) is joined the
same way through :meth:`PathPlan.gather`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nurbscli.plan.lookahead import Plan
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.stops import Piece

# Dwell rounded up to whole periods, but not for round-off: 0.5 s at 2 ms
# is 250 periods even when 0.5/0.002 comes out as 250.00000000000003.
DWELL_ROUNDING = 1e-9

# Setpoint fields that are rates: 0 on a dwell row (the tool rests).
RATES = ("feed", "accel", "accel_normal", "jerk", "chord_error")


@dataclass(frozen=True, kw_only=True, eq=False)
class PathPlan:
    """The whole path's setpoints and what each piece produced.

    Attributes
    ----------
    setpoints : Setpoints, the joined run (t = k*T)
    plans : one Plan per piece, in path order
    pieces : the pieces
    source : (N, 2) int, for each row: its piece and its row in that piece's run
    dwell : (N,) bool, the rows that are dwell (a repeated setpoint at rest)
    stops : ((t [s], u), ...) of the interior stops, where the tool arrives
    turning : (N,) bool, the rows inside a rest-to-rest reorientation at a
        stop (the stop's setpoint with feed 0; their orientation and joints
        are the turn's, see :meth:`fill_turns`)
    turn_rows : one (n_i,) int array per turn, its rows in path order
    turns : the turns (objects with ``after``, the piece, and ``rows``), in path order
    """

    setpoints: Setpoints
    plans: tuple[Plan, ...]
    pieces: tuple[Piece, ...]
    source: np.ndarray
    dwell: np.ndarray
    stops: tuple[tuple[float, float], ...]
    turning: np.ndarray | None = None
    turn_rows: tuple[np.ndarray, ...] = ()
    turns: tuple = ()

    def gather(self, per_piece: list[np.ndarray], rest: float | None = None) -> np.ndarray:
        """A per-row quantity of the pieces, (rows_i, ...) each, laid out as the
        joined rows; dwell rows repeat the stop's row, or hold ``rest``."""
        offsets = np.concatenate([[0], np.cumsum([len(v) for v in per_piece])[:-1]])
        out = np.concatenate(per_piece)[offsets[self.source[:, 0]] + self.source[:, 1]]
        held = self.dwell if self.turning is None else self.dwell | self.turning
        if rest is not None and held.any():
            out[held] = rest
        return out

    def fill_turns(self, out: np.ndarray, per_turn: list[np.ndarray]) -> np.ndarray:
        """``out`` (N, ...) with each turn's rows set from its (N_i + 1, ...)
        values (their first and last rows are the stop's and the next piece's)."""
        for rows, values in zip(self.turn_rows, per_turn, strict=True):
            out[rows] = values[1 : 1 + len(rows)]
        return out


def dwell_periods(dwell: float, period: float) -> int:
    """Whole periods of rest for a dwell [s] (rounded up)."""
    return max(0, math.ceil(dwell / period - DWELL_ROUNDING)) if dwell > 0 else 0


def join_pieces(
    plans: list[Plan], pieces: list[Piece], start_dwell: float, period: float, turns=()
) -> PathPlan:
    """Join the pieces' setpoints into one run with the dwells (and ``turns``,
    each with ``after`` its piece and ``rows`` its count) between them."""
    from dataclasses import replace

    runs = [p.setpoints for p in plans]
    layout = {int(x.after): int(x.rows) for x in turns}
    joined = join_runs(runs, pieces, start_dwell, period, plans=plans, turns=layout)
    return replace(joined, turns=tuple(turns))


def join_runs(
    runs: list[Setpoints],
    pieces: list[Piece],
    start_dwell: float,
    period: float,
    plans=(),
    turns: dict[int, int] | None = None,
) -> PathPlan:
    """Join the pieces' runs of setpoints (each from its piece's start) into one.

    ``turns`` maps a piece to the rows of the turn at its end stop (after
    its dwell); the next piece then keeps its first row (the turn's end).
    """
    src, dwell, stops, turning = _layout(runs, pieces, start_dwell, period, turns or {})
    lengths = np.array([sp.s[-1] for sp in runs])
    offset_s = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    partial = PathPlan(
        setpoints=runs[0],
        plans=tuple(plans),
        pieces=tuple(pieces),
        source=src,
        dwell=dwell,
        stops=(),
        turning=turning > 0,
    )
    fields = {}
    for name in ("u", "s", "xyz", *RATES):
        values = [getattr(sp, name) for sp in runs]
        if name == "s":
            values = [v + o for v, o in zip(values, offset_s, strict=True)]
        fields[name] = partial.gather(values, rest=0.0 if name in RATES else None)
    t = np.arange(len(src)) * period
    setpoints = Setpoints(t=t, **fields)
    return PathPlan(
        setpoints=setpoints,
        plans=tuple(plans),
        pieces=tuple(pieces),
        source=src,
        dwell=dwell,
        stops=tuple((float(t[k]), float(runs[i].u[-1])) for i, k in stops),
        turning=turning > 0,
        turn_rows=tuple(np.flatnonzero(turning == i + 1) for i in sorted(turns or {})),
    )


def _layout(runs, pieces, start_dwell: float, period: float, turns: dict[int, int]):
    """(piece, row) of every joined row, the dwell rows, (piece, row) of each
    interior stop, and each row's turn (piece + 1 of the turn's stop, 0: none)."""
    src: list[np.ndarray] = []
    dwell: list[np.ndarray] = []
    turning: list[np.ndarray] = []
    stops = []
    count = 0

    def rest(piece_index: int, row: int, n: int, turn: int = 0) -> None:
        nonlocal count
        src.append(np.column_stack([np.full(n, piece_index), np.full(n, row)]))
        dwell.append(np.full(n, turn == 0))
        turning.append(np.full(n, turn))
        count += n

    start = dwell_periods(start_dwell, period)
    if start:
        rest(0, 0, start)
    for i, (run, piece) in enumerate(zip(runs, pieces, strict=True)):
        n = len(run.t)
        # the previous piece's last row is this one's first (a turn's end keeps it)
        skip = 1 if count and (i - 1) not in turns else 0
        rows = np.arange(skip, n)
        src.append(np.column_stack([np.full(len(rows), i), rows]))
        dwell.append(np.zeros(len(rows), dtype=bool))
        turning.append(np.zeros(len(rows), dtype=int))
        count += len(rows)
        if i + 1 < len(pieces):
            stops.append((i, count - 1))
        periods = dwell_periods(piece.dwell, period)
        if periods:
            rest(i, n - 1, periods)
        if turns.get(i):
            rest(i, n - 1, turns[i], turn=i + 1)
    return np.concatenate(src), np.concatenate(dwell), stops, np.concatenate(turning)
