"""One round of the look-ahead's verification, chunk by chunk of setpoints.

A piece's samples are produced ``chunk_rows`` rows at a time
(:func:`nurbscli.plan.sampler.sample_rows`), each chunk checked with the
last rows of the one before it (the checks look at up to two rows back and
one ahead, a third difference three back and none ahead), and only the violations are collected. While none has been
found the chunks are kept (:class:`nurbscli.plan.rows.SetpointRows`: in
memory for a short piece, in a temporary file beyond), so an
accepted round is not sampled again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.nurbs import row_norms
from nurbscli.plan.constraints import Violations
from nurbscli.plan.limits import Limits
from nurbscli.plan.rows import SetpointRows, chunk_bounds, concat_rows, take_rows
from nurbscli.plan.sampler import period_lock, sample_rows
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings

OVERLAP = (
    3  # rows of the previous chunk a check sees (third differences; second ones and one ahead)
)


@dataclass(frozen=True, kw_only=True, eq=False)
class RoundResult:
    """A round's samples (complete only when nothing is over) and its violations.

    Attributes
    ----------
    rows : the setpoints and each source's check data, chunk by chunk
    over, ratio : (K,) the offending setpoints and the speed factor each needs
    segments : (K, 4) of each difference k - span..k: the largest feed of the rows
        before k, the feed at k, s at k - span and at k (:func:`difference_segments`)
    first : (chord error [m], t [s]) of the first offending setpoint
    """

    rows: SetpointRows
    over: np.ndarray
    ratio: np.ndarray
    segments: np.ndarray
    first: tuple[float, float] | None


def check_round(curve, grid, profile, limits: Limits, stops, sources, rounds, settings):
    """Sample the profile chunk by chunk, run every check, collect the violations.

    Returns a :class:`RoundResult`; its rows are the whole run when ``over`` is empty.
    """
    n, _ = period_lock(profile.duration, limits.period)
    bounds = chunk_bounds(n + 1, settings.chunk_rows)
    # a run that will not fit goes to the file from its first chunk
    rows = SetpointRows(keep_rows=settings.memory_rows if n + 1 <= settings.memory_rows else 0)
    found: list[list] = []  # per category: (over, ratio, segments) pieces
    tail, floor, keeping = None, 0.0, True
    for lo, hi in bounds:
        sp, acc = sample_rows(curve, grid, profile, limits, stops, (lo, hi), floor)
        floor = float(acc[-1])
        window = sp if tail is None else concat_rows([tail, sp])
        base = lo - (window.count - sp.count)
        checks = tuple(source.check(window) for source in sources)
        parts = window_violations(window, limits, checks, rounds, settings)
        for j, (over, ratio, span) in enumerate(parts):
            # a third difference looks only back, the other checks one row ahead
            ahead = 0 if span >= 3 else 1
            k = over + base
            inside = (k >= (0 if lo == 0 else lo - ahead)) & (
                k < (n + 1 if hi == n + 1 else hi - ahead)
            )
            over, ratio = over[inside], ratio[inside]
            seg = difference_segments(window, over, span)
            if len(found) <= j:
                found.append([])
            found[j].append((over + base, ratio, seg, window.chord_error[over], window.t[over]))
        keeping = keeping and not any(len(p[-1][0]) for p in found)
        if keeping:
            data = tuple(_rows_of(c.data, window.count - sp.count) for c in checks)
            rows.append((sp, *data))
        tail = take_rows(window, max(window.count - OVERLAP, 0), window.count)
    return _result(rows, found)


def _rows_of(data, skip: int):
    """A check's per-row data for the chunk's own rows (the window's first ``skip`` dropped)."""
    if data is None:
        return None
    from nurbscli.plan.rows import row_count

    return take_rows(data, skip, row_count(data))


def _result(rows: SetpointRows, found: list[list]) -> RoundResult:
    cat = [[np.concatenate([p[i] for p in parts]) for i in range(5)] for parts in found]
    over = np.concatenate([c[0] for c in cat]).astype(np.int64)
    first = None
    if over.size:
        c = next(c for c in cat if c[0].size)
        first = (float(c[3][0]), float(c[4][0]))
    return RoundResult(
        rows=rows,
        over=over,
        ratio=np.concatenate([c[1] for c in cat]),
        segments=np.concatenate([c[2] for c in cat]).reshape(-1, 4),
        first=first,
    )


def window_violations(sp: Setpoints, limits, checks, rounds, settings) -> list:
    """(over, ratio, span) of each kind of violation on the rows of ``sp``, with
    the round's margin, in the look-ahead's order: the chord error, each
    check's; with jmax each check's ``jerk`` part (none where a window is too
    short for it), |a|, the tangential jerk and the speed. A plan with a jerk
    limit honours jerk, so those are checked too."""
    err = sp.chord_error
    over = np.flatnonzero(err > limits.tol)
    # the margin grows with the rounds (to at most a halving per round):
    # re-planning moves the samples, and tiny new excesses elsewhere must not
    # exhaust the rounds. Termination: the caps only ever decrease (each round
    # caps an offending segment's nodes at a factor < 1 of the feed it had),
    # and as the feed on a stretch tends to 0 every check there is met (the
    # chord error falls with the square of the step, the centripetal and the
    # joints' speed terms with the feed; the tangential terms are the plan's
    # own, within its bounds), so a path the limits allow at some feed is met
    # within the rounds; only a path no feed can follow exhausts them.
    margin = min(settings.chord_tol_margin * 2.0 ** (rounds - 1), 0.5)
    out = [(over, np.sqrt(limits.tol * (1.0 - margin) / err[over]), 1)]
    found = list(checks)
    if limits.jmax is not None:
        found += [Violations.none() if c.jerk is None else c.jerk for c in checks]
        found += [cartesian_violations(sp, limits, settings), jerk_violations(sp, limits, settings)]
        found.append(speed_violations(sp, limits, settings))
    for check in found:
        index = np.asarray(check.index, dtype=np.int64)
        out.append((index, check.factor * (1.0 - margin), check.span))
    return out


def difference_segments(sp: Setpoints, over: np.ndarray, span: np.ndarray | int) -> np.ndarray:
    """(K, 4) of the differences over k - span..k at ``over``: the largest feed
    of the rows k - span..k - 1, the feed at k, s at k - span and at k (the
    look-ahead caps the nodes between at a share of the larger feed)."""
    span = np.broadcast_to(np.asarray(span, dtype=np.int64), np.shape(over))
    over = np.maximum(over, span)
    back = np.maximum(over - span, 0)
    before = np.max([sp.feed[np.maximum(over - d, back)] for d in range(1, 4)], axis=0)
    return np.column_stack([before, sp.feed[over], sp.s[back], sp.s[over]]).reshape(-1, 4)


def cartesian_violations(
    sp: Setpoints, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Violations:
    """Setpoints where the servo's |second difference of x|/T^2 exceeds amax.

    The factor sqrt(amax/|a|) is what a centripetal excess needs (it scales
    with the square of the speed).
    """
    if limits.amax is None:
        return Violations.none()
    T = limits.period
    acc = row_norms(np.diff(sp.xyz, 2, axis=0)) / T**2
    ratio = limits.amax / np.maximum(acc, 1e-300)
    bad = np.flatnonzero(ratio * (1.0 + settings.cartesian_check_margin) < 1.0)
    return Violations(index=bad + 1, factor=np.sqrt(ratio[bad]))


def speed_violations(
    sp: Setpoints, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Violations:
    """Segments whose |first difference of x|/T exceeds vmax (factor vmax/speed)."""
    v = row_norms(np.diff(sp.xyz, axis=0)) / limits.period
    ratio = limits.vmax / np.maximum(v, 1e-300)
    bad = np.flatnonzero(ratio * (1.0 + settings.cartesian_check_margin) < 1.0)
    return Violations(index=bad + 1, factor=ratio[bad])


def jerk_violations(
    sp: Setpoints, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER
) -> Violations:
    """Setpoints whose |third difference of s|/T^3 exceeds jmax.

    The factor (jmax/jerk)^(1/3): the tangential jerk scales with the cube
    of the speed. Index k names the last setpoint of the difference (span 3).
    """
    if limits.jmax is None or len(sp.s) < 4:
        return Violations.none()
    jerk = np.abs(np.diff(sp.s, 3)) / limits.period**3
    ratio = limits.jmax / np.maximum(jerk, 1e-300)
    bad = np.flatnonzero(ratio * (1.0 + settings.cartesian_check_margin) < 1.0)
    return Violations(index=bad + 3, factor=np.cbrt(ratio[bad]), span=3)
