"""Plots of a setpoint run: the path, the chord error, the feedrate, the joints.

This is the only module of the project that imports matplotlib, and it does
so inside functions: importing it costs nothing and the CLI starts fast.
Figures are ``matplotlib.figure.Figure`` objects rendered by the Agg (PNG) or
SVG canvas directly; pyplot is never imported, so no GUI backend is ever
loaded and no display is needed, whatever ``MPLBACKEND`` says.

Every figure is rendered to bytes in memory first and only then written,
atomically, into the output folder: a failure leaves no half-written file.

Long runs are drawn through :func:`decimate_minmax`, which keeps the minimum
and the maximum of every pixel column, so no peak (a jerk spike, a chord-error
excursion) is lost however many setpoints there are.
"""

from __future__ import annotations

import io
import math
import numbers
import re
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from nurbscli.errors import InputError
from nurbscli.io.atomic import write_bytes

FORMATS = ("png", "svg")
# Below 50 dpi the labels are illegible; above 600 a figure's raster buffer
# (6600 x 3900 px x 4 B = 100 MB) is as much memory as is reasonable.
DPI_MIN, DPI_MAX = 50, 600
# Inches: 1100 x 650 px at the default 100 dpi.
FIGSIZE = (11.0, 6.5)
# A series longer than this many points per pixel column is decimated.
DECIMATE_FACTOR = 4
# Points of the 3-D path drawn at most: the path is smooth to well under a
# micrometre, far below what a pixel (about 0.3 mm on a 300 mm path) shows.
PATH_MAX_POINTS = 20_000

COLORS = {
    "main": "#1f77b4",  # the run being plotted
    "second": "#2ca02c",  # a second quantity on the same axes
    "compare": "#ff7f0e",  # the constant-feed comparison run
    "limit": "#d62728",  # tolerances and limits
    "points": "#d62728",  # waypoints
    "polygon": "#7f7f7f",  # control polygon
    "start": "#2ca02c",
    "end": "#000000",
}
# Joint j always has the same colour, in joints.png and joint_velocity.png.
JOINT_COLORS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
)

# One style for every plot (matplotlib rcParams, applied with rc_context).
STYLE = {
    "font.size": 11.0,
    "axes.titlesize": 11.0,
    "axes.labelsize": 11.0,
    "figure.titlesize": 13.0,
    "figure.titleweight": "bold",
    "legend.fontsize": 9.0,
    "legend.framealpha": 0.9,
    "xtick.labelsize": 10.0,
    "ytick.labelsize": 10.0,
    "axes.grid": True,
    "grid.color": "#b0b0b0",
    "grid.alpha": 0.5,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.formatter.useoffset": False,
    "axes.formatter.limits": (-4, 5),
    "lines.linewidth": 1.3,
    "figure.facecolor": "white",
    "axes.facecolor": "white",
    "savefig.facecolor": "white",
    "svg.fonttype": "path",
    "svg.hashsalt": "nurbscli",  # reproducible SVG element ids
}

# SI joint unit -> (factor to the plotted unit, plotted unit).
_JOINT_SCALE = {"rad": (180.0 / math.pi, "deg"), "m": (1e3, "mm")}
_Q_COLUMN = re.compile(r"^q(\d+)$")


# --------------------------------------------------------------------------
# Public API


def default_plot_dir(input_path: str) -> Path:
    """``plots/`` beside the input file, or ``./plots`` for ``-`` (stdin)."""
    if str(input_path) == "-":
        return Path("plots")
    return Path(input_path).parent / "plots"


