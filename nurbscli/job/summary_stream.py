"""The summary's figures accumulated over chunks of setpoints, exactly as over the whole run.

Maxima and counts add up chunk by chunk; the finite differences see the
last :data:`OVERLAP` rows of the chunk before (a maximum counted twice is
the same maximum); the binding masks are kept as their runs of rows, so the
shares and the longest spans come out as :func:`nurbscli.job.summary.summarize`
finds them on the whole run.
"""

from __future__ import annotations

import numpy as np

from nurbscli.constants import BIND_FRACTION
from nurbscli.plan.rows import concat_rows, take_rows

OVERLAP = 3  # rows of the previous chunk: the third difference of s needs them


class MaskRuns:
    """A binding mask fed in order, kept as its runs (start, end) of row indices."""

    def __init__(self) -> None:
        self.count = 0
        self.rows = 0
        self.open: int | None = None
        self.starts: list[int] = []
        self.ends: list[int] = []

    def add(self, mask: np.ndarray) -> None:
        edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
        starts = list(np.flatnonzero(edges == 1) + self.rows)
        ends = list(np.flatnonzero(edges == -1) - 1 + self.rows)
        if self.open is not None:
            if starts and starts[0] == self.rows:
                starts[0] = self.open  # the run left open goes on
            else:
                self.starts.append(self.open)
                self.ends.append(self.rows - 1)
        self.open = None
        self.rows += len(mask)
        if ends and ends[-1] == self.rows - 1:
            self.open = starts.pop()
            ends.pop()
        self.starts += starts
        self.ends += ends
        self.count += int(np.count_nonzero(mask))

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        if self.open is not None:
            self.starts.append(self.open)
            self.ends.append(self.rows - 1)
            self.open = None
        return np.array(self.starts, dtype=np.int64), np.array(self.ends, dtype=np.int64)

    def share(self) -> float:
        return float(np.float64(self.count) / self.rows) if self.rows else float("nan")


def spans_of(runs: dict[str, MaskRuns], period: float, top: int = 3) -> dict:
    """:func:`nurbscli.job.summary.binding_spans` from the runs (t = k T)."""
    spans = {}
    for name, acc in runs.items():
        starts, ends = acc.finish()
        if not len(starts):
            continue
        order = np.argsort(ends - starts)[::-1][:top]
        spans[name] = [[float(starts[i] * period), float(ends[i] * period)] for i in sorted(order)]
    return spans


class Windows:
    """Consecutive chunks seen with the last OVERLAP rows of the one before."""

    def __init__(self) -> None:
        self.tail = None
        self.rows = 0

    def next(self, sp):
        """(window, rows of it that are new's offset, the window's first row index)."""
        window = sp if self.tail is None else concat_rows([self.tail, sp])
        skip = window.count - sp.count
        first = self.rows - skip
        self.rows += sp.count
        self.tail = take_rows(window, max(window.count - OVERLAP, 0), window.count)
        return window, skip, first


