"""The one style of every plot, and drawing helpers (min/max decimation, limit lines)."""

from __future__ import annotations

import io
import logging
import math
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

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
    "approach": "#9467bd",  # the approach move (joint space) before the path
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
JOINT_SCALE = {"rad": (180.0 / math.pi, "deg"), "m": (1e3, "mm")}
Q_COLUMN = re.compile(r"^q(\d+)$")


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


def _first_in_bin(mask: np.ndarray, bins: np.ndarray) -> np.ndarray:
    """Index of the first True of ``mask`` in each bin that has one."""
    idx = np.flatnonzero(mask)
    _, first = np.unique(bins[idx], return_index=True)
    return idx[first]


def pixel_columns(fmt: str, dpi: float) -> int:
    """Bins for decimate_minmax: the figure width in pixels (SVG: at 200 dpi)."""
    return int(FIGSIZE[0] * (max(dpi, 200) if fmt == "svg" else dpi))


def fmt_g(value: float) -> str:
    """A number for a label: 3 significant digits, no exponent for 1e-3..1e5."""
    if value == 0:
        return "0"
    if 1e-3 <= abs(value) < 1e5:
        digits = max(0, 2 - int(math.floor(math.log10(abs(value)))))
        text = f"{value:.{digits}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text
    return f"{value:.3g}"


@contextmanager
def plot_style() -> Iterator[None]:
    """The project's rc settings, and matplotlib's (and numpy's) warnings kept
    from the user while the figures are built and rendered: identical axis
    limits of a one-row run, mplot3d's notes on a flat path, a cache folder
    it cannot write. The plots are the output; a warning about how they were
    drawn is noise on stderr."""
    logging.getLogger("matplotlib").setLevel(logging.ERROR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import matplotlib

        with matplotlib.rc_context(STYLE):
            yield


def new_figure(dpi: float = 100):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)  # Agg, never a GUI canvas
    return fig


def figure_bytes(fig, fmt: str, dpi: float) -> bytes:
    buf = io.BytesIO()
    if fmt == "svg":
        fig.savefig(buf, format="svg", dpi=dpi, metadata={"Date": None})
    else:
        fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def draw_line(ax, x, y, n_columns: int, **kwargs):
    """A time/arc-length series, decimated so no peak is lost."""
    xd, yd = decimate_minmax(x, y, n_columns)
    (line,) = ax.plot(xd, yd, **kwargs)
    return line


def draw_limits(
    ax, value: float | None, label: str, *, symmetric: bool, color=None, ls="--"
) -> None:
    """Horizontal limit line(s) at value (and -value), when known.

    ``label`` is a template: ``{v}`` becomes the value in 3 digits.
    """
    if value is None:
        return
    color = color or COLORS["limit"]
    ax.axhline(value, color=color, ls=ls, lw=1.5, label=label.replace("{v}", fmt_g(value)))
    if symmetric:
        ax.axhline(-value, color=color, ls=ls, lw=1.5)


def add_legend(ax, loc="upper left") -> None:
    ax.legend(loc=loc, bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def shade_approach(ax, t, rows: int) -> None:
    """Shade the approach move, rows 0..rows (t[0] to t[rows]), on a time axis."""
    if rows > 0:
        ax.axvspan(
            t[0],
            t[rows],
            color=COLORS["approach"],
            alpha=0.12,
            lw=0,
            label="approach (joint space)",
        )