def decimate_minmax(x, y, n_columns: int) -> tuple[np.ndarray, np.ndarray]:
    """Reduce a series to the minimum and maximum of each pixel column.

    When ``len(x) > 4 * n_columns`` the samples are split into ``n_columns``
    bins -- equal widths in ``x`` when ``x`` is non-decreasing (time, arc
    length), equal counts otherwise -- and each bin keeps the sample holding
    its minimum and the one holding its maximum, in their original order,
    plus the first and last samples of the series. Drawn as a line, the result
    reaches the same highest and lowest pixel in every column as the full
    series: every spike survives. Shorter series are returned unchanged (as
    float copies). Vectorized: no Python loop over the samples.

    Returns (x', y'), a subsequence of the input, at most 2*n_columns + 2 long.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(f"decimate_minmax: x {x.shape} and y {y.shape} must be equal 1-D shapes")
    n_columns = int(n_columns)
    if n_columns < 1:
        raise ValueError(f"decimate_minmax: n_columns = {n_columns}, expected >= 1")
    n = len(x)
    if n <= DECIMATE_FACTOR * n_columns:
        return x.copy(), y.copy()
    span = x[-1] - x[0]
    if np.isfinite(span) and span > 0 and np.all(np.diff(x) >= 0):
        left_edges = x[0] + span * (np.arange(n_columns) / n_columns)
        starts = np.searchsorted(x, left_edges, side="left")
    else:
        starts = (np.arange(n_columns) * n) // n_columns
    starts = np.unique(starts)  # empty bins repeat their neighbour's start
    counts = np.diff(np.append(starts, n))
    bins = np.repeat(np.arange(len(starts)), counts)
    # fmin/fmax skip NaN, so a bin with a NaN still keeps its finite extremes.
    lo = np.fmin.reduceat(y, starts)
    hi = np.fmax.reduceat(y, starts)
    keep = np.concatenate(
        [[0, n - 1], _first_in_bin(y == lo[bins], bins), _first_in_bin(y == hi[bins], bins)]
    )
    keep = np.unique(keep)  # sorted: the original order
    return x[keep], y[keep]


def render_plots(
    columns: Mapping,
    meta: Mapping | None,
    out_dir,
    *,
    fmt: str = "png",
    dpi: int = 100,
    comparison: Mapping | None = None,
    job: str | None = None,
) -> list[Path]:
    """Render the plots of one setpoint run into ``out_dir`` (created).

    ``columns`` is the column dict of :func:`nurbscli.io.setpoints.read_setpoints`
    (SI), ``meta`` its metadata (limits, waypoints, control points; any key
    may be missing or null), ``comparison`` optionally the columns of a
    constant-feed run of the same curve, drawn against the adaptive run in
    the chord-error plot. ``job`` names the run in the titles (default
    ``meta["name"]``).

    Writes path, chord_error, feedrate, and with joint columns joints and
    joint_velocity, each ``<name>.<fmt>``; returns the paths written, in that
    order. Raises InputError for a bad format, dpi, output folder or column.
    """
    fmt = _check_fmt(fmt)
    dpi = _check_dpi(dpi)
    cols = _check_columns(columns, "setpoints")
    comp = None
    if comparison is not None:
        comp = _check_columns(comparison, "comparison run", need=("s", "chord_error"))
    meta = dict(meta or {})
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("is not a folder", expected="a folder for the plots", file=str(out))
    title = _job_name(job, meta)
    n_columns = _pixel_columns(fmt, dpi)

    rendered: list[tuple[Path, bytes]] = []
    with _style():
        for name, build in _figure_builders(cols, meta, comp, title, n_columns):
            fig = build()
            rendered.append((out / f"{name}.{fmt}", _to_bytes(fig, fmt, dpi)))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"cannot create folder: {exc.strerror}", expected="a writable folder", file=str(out)
        ) from None
    for path, data in rendered:
        write_bytes(path, data)
    return [path for path, _ in rendered]


def build_figures(
    columns: Mapping,
    meta: Mapping | None = None,
    *,
    comparison: Mapping | None = None,
    job: str | None = None,
    dpi: int = 100,
) -> dict:
    """The figures :func:`render_plots` would write, unrendered: {name: Figure}.

    For inspection and tests; the figures are built under the plot style.
    """
    dpi = _check_dpi(dpi)
    cols = _check_columns(columns, "setpoints")
    comp = (
        None
        if comparison is None
        else _check_columns(comparison, "comparison run", need=("s", "chord_error"))
    )
    meta = dict(meta or {})
    with _style():
        return {
            name: build()
            for name, build in _figure_builders(
                cols, meta, comp, _job_name(job, meta), _pixel_columns("png", dpi)
            )
        }


# --------------------------------------------------------------------------
# Validation and helpers


def _first_in_bin(mask: np.ndarray, bins: np.ndarray) -> np.ndarray:
    """Index of the first True of ``mask`` in each bin that has one."""
    idx = np.flatnonzero(mask)
    _, first = np.unique(bins[idx], return_index=True)
    return idx[first]


def _check_fmt(fmt) -> str:
    if not isinstance(fmt, str) or fmt.strip().lstrip(".").lower() not in FORMATS:
        raise InputError(f"plot format {fmt!r}", expected=" or ".join(FORMATS))
    return fmt.strip().lstrip(".").lower()


def _check_dpi(dpi) -> float:
    if isinstance(dpi, bool) or not isinstance(dpi, numbers.Real) or not math.isfinite(dpi):
        raise InputError(f"dpi {dpi!r}", expected=f"a number from {DPI_MIN} to {DPI_MAX}")
    if not DPI_MIN <= dpi <= DPI_MAX:
        raise InputError(f"dpi {dpi!r}", expected=f"a number from {DPI_MIN} to {DPI_MAX}")
    return float(dpi)


def _check_columns(columns, what: str, need=("t", "x", "y", "z")) -> dict[str, np.ndarray]:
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


def _job_name(job, meta: dict) -> str:
    for name in (job, meta.get("name")):
        if isinstance(name, str) and name.strip():
            return name.strip()
    return "nurbs job"


def _pixel_columns(fmt: str, dpi: float) -> int:
    """Bins for decimate_minmax: the figure width in pixels (SVG: at 200 dpi)."""
    return int(FIGSIZE[0] * (max(dpi, 200) if fmt == "svg" else dpi))


def _limit(meta: dict, key: str) -> float | None:
    """A positive finite number from the metadata, else None."""
    value = meta.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) and value > 0 else None


def _points(meta: dict, key: str) -> np.ndarray | None:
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


def _meta_list(meta: dict, key: str, n: int) -> list | None:
    value = meta.get(key)
    return value if isinstance(value, list) and len(value) == n else None


def _g(value: float) -> str:
    """A number for a label: 3 significant digits, no exponent for 1e-3..1e5."""
    if value == 0:
        return "0"
    if 1e-3 <= abs(value) < 1e5:
        digits = max(0, 2 - int(math.floor(math.log10(abs(value)))))
        text = f"{value:.{digits}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text
    return f"{value:.3g}"


@contextmanager
def _style() -> Iterator[None]:
    import matplotlib

    with matplotlib.rc_context(STYLE):
        yield


def _new_figure(dpi: float = 100):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)  # Agg, never a GUI canvas
    return fig


def _to_bytes(fig, fmt: str, dpi: float) -> bytes:
    buf = io.BytesIO()
    if fmt == "svg":
        fig.savefig(buf, format="svg", dpi=dpi, metadata={"Date": None})
    else:
        fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _line(ax, x, y, n_columns: int, **kwargs):
    """A time/arc-length series, decimated so no peak is lost."""
    xd, yd = decimate_minmax(x, y, n_columns)
    (line,) = ax.plot(xd, yd, **kwargs)
    return line


def _hlimits(ax, value: float | None, label: str, *, symmetric: bool, color=None, ls="--") -> None:
    """Horizontal limit line(s) at value (and -value), when known.

    ``label`` is a template: ``{v}`` becomes the value in 3 digits.
    """
    if value is None:
        return
    color = color or COLORS["limit"]
    ax.axhline(value, color=color, ls=ls, lw=1.5, label=label.replace("{v}", _g(value)))
    if symmetric:
        ax.axhline(-value, color=color, ls=ls, lw=1.5)


def _legend(ax, loc="upper left") -> None:
    ax.legend(loc=loc, bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


# --------------------------------------------------------------------------
# The figures


def _figure_builders(
    cols: dict, meta: dict, comp: dict | None, job: str, n_columns: int
) -> list[tuple[str, Callable]]:
    builders: list[tuple[str, Callable]] = [("path", lambda: _fig_path(cols, meta, job))]
    if "chord_error" in cols:
        builders.append(("chord_error", lambda: _fig_chord_error(cols, meta, comp, job, n_columns)))
    if any(k in cols for k in ("feed", "accel", "jerk")):
        builders.append(("feedrate", lambda: _fig_feedrate(cols, meta, job, n_columns)))
    joints = _joints(cols, meta)
    if joints:
        builders.append(("joints", lambda: _fig_joints(cols, joints, job, n_columns)))
        if all(f"dq{j.index}" in cols for j in joints):
            builders.append(
                ("joint_velocity", lambda: _fig_joint_velocity(cols, meta, joints, job, n_columns))
            )
    return builders


def _fig_path(cols: dict, meta: dict, job: str):
    fig = _new_figure()
    ax = fig.add_subplot(projection="3d")
    ax.computed_zorder = False  # markers stay on top of the line they sit on
    xyz = np.column_stack([cols["x"], cols["y"], cols["z"]]) * 1e3
    n = len(xyz)
    drawn = xyz
    if n > PATH_MAX_POINTS:
        idx = np.unique(
            np.append(np.linspace(0, n - 1, PATH_MAX_POINTS).round().astype(int), n - 1)
        )
        drawn = xyz[idx]
    ax.plot(
        *drawn.T, color=COLORS["main"], lw=1.8, zorder=2, label=f"interpolated path ({n} setpoints)"
    )
    extent = [xyz]
    ctrl = _points(meta, "control_points")
    if ctrl is not None:
        ctrl = ctrl * 1e3
        ax.plot(
            *ctrl.T,
            color=COLORS["polygon"],
            ls="--",
            lw=0.9,
            marker="s",
            ms=4,
            zorder=1,
            label=f"control polygon ({len(ctrl)} points)",
        )
        extent.append(ctrl)
    wp = _points(meta, "waypoints")
    if wp is not None:
        wp = wp * 1e3
        ax.scatter(
            *wp.T,
            color=COLORS["points"],
            s=30,
            depthshade=False,
            zorder=3,
            label=f"waypoints ({len(wp)})",
        )
        extent.append(wp)
    ax.scatter(
        *xyz[0],
        facecolor="none",
        edgecolor=COLORS["start"],
        linewidth=2.0,
        marker="o",
        s=150,
        depthshade=False,
        zorder=4,
        label="start",
    )
    ax.scatter(
        *xyz[-1], color=COLORS["end"], marker="X", s=80, depthshade=False, zorder=4, label="end"
    )
    _equal_scale_3d(ax, np.vstack(extent))
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    length = cols["s"][-1] - cols["s"][0]
    fig.suptitle(f"{job}: path through the waypoints (length {_g(length * 1e3)} mm)")
    fig.legend(loc="outside right center")
    return fig


def _equal_scale_3d(ax, pts: np.ndarray) -> None:
    """Limits and box aspect so that a millimetre is as long on every axis."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = hi - lo
    biggest = float(span.max()) or 1.0
    span = np.maximum(span, 0.25 * biggest)  # a flat path keeps a visible depth
    mid = 0.5 * (lo + hi)
    half = 0.5 * span * 1.05
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
    ax.set_zlim(mid[2] - half[2], mid[2] + half[2])
    ax.set_box_aspect(tuple(span), zoom=1.05)
    from matplotlib.ticker import MaxNLocator

    for axis, extent in zip((ax.xaxis, ax.yaxis, ax.zaxis), span, strict=True):
        # ticks in proportion to the axis' length: a short axis is not crowded
        axis.set_major_locator(MaxNLocator(nbins=max(2, round(8 * extent / biggest))))


