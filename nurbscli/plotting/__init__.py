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
excursion) is lost however many setpoints there are; a run given chunk by
chunk and longer than ``reduce.WHOLE_ROWS`` is never joined: only the rows
its figures draw are gathered (:func:`plot_rows`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from nurbscli.errors import InputError
from nurbscli.io.atomic import write_bytes
from nurbscli.io.folder_swap import new_folder
from nurbscli.plotting.figures import (
    chord_error_figure,
    feedrate_figure,
    joint_series,
    joint_velocity_figure,
    joints_figure,
    path_figure,
)
from nurbscli.plotting.metadata import check_columns, check_dpi, check_format, job_title
from nurbscli.plotting.reduce import plot_rows
from nurbscli.plotting.style import (
    COLORS,
    FIGSIZE,
    JOINT_COLORS,
    decimate_minmax,
    figure_bytes,
    pixel_columns,
    plot_style,
)

__all__ = [
    "COLORS",
    "FIGSIZE",
    "JOINT_COLORS",
    "build_figures",
    "decimate_minmax",
    "default_plot_dir",
    "plot_inputs",
    "plot_rows",
    "render_plots",
]


def default_plot_dir(input_path: str) -> Path:
    """``plots/`` beside the input file, or ``./plots`` for ``-`` (stdin)."""
    if str(input_path) == "-":
        return Path("plots")
    return Path(input_path).parent / "plots"


def plot_inputs(setpoints, meta, n_columns: int | None = None) -> tuple[Mapping, dict]:
    """Columns and metadata from a :class:`~nurbscli.plan.Setpoints` and a
    :class:`~nurbscli.plan.setpoints.SetpointMeta` (or a column dict and a
    metadata dict read from a setpoint file, or the run chunk by chunk: an
    object with ``chunks()`` and ``count``, joined when it is short, else
    reduced to the rows the figures of ``n_columns`` pixel columns draw,
    :func:`nurbscli.plotting.reduce.plot_rows`)."""
    meta_dict = meta.to_dict() if hasattr(meta, "to_dict") else dict(meta or {})
    if hasattr(setpoints, "chunks"):
        setpoints, meta_dict = _stream_inputs(setpoints, meta_dict, n_columns)
    columns = setpoints.columns() if hasattr(setpoints, "columns") else setpoints
    if hasattr(setpoints, "joint_names") and setpoints.q is not None:
        meta_dict["joint_names"] = list(setpoints.joint_names)
        meta_dict["joint_units"] = list(setpoints.joint_units)
    return columns, meta_dict


def _stream_inputs(stream, meta: dict, n_columns: int | None):
    """A run chunk by chunk as Setpoints (short, or not binned) or its plot rows."""
    from nurbscli.plotting.reduce import WHOLE_ROWS

    reduced = None
    if n_columns is not None and stream.count > WHOLE_ROWS:
        reduced = plot_rows(stream, meta, n_columns)
    if reduced is None:
        return stream.setpoints, meta
    columns, meta = reduced
    first = next(iter(stream.chunks()))
    if first.q is not None:
        meta["joint_names"], meta["joint_units"] = list(first.joint_names), list(first.joint_units)
    return columns, meta


def render_plots(
    columns,
    meta,
    out_dir,
    *,
    fmt: str = "png",
    dpi: int = 100,
    comparison: Mapping | None = None,
    job: str | None = None,
) -> list[Path]:
    """Render the plots of one setpoint run into ``out_dir`` (created).

    ``columns`` is a :class:`~nurbscli.plan.Setpoints` value, the run chunk
    by chunk (``chunks()``, ``count``: a long one is never joined, see
    :func:`plot_inputs`) or the column dict of
    :func:`nurbscli.io.setpoint_csv.read_setpoints` (SI), ``meta``
    its metadata (a SetpointMeta or a dict: limits, waypoints, control
    points; any key may be missing or null), ``comparison`` optionally a
    constant-feed run of the same curve (the same kinds), drawn against the adaptive run in
    the chord-error plot. ``job`` names the run in the titles (default
    ``meta["name"]``).

    Writes path, chord_error, feedrate, and with joint columns joints and
    joint_velocity, each ``<name>.<fmt>``; returns the paths written, in that
    order. Raises InputError for a bad format, dpi, output folder or column.
    """
    fmt = check_format(fmt)
    dpi = check_dpi(dpi)
    n_columns = pixel_columns(fmt, dpi)
    columns, meta = plot_inputs(columns, meta, n_columns)
    cols = check_columns(columns, "setpoints")
    comp = None
    if comparison is not None:
        comparison, _ = plot_inputs(comparison, None)
        comp = check_columns(comparison, "comparison run", need=("s", "chord_error"))
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("is not a folder", expected="a folder for the plots", file=str(out))
    title = job_title(job, meta)

    rendered: list[tuple[Path, bytes]] = []
    with plot_style():
        for name, build in _figure_builders(cols, meta, comp, title, n_columns):
            fig = build()
            rendered.append((out / f"{name}.{fmt}", figure_bytes(fig, fmt, dpi)))
    with new_folder(out):  # a folder made here goes again if a write fails
        for path, data in rendered:
            write_bytes(path, data)
    return [path for path, _ in rendered]


def build_figures(
    columns,
    meta=None,
    *,
    comparison: Mapping | None = None,
    job: str | None = None,
    dpi: int = 100,
) -> dict:
    """The figures :func:`render_plots` would write, unrendered: {name: Figure}.

    For inspection and tests; the figures are built under the plot style.
    """
    dpi = check_dpi(dpi)
    n_columns = pixel_columns("png", dpi)
    columns, meta = plot_inputs(columns, meta, n_columns)
    cols = check_columns(columns, "setpoints")
    comp = (
        None
        if comparison is None
        else check_columns(
            plot_inputs(comparison, None)[0], "comparison run", need=("s", "chord_error")
        )
    )
    with plot_style():
        return {
            name: build()
            for name, build in _figure_builders(cols, meta, comp, job_title(job, meta), n_columns)
        }


def _figure_builders(
    cols: dict, meta: dict, comp: dict | None, job: str, n_columns: int
) -> list[tuple[str, Callable]]:
    builders: list[tuple[str, Callable]] = [("path", lambda: path_figure(cols, meta, job))]
    if "chord_error" in cols:
        builders.append(
            ("chord_error", lambda: chord_error_figure(cols, meta, comp, job, n_columns))
        )
    if any(k in cols for k in ("feed", "accel", "jerk")):
        builders.append(("feedrate", lambda: feedrate_figure(cols, meta, job, n_columns)))
    if all(f"quat_{c}" in cols for c in "wxyz") and "omega" in cols:
        from nurbscli.plotting.orientation_figure import orientation_figure

        builders.append(("orientation", lambda: orientation_figure(cols, meta, job, n_columns)))
    joints = joint_series(cols, meta)
    if joints:
        builders.append(("joints", lambda: joints_figure(cols, joints, job, n_columns, meta)))
        if all(f"dq{j.index}" in cols for j in joints):
            builders.append(
                (
                    "joint_velocity",
                    lambda: joint_velocity_figure(cols, meta, joints, job, n_columns),
                )
            )
    return builders