def joint_differences(q: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """|first| / T and |second differences| / T^2 of a window's joints (the
    summary's maxima and its binding masks both read them: computed once)."""
    return np.abs(np.diff(q, axis=0)) / period, np.abs(np.diff(q, 2, axis=0)) / period**2


def joint_mask_rows(fd: tuple, rows: int, robot, first: int, done: int, final: bool):
    """:func:`nurbscli.robot.joint_limits.joint_masks` on a window of ``rows``
    rows from ``first``, from its :func:`joint_differences` ``fd``: (speed mask of its
    rows from ``done``, acceleration mask of the rows from ``done`` that have
    a row after them in the window, all of them when ``final``)."""
    near = 1.0 - BIND_FRACTION
    fd_dq, fd_ddq = fd
    v = np.concatenate([[False], (fd_dq >= near * robot.vmax[None, :]).any(axis=1)])
    a = np.concatenate([[False], (fd_ddq >= near * robot.amax[None, :]).any(axis=1), [False]])
    a = a[:rows]
    end = rows if final else rows - 1
    return v, a[done - first : end]


class Figures:
    """Everything :func:`nurbscli.job.summary.summarize` reads off the rows, accumulated."""

    def __init__(self, limits, names, curve, robot=None, angular=None, oriented=False) -> None:
        from nurbscli.job.orientation_stream import OrientationFigures, angular_names

        self.limits, self.curve, self.robot = limits, curve, robot
        self.win = Windows()
        self.ori_names = angular_names(angular) if oriented else []
        self.runs = {k: MaskRuns() for k in dict.fromkeys([*names, *self.ori_names])}
        self.ori = None
        if oriented:
            ori_runs = {k: self.runs[k] for k in self.ori_names}
            self.ori = OrientationFigures(angular, limits.period, ori_runs)
        self.joint_runs = {k: MaskRuns() for k in ("joint_vmax", "joint_amax")}
        self.top: dict[str, float] = {}
        self.over = 0
        self.last = None
        self.residual = 0.0
        self.joints: dict[str, np.ndarray] = {}
        self.a_done = 0
        self.unsorted = False  # u decreases somewhere: the arcs are not split at knots

    def _max(self, key: str, value) -> None:
        value = np.asarray(value)
        if value.size:
            self.top[key] = max(self.top.get(key, -np.inf), value.max())

    def add(self, sp, masks: dict, residual: float) -> None:
        window, skip, first = self.win.next(sp)
        new = take_rows(window, skip, window.count)
        self._max("chord", new.chord_error)
        self.over += int(np.count_nonzero(new.chord_error > self.limits.tol))
        self._max("feed", new.feed)
        self._max("amag", np.hypot(new.accel, new.accel_normal))
        self._max("jerk", np.abs(new.jerk))
        x = window.xyz
        self._max("fd_speed", np.linalg.norm(np.diff(x, axis=0), axis=1))
        self._max("fd_accel", np.linalg.norm(np.diff(x, 2, axis=0), axis=1))
        self._max("fd_jerk", np.abs(np.diff(window.s, 3)))
        self._fluctuation(window)
        for k, m in masks.items():
            if k not in self.ori_names:  # (the angular limits' from the quaternions)
                self.runs[k].add(m)
        self.residual = max(self.residual, residual[0])
        if window.q is not None:
            self._joints(window, skip, first)
        if self.ori is not None:
            self.ori.add(window, skip, first, residual[1])
        self.last = sp

    def _fluctuation(self, window) -> None:

        if window.count < 2:
            return
        self.unsorted = self.unsorted or bool(np.any(np.diff(window.u) < 0))
        self._max("fluct", fluctuation(self.curve, window, self.limits, split=True))

    def _joints(self, window, skip: int, first: int) -> None:
        q, new = window.q, slice(skip, None)
        fd = joint_differences(q, self.limits.period)
        for key, value in (
            ("q_min", -q[new]),
            ("q_max", q[new]),
            ("dq", np.abs(window.dq[new])),
            ("ddq", np.abs(window.ddq[new])),
            ("fd_dq", fd[0]),
            ("fd_ddq", fd[1]),
        ):
            if len(value):
                top = value.max(axis=0)
                self.joints[key] = np.maximum(self.joints.get(key, top), top)
        self._joint_masks(fd, len(q), skip, first, final=False)

    def _joint_masks(self, fd, rows, skip, first, final) -> None:
        v, a = joint_mask_rows(fd, rows, self.robot, first, self.a_done, final)
        self.joint_runs["joint_vmax"].add(v[skip:])
        self.joint_runs["joint_amax"].add(a)
        self.a_done += len(a)

    def finish(self) -> None:
        window = self.win.tail
        first = self.win.rows - (0 if window is None else window.count)
        if self.last is not None and self.last.q is not None:
            fd = joint_differences(window.q, self.limits.period)
            self._joint_masks(fd, window.count, window.count, first, final=True)
        if self.ori is not None:
            self.ori.finish(window, first)


def fluctuation(curve, window, limits, split: bool) -> float:
    """:func:`nurbscli.job.summary.feed_fluctuation` on a window of rows."""
    from nurbscli.curve.chord import segment_arc_lengths

    arc = segment_arc_lengths(curve, window.u, split=split, window=True)
    ds = np.diff(window.s)
    ref = limits.vmax * limits.period
    return np.max(np.abs(arc - ds) / np.maximum(ds, ref)) if len(ds) else 0.0


def _unsplit_fluctuation(run, curve, limits) -> float:
    """The fluctuation again, where u decreased somewhere (its arcs not split at knots)."""
    win, top = Windows(), 0.0
    for sp in run.chunks():
        window, _, _ = win.next(sp)
        if window.count > 1:
            top = max(top, fluctuation(curve, window, limits, split=False))
    return top


def stream_summary(run, curve, limits, *, lower_bound, label="lookahead"):
    """The :class:`~nurbscli.job.summary.Summary` of a :class:`~nurbscli.job.path_stream.PathRun`
    (its joint part with a robot), read chunk by chunk: ``summarize``'s figures exactly."""
    from nurbscli.job.summary import Summary

    oriented = bool(run.frames)
    fig = Figures(limits, run.mask_names(), curve, run.robot, run.angular, oriented)
    for sp, masks, residual in run.parts():
        fig.add(sp, masks, residual)
    fig.finish()
    if fig.unsorted:
        fig.top["fluct"] = _unsplit_fluctuation(run, curve, limits)
    T, top, last = limits.period, fig.top, fig.last
    fd_speed = float(top["fd_speed"] / T)
    fd_accel = float(top.get("fd_accel", 0.0) / T**2)
    fd_jerk = float(top.get("fd_jerk", 0.0) / T**3)
    shares = {k: r.share() for k, r in fig.runs.items()}
    spans = spans_of(fig.runs, T)
    joints = None
    if run.robot is not None:
        joints = _joint_summary(fig, run, last)
        shares.update({k: r.share() for k, r in fig.joint_runs.items()})
        spans.update(spans_of(fig.joint_runs, T))
    duration = float(last.t[-1])
    return Summary(
        scheduler=label,
        duration=duration,
        setpoints=int(fig.win.rows),
        path_length=float(last.s[-1]),
        period=T,
        tol=limits.tol,
        vmax=limits.vmax,
        amax=limits.amax,
        jmax=limits.jmax,
        max_chord_error=float(top["chord"]),
        chord_error_over_tol=fig.over,
        max_feed=max(float(top["feed"]), fd_speed),
        max_accel=max(float(top["amag"]), fd_accel),
        max_jerk=max(float(top["jerk"]), fd_jerk),
        binding_share=shares,
        time_optimal_bound=lower_bound,
        ratio_to_optimum=(duration / lower_bound) if lower_bound else None,
        feed_fluctuation=float(top.get("fluct", 0.0)),
        fd_speed_max=fd_speed,
        fd_accel_max=fd_accel,
        fd_jerk_max=fd_jerk,
        binding_spans=spans,
        scheduled_max_feed=float(top["feed"]),
        scheduled_max_accel=float(top["amag"]),
        scheduled_max_jerk=float(top["jerk"]),
        interior_stops=len(run.stops),
        dwell_total=run.dwell_rows * T,
        joints=joints,
        **({} if fig.ori is None else fig.ori.keys(run.paths, run.robot)),
    ), fig


def _joint_summary(fig: Figures, run, last):
    from nurbscli.job.summary import JointExtreme, JointSummary

    j = fig.joints
    extremes = {
        name: JointExtreme(
            min=float(-j["q_min"][k]),
            max=float(j["q_max"][k]),
            max_abs_speed=float(max(j["fd_dq"][k], j["dq"][k])),
            max_abs_accel=float(max(j["fd_ddq"][k] if "fd_ddq" in j else 0.0, j["ddq"][k])),
            unit=last.joint_units[k],
        )
        for k, name in enumerate(last.joint_names)
    }
    paths = run.paths
    return JointSummary(
        robot=run.robot.name,
        ik_max_residual=float(max(fig.residual, *(p.residual for p in paths))),
        ik_iterations=int(max(p.iterations for p in paths)),
        ik_optimality=float(max(getattr(p, "optimality", 0.0) for p in paths)),
        start_distance=run.start_distance,
        joint_extremes=extremes,
        joint_binding_share={k: r.share() for k, r in fig.joint_runs.items()},
    )