def _fig_chord_error(cols: dict, meta: dict, comp: dict | None, job: str, n_columns: int):
    fig = _new_figure()
    tol = _limit(meta, "tol")
    tol_um = None if tol is None else tol * 1e6
    scheduler = meta.get("scheduler") if isinstance(meta.get("scheduler"), str) else None
    adaptive = "adaptive feedrate" + (f" ({scheduler})" if scheduler else "")
    s_mm = cols["s"] * 1e3
    err_um = cols["chord_error"] * 1e6
    peak = f"max {_g(float(err_um.max()))} µm"
    if comp is None:
        ax = fig.add_subplot()
        _line(ax, s_mm, err_um, n_columns, color=COLORS["main"], label=f"{adaptive}, {peak}")
        _hlimits(ax, tol_um, "tolerance {v} µm", symmetric=False)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("path length s [mm]")
        ax.set_ylabel("true chord error [µm]")
        _legend(ax)
    else:
        top, bottom = fig.subplots(2, 1, sharex=True)
        cs_mm, cerr_um = comp["s"] * 1e3, comp["chord_error"] * 1e6
        comp_label = f"constant feed (no adaptation), max {_g(float(cerr_um.max()))} µm"
        _line(top, cs_mm, cerr_um, n_columns, color=COLORS["compare"], label=comp_label)
        _line(top, s_mm, err_um, n_columns, color=COLORS["main"], label=f"{adaptive}, {peak}")
        _hlimits(top, tol_um, "tolerance {v} µm", symmetric=False)
        top.set_ylim(bottom=0)
        top.set_ylabel("chord error [µm]")
        top.set_title("adaptive against constant feed", loc="left")
        _legend(top)
        _line(bottom, s_mm, err_um, n_columns, color=COLORS["main"], label=f"{adaptive}, {peak}")
        _hlimits(bottom, tol_um, "tolerance {v} µm", symmetric=False)
        bottom.set_ylim(bottom=0)
        bottom.set_ylabel("chord error [µm]")
        bottom.set_title("adaptive run, to scale with the tolerance", loc="left")
        bottom.set_xlabel("path length s [mm]")
        _legend(bottom)
    fig.suptitle(f"{job}: true chord error along the path")
    return fig


