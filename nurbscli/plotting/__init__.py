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

from collections.abc import Callable, Mapping
from pathlib import Path

from nurbscli.errors import InputError
from nurbscli.io.atomic import write_bytes
from nurbscli.plotting.figures import (
    _fig_chord_error,
    _fig_feedrate,
    _fig_joint_velocity,
    _fig_joints,
    _fig_path,
    _joints,
)
from nurbscli.plotting.metadata import _check_columns, _check_dpi, _check_fmt, _job_name
from nurbscli.plotting.style import _pixel_columns, _style, _to_bytes, decimate_minmax

__all__ = ["render_plots", "build_figures", "decimate_minmax", "default_plot_dir"]


def default_plot_dir(input_path: str) -> Path:
    """``plots/`` beside the input file, or ``./plots`` for ``-`` (stdin)."""
    if str(input_path) == "-":
        return Path("plots")
    return Path(input_path).parent / "plots"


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

    ``columns`` is the column dict of :func:`nurbscli.io.setpoint_csv.read_setpoints`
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
        builders.append(("joints", lambda: _fig_joints(cols, joints, job, n_columns, meta)))
        if all(f"dq{j.index}" in cols for j in joints):
            builders.append(
                ("joint_velocity", lambda: _fig_joint_velocity(cols, meta, joints, job, n_columns))
            )
    return builders
