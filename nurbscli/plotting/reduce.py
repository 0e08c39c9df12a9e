"""A long run's plot rows, gathered chunk by chunk: the rows its figures draw, not the run.

Every time series is drawn through :func:`~nurbscli.plotting.style.decimate_minmax`
(the rows holding the minimum and the maximum of each pixel column) and the
path through :data:`~nurbscli.plotting.style.PATH_MAX_POINTS` evenly spaced
rows. A run longer than :data:`WHOLE_ROWS` (an object with ``chunks()`` and
``count``, e.g. :class:`nurbscli.job.path_stream.SetpointStream`) is not
joined for its plots: three passes over its chunks find the axes' ranges,
then each pixel column's rows holding each column's minimum and maximum
(and roll, pitch, yaw's), then gather those rows. ``decimate_minmax`` of the
gathered rows draws what it draws of the whole run: the same bins, the same
extremes at the same rows. Only the joints' limit lines, drawn when a limit is
near the mean of the motion, see the mean of the gathered rows.
"""

from __future__ import annotations

import numpy as np

from nurbscli.plotting.metadata import approach_rows
from nurbscli.plotting.style import PATH_MAX_POINTS

# Runs of up to this many rows are plotted joined (2^20 rows: some 250 MB of a
# UR5 run's 34 columns), bit for bit as before; longer ones from their plot rows.
WHOLE_ROWS = 2**20
RPY_KEYS = ("roll", "pitch", "yaw")  # [deg] precomputed, unwrapped over the whole run


def plot_rows(stream, meta: dict, n_columns: int) -> tuple[dict, dict] | None:
    """The columns of the rows the figures of ``stream`` draw, and their metadata.

    Parameters
    ----------
    stream : the run chunk by chunk (``chunks()`` of Setpoints, ``count``)
    meta : dict, the run's metadata (``approach_rows`` read)
    n_columns : int, the pixel columns of the figures (their bins)

    Returns
    -------
    ({name: (M,) array}, metadata) with M << count rows in order (with
    roll, pitch, yaw [deg] when the run has an orientation), the metadata's
    ``approach_rows`` the approach's end among them and ``setpoint_rows``
    the run's own counts; None when the time or the arc length decreases
    somewhere (not binned by value: the caller joins the run).
    """
    count = stream.count
    ranges = _ranges(stream)
    if ranges is None:
        return None
    approach = approach_rows(meta, count)
    keep = _ExtremeRows(ranges, n_columns)
    for offset, chunk, rpy in _chunks_with_rpy(stream):
        keep.add(offset, chunk, rpy)
    path = approach + np.linspace(0, count - approach - 1, PATH_MAX_POINTS).round().astype(int)
    rows = np.unique(np.concatenate([keep.rows(), path, [0, approach, count - 1]]))
    cols = _gather(stream, rows)
    out = dict(meta)
    out["setpoint_rows"] = {"total": count, "approach": approach}
    out["approach_rows"] = (
        int(np.searchsorted(rows, approach)) if approach else meta.get("approach_rows")
    )
    return cols, out


def _ranges(stream) -> dict | None:
    """{x name: (first, last)} of t and s [mm] (as the figures scale them), or
    None when one of them decreases."""
    first = last = None
    for chunk in stream.chunks():
        xs = {"t": chunk.t, "s": chunk.s * 1e3}
        if any(np.any(np.diff(x) < 0) for x in xs.values()):
            return None
        if last is not None and any(xs[k][0] < last[k] for k in xs):
            return None
        first = first or {k: x[0] for k, x in xs.items()}
        last = {k: x[-1] for k, x in xs.items()}
    return {k: (first[k], last[k]) for k in first}


def _chunks_with_rpy(stream):
    """(first row index, chunk, roll-pitch-yaw [deg] (n, 3) or None) of each
    chunk, the angles unwrapped over the whole run as rpy_degrees unwraps them."""
    from nurbscli.plotting.orientation_figure import rpy_radians

    offset, prev = 0, None
    for chunk in stream.chunks():
        rpy = None
        if chunk.quat is not None:
            raw = rpy_radians(chunk.quat)
            if prev is None:
                rpy = np.unwrap(raw, axis=0)
            else:
                rpy = np.unwrap(np.vstack([prev, raw]), axis=0)[1:]
            prev = rpy[-1]
        yield offset, chunk, rpy
        offset += chunk.count


class _ExtremeRows:
    """Each series' rows holding its minimum and maximum in each pixel column
    (the first such row), over chunks: every column against t, and the chord
    error against s, in the bins of decimate_minmax."""

    def __init__(self, ranges: dict, n_columns: int) -> None:
        self.edges = {
            k: lo + (hi - lo) * (np.arange(n_columns) / n_columns) for k, (lo, hi) in ranges.items()
        }
        self.lo: dict = {}  # (axis, series) -> (values, rows) (n_columns,) each
        self.hi: dict = {}

    def add(self, offset: int, chunk, rpy) -> None:
        columns = chunk.columns()
        series = {("t", k): v for k, v in columns.items()}
        series[("s", "chord_error")] = columns["chord_error"]
        if rpy is not None:
            series.update({("t", k): np.degrees(rpy[:, i]) for i, k in enumerate(RPY_KEYS)})
        bins = {
            "t": np.searchsorted(self.edges["t"], chunk.t, side="right") - 1,
            "s": np.searchsorted(self.edges["s"], chunk.s * 1e3, side="right") - 1,
        }
        for key, y in series.items():
            b = np.clip(bins[key[0]], 0, len(self.edges[key[0]]) - 1)
            self._merge(self.lo, key, b, y, offset, np.less, np.fmin)
            self._merge(self.hi, key, b, y, offset, np.greater, np.fmax)

    def _merge(self, best: dict, key, bins, y, offset: int, better, reduce) -> None:
        """The chunk's extreme (and its first row) per bin merged into ``best``:
        an earlier row keeps a tie."""
        starts = np.flatnonzero(np.r_[True, np.diff(bins) != 0])
        value = reduce.reduceat(y, starts)
        seg = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(y)]))
        where = np.where(y == value[seg], np.arange(len(y)), len(y))
        first = np.minimum.reduceat(where, starts) + offset
        if key not in best:
            n = len(self.edges[key[0]])
            best[key] = (np.full(n, np.nan), np.full(n, -1))
        values, rows = best[key]
        ub = bins[starts]
        wins = np.isnan(values[ub]) | better(value, values[ub])
        values[ub[wins]], rows[ub[wins]] = value[wins], first[wins]

    def rows(self) -> np.ndarray:
        """Every kept row index, sorted."""
        found = [rows[rows >= 0] for best in (self.lo, self.hi) for _, rows in best.values()]
        return np.unique(np.concatenate(found)) if found else np.zeros(0, dtype=int)


def _gather(stream, rows: np.ndarray) -> dict:
    """The columns (and roll, pitch, yaw [deg]) at the sorted row indices ``rows``."""
    parts: list[dict] = []
    for offset, chunk, rpy in _chunks_with_rpy(stream):
        lo, hi = np.searchsorted(rows, [offset, offset + chunk.count])
        if hi == lo:
            continue
        idx = rows[lo:hi] - offset
        part = {k: v[idx] for k, v in chunk.columns().items()}
        if rpy is not None:
            part.update({k: np.degrees(rpy[idx, i]) for i, k in enumerate(RPY_KEYS)})
        parts.append(part)
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