def _fig_feedrate(cols: dict, meta: dict, job: str, n_columns: int):
    fig = _new_figure()
    panels = [k for k in ("feed", "accel", "jerk") if k in cols]
    axes = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True))
    t = cols["t"]
    for ax, key in zip(axes, panels, strict=True):
        if key == "feed":
            v = cols["feed"] * 1e3
            _line(
                ax,
                t,
                v,
                n_columns,
                color=COLORS["main"],
                label=f"feed, max {_g(float(v.max()))} mm/s",
            )
            vmax = _limit(meta, "vmax")
            _hlimits(ax, None if vmax is None else vmax * 1e3, "vmax {v} mm/s", symmetric=False)
            ax.set_ylim(bottom=0)
            ax.set_ylabel("feed [mm/s]")
        elif key == "accel":
            a = cols["accel"]
            _line(
                ax,
                t,
                a,
                n_columns,
                color=COLORS["main"],
                label=f"tangential, max |a| {_g(float(np.abs(a).max()))} m/s²",
            )
            if "accel_normal" in cols:
                _line(
                    ax,
                    t,
                    cols["accel_normal"],
                    n_columns,
                    color=COLORS["second"],
                    lw=1.0,
                    label="normal (centripetal)",
                )
            amax = _limit(meta, "amax")
            _hlimits(ax, amax, "±amax {v} m/s²", symmetric=True)
            ax.set_ylabel("acceleration [m/s²]")
        else:
            j = cols["jerk"]
            _line(
                ax,
                t,
                j,
                n_columns,
                color=COLORS["main"],
                label=f"tangential jerk, max |j| {_g(float(np.abs(j).max()))} m/s³",
            )
            jmax = _limit(meta, "jmax")
            _hlimits(ax, jmax, "±jmax {v} m/s³", symmetric=True)
            ax.set_ylabel("jerk [m/s³]")
        _legend(ax)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].set_xlim(t[0], t[-1])
    fig.suptitle(f"{job}: feedrate, acceleration and jerk ({len(t)} setpoints)")
    return fig


