"""The whole path's setpoints, chunk by chunk: pieces joined with their dwells, and the joints.

The look-ahead plans each piece between two stops once and keeps its
accepted samples (:class:`nurbscli.plan.rows.SetpointRows`); this module
lays them out as :func:`nurbscli.plan.path_plan.join_pieces` would (each
piece from the previous one's last row, the dwell rows at rest after its
stop, then the rest-to-rest turn there if any, t = k T), adds the joint
columns per chunk, and hands out the rows in order as often as asked, never
holding more than a few chunks. Every per-row field of the setpoints flows
through (the rest rule: the rates are 0 on a dwell row, everything else
repeats the stop's row; a turn's rows are the stop's at rest with the
turn's orientation, angular speed and joints).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from nurbscli.job.summary import binding_masks
from nurbscli.plan.path_plan import RATES, dwell_periods
from nurbscli.plan.rows import concat_rows, take_rows
from nurbscli.plan.setpoints import Setpoints

JOINT_RATES = ("dq", "ddq", "omega")  # joint and angular rates: 0 on a dwell row as well


@dataclass(frozen=True, kw_only=True, eq=False)
class PathRun:
    """The planned path, re-readable chunk by chunk.

    Attributes
    ----------
    plans, pieces : one Plan per piece and the pieces, in path order
    paths : the joint path of each piece (empty without a robot)
    robot : the Robot, or None
    limits : Limits
    start_dwell : int, periods of rest before the first piece
    chunk : int, the most rows :meth:`chunks` yields at once
    frames : the orientation of each piece (PieceFrames), or () (position only)
    angular : the AngularLimits of an orientation, or None
    turns : the rest-to-rest turns at the stops (:class:`nurbscli.job.turn_stage.Turn`),
        in path order: each piece's after its stop's dwell, the next piece then
        keeping its first row (the turn's end); one with ``after`` -1 before the
        first piece (after the start dwell), one after the last piece's dwell
        ending the run
    """

    plans: tuple
    pieces: tuple
    paths: tuple
    robot: object
    limits: object
    start_dwell: int
    chunk: int
    frames: tuple = ()
    angular: object = None
    turns: tuple = ()

    def _dwells(self) -> list[int]:
        return [dwell_periods(p.dwell, self.limits.period) for p in self.pieces]

    def _turn_at(self) -> dict[int, object]:
        """The turns by the piece whose end stop they are at (-1: before the first)."""
        return {int(turn.after): turn for turn in self.turns}

    def _span(self, turn) -> tuple[int, int]:
        """[first, end) of the turn's profile rows that the run holds. At a stop
        its first row is the stop's and its last the next piece's first; before
        the path its first row starts the run (the start dwell's rows stand in
        for it when there is a dwell) and its last is the first piece's first;
        after the path its last row ends the run."""
        n = turn.profile.periods
        if turn.after < 0:
            return (1 if self.start_dwell else 0), n
        return 1, (n + 1 if turn.after == len(self.plans) - 1 else n)

    def _turn_count(self, turn) -> int:
        lo, hi = self._span(turn)
        return hi - lo

    def _skips(self, i: int, turns: dict) -> bool:
        """Piece ``i``'s first row is the row before it (no turn in ``turns`` between them)."""
        return (i > 0 or bool(self.start_dwell)) and (i - 1) not in turns

    def _head(self) -> int:
        """Rows before the first piece's: the start dwell's and the start turn's."""
        turn = self._turn_at().get(-1)
        return self.start_dwell + (0 if turn is None else self._turn_count(turn))

    def _layout(self) -> list[tuple[int, int, int]]:
        """Per piece, (its rows kept, its dwell rows, its turn's rows), as join_pieces lays them."""
        turns = self._turn_at()
        out = []
        for i, (plan, dwell) in enumerate(zip(self.plans, self._dwells(), strict=True)):
            turn = turns.get(i)
            kept = plan.rows.count - (1 if self._skips(i, turns) else 0)
            out.append((kept, dwell, 0 if turn is None else self._turn_count(turn)))
        return out

    @property
    def count(self) -> int:
        """Rows of the joined path."""
        return self._head() + sum(sum(rows) for rows in self._layout())

    @property
    def start_distance(self) -> float:
        """[m] how far the tool at the IK's start is from the path's start
        (the start turn's IK starts there when there is one); with a robot."""
        turn = self._turn_at().get(-1)
        if turn is not None and turn.start_distance is not None:
            return turn.start_distance
        return float(self.paths[0].start_distance)

    @property
    def dwell_rows(self) -> int:
        return self.start_dwell + sum(self._dwells())

    @property
    def stops(self) -> tuple[tuple[float, float], ...]:
        """((t [s], u), ...) of the interior stops."""
        out, count = [], self._head()
        for i, (plan, rows) in enumerate(zip(self.plans, self._layout(), strict=True)):
            count += rows[0]
            if i + 1 < len(self.plans):
                out.append((float((count - 1) * self.limits.period), float(plan.grid.u[-1])))
            count += rows[1] + rows[2]
        return tuple(out)

    @property
    def turn_rows(self) -> tuple[np.ndarray, ...]:
        """One (n_i,) int array per turn, its rows in path order (as PathPlan's)."""
        out, count, turns = [], self._head(), self._turn_at()
        if -1 in turns:
            out.append(np.arange(self.start_dwell, count))
        for i, (kept, dwell, rows) in enumerate(self._layout()):
            count += kept + dwell
            if i in turns:
                out.append(np.arange(count, count + rows))
            count += rows
        return tuple(out)

    def mask_names(self) -> list[str]:
        """The planner's binding masks' names, in the order the whole run's summary has them."""
        names = ["vmax"]
        for plan in self.plans:
            names += [s.name for s in plan.speeds if s.name != "vmax"]
        names += [k for k, v in (("amax", self.limits.amax), ("jmax", self.limits.jmax)) if v]
        return list(dict.fromkeys(names))

    def parts(self, offset: int = 0) -> Iterator[tuple[Setpoints, dict, tuple]]:
        """(setpoints, binding masks, (IK position residual [m], orientation
        residual [rad])) of consecutive rows, in path order, t = (k + offset) T;
        the quaternions' signs continuous over the whole path."""
        signs = SignCarry()
        for sp, masks, residual in self._raw_parts(offset):
            if sp.quat is not None:
                sp = replace(sp, quat=signs.next(sp.quat))
            yield sp, masks, residual

    def _raw_parts(self, offset: int):
        names, count, offset_s = self.mask_names(), 0, 0.0
        T, turns = self.limits.period, self._turn_at()
        for i, (plan, dwell) in enumerate(zip(self.plans, self._dwells(), strict=True)):
            skip = self._skips(i, turns)
            last = None
            for j, item in enumerate(plan.rows.items()):
                sp, masks, residual = self._piece_chunk(i, plan, item, names, offset_s)
                if j == 0 and i == 0:
                    for part in self._start(sp, offset, names):
                        yield part
                        count += part[0].count
                if j == 0 and skip:
                    sp, masks = take_rows(sp, 1, sp.count), {k: m[1:] for k, m in masks.items()}
                if sp.count:
                    yield replace(sp, t=(offset + count + np.arange(sp.count)) * T), masks, residual
                    count += sp.count
                    last = sp
            offset_s = float(last.s[-1])  # the pieces' lengths summed in order
            if dwell:
                for lo in range(0, dwell, self.chunk):
                    n = min(self.chunk, dwell - lo)
                    yield self._rest(last, last.count - 1, n, offset + count, names) + (REST,)
                    count += n
            if i in turns:
                yield from self._turn(turns[i], last, offset + count, names)
                count += self._turn_count(turns[i])

    def _start(self, first: Setpoints, offset: int, names):
        """The rows before the first piece's (``first``, its first chunk): the
        start dwell's at rest, at the start turn's first orientation and joints
        when there is one, then the start turn's."""
        turn = self._turn_at().get(-1)
        if self.start_dwell:
            rows, masks = self._rest(first, 0, self.start_dwell, offset, names)
            if turn is not None:
                rows = replace(rows, **_held(turn, 0, self.start_dwell))
            yield rows, masks, REST
        if turn is not None:
            yield from self._turn(turn, first, offset + self.start_dwell, names, row=0)

    def _piece_chunk(self, i, plan, item, names, offset_s):
        sp, *data = item
        masks = binding_masks(sp, self.limits, plan.speeds, plan.grid.s)
        masks = {k: masks.get(k, np.zeros(sp.count, dtype=bool)) for k in names}
        residual, frames = REST, self.frames[i] if self.frames else None
        if self.robot is not None:
            sp, residual = self._with_joints(self.paths[i], sp, data, frames)
        if frames is not None:  # (before the shift: the frames take the piece's s)
            from nurbscli.job.orientation_stage import orientation_columns

            sp = sp.with_orientation(*orientation_columns(frames, sp))
        return replace(sp, s=sp.s + offset_s), masks, residual

    def _with_joints(self, path, sp: Setpoints, data, frames):
        from nurbscli.robot.joint_limits import (
            JointSamples,
            joint_names,
            joint_rates_at,
            joint_units,
            setpoint_joints,
        )

        samples = next((d for d in data if isinstance(d, JointSamples)), None)
        if samples is None:
            q, *residual = setpoint_joints(self.robot, path, sp, frames)
        else:
            q, residual = samples.q, (samples.residual, samples.orientation_residual)
        q_s, q_ss = joint_rates_at(path, sp.s)
        dq = q_s * sp.feed[:, None]
        ddq = q_s * sp.accel[:, None] + q_ss * np.square(sp.feed)[:, None]
        robot = self.robot
        names, units = joint_names(robot), joint_units(robot)
        return sp.with_joints(q, dq, ddq, names, units), tuple(float(r) for r in residual)

    def _rest(self, sp: Setpoints, row: int, n: int, count: int, names):
        """n rows at rest at ``sp``'s row ``row``, from row index ``count``."""
        one = take_rows(sp, row, row + 1)
        zero = {k: np.zeros_like(getattr(one, k)) for k in (*RATES, *JOINT_RATES)}
        one = replace(one, **{k: v for k, v in zero.items() if getattr(one, k) is not None})
        rows = concat_rows([one] * n)
        rows = replace(rows, t=(count + np.arange(n)) * self.limits.period)
        return rows, {k: np.zeros(n, dtype=bool) for k in names}

    def _turn(self, turn, at: Setpoints, count: int, names, row: int = -1):
        """The rows of a turn in place at ``at``'s row ``row`` (a stop: the
        last), from row index ``count``, chunk by chunk: that setpoint at rest
        with the turn's orientation and joints (the profile rows of :meth:`_span`)."""
        first, end = self._span(turn)
        row = row % at.count
        for lo in range(0, end - first, self.chunk):
            n = min(self.chunk, end - first - lo)
            rows, masks = self._rest(at, row, n, count + lo, names)
            k = slice(first + lo, first + lo + n)
            cols = {"quat": turn.quat[k], "omega": turn.omega[k]}
            if turn.q is not None:
                cols.update(q=turn.q[k], dq=turn.dq[k], ddq=turn.ddq[k])
            yield replace(rows, **cols), masks, REST

    def chunks(self, offset: int = 0) -> Iterator[Setpoints]:
        """The joined path's setpoints, in order (t = (k + offset) T)."""
        for sp, _, _ in self.parts(offset):
            yield sp


REST = (0.0, 0.0)  # the IK residuals of rows the IK did not solve


def _held(turn, k: int, n: int) -> dict:
    """The per-row fields of ``n`` rows at rest at the turn's profile row ``k``:
    its orientation and joints (the rates are the rest rows' zeros)."""
    out = {"quat": np.repeat(turn.quat[k : k + 1], n, axis=0)}
    if turn.q is not None:
        out["q"] = np.repeat(turn.q[k : k + 1], n, axis=0)
    return out


class SignCarry:
    """:func:`nurbscli.curve.continuous_signs` over consecutive chunks of quaternions."""

    def __init__(self) -> None:
        self.prev: np.ndarray | None = None  # the last row as it came (4,)
        self.parity = 0

    def next(self, quat: np.ndarray) -> np.ndarray:
        """The chunk's quaternions (N, 4) with the signs the whole run's would have."""
        if not len(quat):
            return quat
        dots = np.einsum("ij,ij->i", quat[1:], quat[:-1])
        head = quat[0, 0] < 0 if self.prev is None else np.dot(quat[0], self.prev) < 0
        flips = self.parity + np.cumsum(np.concatenate([[head], dots < 0]))
        self.prev, self.parity = quat[-1].copy(), int(flips[-1] % 2)
        return quat * np.where(flips % 2 == 1, -1.0, 1.0)[:, None]


def plan_run(
    plans,
    pieces,
    paths,
    robot,
    limits,
    start_dwell: float,
    settings,
    frames=(),
    angular=None,
    turns=(),
) -> PathRun:
    """The pieces' plans (and the turns at their stops) as one :class:`PathRun`."""
    return PathRun(
        plans=tuple(plans),
        pieces=tuple(pieces),
        paths=tuple(paths),
        robot=robot,
        limits=limits,
        start_dwell=dwell_periods(start_dwell, limits.period),
        chunk=settings.chunk_rows,
        frames=tuple(frames),
        angular=angular,
        turns=tuple(turns),
    )


class SetpointStream:
    """The output's rows: the approach's (or none) then the path's, t = k T throughout.

    ``chunks()`` yields them in order, as often as asked; ``setpoints`` joins
    them (the whole run in memory: for short runs, the plots and the tests).
    """

    def __init__(
        self,
        run: PathRun | None = None,
        prefix: Setpoints | None = None,
        whole: Setpoints | None = None,
    ) -> None:
        self.run, self.prefix, self.whole = run, prefix, whole

    @property
    def count(self) -> int:
        if self.whole is not None:
            return self.whole.count
        return self.run.count + (0 if self.prefix is None else self.prefix.count)

    def chunks(self) -> Iterator[Setpoints]:
        if self.whole is not None:
            yield self.whole
            return
        if self.prefix is not None:
            yield self.prefix
        yield from self.run.chunks(0 if self.prefix is None else self.prefix.count)

    @property
    def setpoints(self) -> Setpoints:
        return self.whole if self.whole is not None else concat_rows(list(self.chunks()))