class _Joint:
    """One joint's column index, label, colour and plotting scale."""

    def __init__(self, index: int, name: str, unit: str, color: str) -> None:
        self.index = index
        self.name = name
        self.si_unit = unit
        # Units unknown (no joint_units in the metadata): SI values as they are.
        self.scale, self.unit = _JOINT_SCALE.get(unit, (1.0, unit or "rad or m"))
        self.rate_unit = f"{self.unit}/s" if unit else "rad/s or m/s"
        self.color = color


def _joints(cols: dict, meta: dict) -> list[_Joint]:
    indices = sorted(int(m.group(1)) for key in cols if (m := _Q_COLUMN.match(key)))
    if not indices:
        return []
    names = _meta_list(meta, "joint_names", len(indices))
    units = _meta_list(meta, "joint_units", len(indices))
    joints = []
    for k, index in enumerate(indices):
        label = f"q{index}"
        if names is not None and isinstance(names[k], str) and names[k] and names[k] != label:
            label = f"{label} {names[k]}"
        unit = units[k] if units is not None and isinstance(units[k], str) else ""
        joints.append(_Joint(index, label, unit, JOINT_COLORS[k % len(JOINT_COLORS)]))
    return joints


def _joint_groups(joints: list[_Joint]) -> list[list[_Joint]]:
    """Joints grouped by plotted unit (revolute deg first, then prismatic mm)."""
    order = {"deg": 0, "mm": 1}
    units = sorted({j.unit for j in joints}, key=lambda u: (order.get(u, 2), u))
    return [[j for j in joints if j.unit == u] for u in units]


def _fig_joints(cols: dict, joints: list[_Joint], job: str, n_columns: int):
    fig = _new_figure()
    groups = _joint_groups(joints)
    axes = np.atleast_1d(fig.subplots(len(groups), 1, sharex=True))
    t = cols["t"]
    for ax, group in zip(axes, groups, strict=True):
        for j in group:
            _line(ax, t, cols[f"q{j.index}"] * j.scale, n_columns, color=j.color, label=j.name)
        kind = {"deg": "revolute", "mm": "prismatic"}.get(group[0].unit, "joint")
        ax.set_ylabel(f"{kind} position [{group[0].unit}]")
        _legend(ax)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].set_xlim(t[0], t[-1])
    fig.suptitle(f"{job}: joint positions")
    return fig


def _fig_joint_velocity(cols: dict, meta: dict, joints: list[_Joint], job: str, n_columns: int):
    fig = _new_figure()
    groups = _joint_groups(joints)
    axes = np.atleast_1d(fig.subplots(len(groups), 1, sharex=True))
    t = cols["t"]
    vmax = _meta_list(meta, "joint_vmax", len(joints))
    limit_of = {}
    if vmax is not None:
        for j, value in zip(joints, vmax, strict=True):
            v = _limit({"v": value}, "v")
            if v is not None:
                limit_of[j.index] = v * j.scale
    for ax, group in zip(axes, groups, strict=True):
        unit = group[0].rate_unit
        for j in group:
            _line(ax, t, cols[f"dq{j.index}"] * j.scale, n_columns, color=j.color, label=j.name)
        # One pair of limit lines per distinct limit: a limit shared by several
        # joints in the limit colour, a joint's own limit in the joint's colour.
        by_value: dict[float, list[_Joint]] = {}
        for j in group:
            if j.index in limit_of:
                by_value.setdefault(round(limit_of[j.index], 9), []).append(j)
        for value, owners in sorted(by_value.items()):
            who = ", ".join(f"q{j.index}" for j in owners)
            color = owners[0].color if len(owners) == 1 else COLORS["limit"]
            _hlimits(
                ax,
                value,
                f"±vmax {who}: {{v}} {unit}",
                symmetric=True,
                color=color,
                ls=(0, (5, 3)),
            )
        kind = {"deg": "revolute", "mm": "prismatic"}.get(group[0].unit, "joint")
        ax.set_ylabel(f"{kind} velocity [{unit}]")
        _legend(ax)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].set_xlim(t[0], t[-1])
    fig.suptitle(f"{job}: joint velocities" + (" and their limits" if limit_of else ""))
    return fig
