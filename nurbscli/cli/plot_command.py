"""``nurbs plot``: setpoints to PNG/SVG plots."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from nurbscli.cli.options import Dpi, PlotFormatOpt


def plot(
    setpoints: Annotated[
        str,
        typer.Argument(
            metavar="SETPOINTS",
            help="Setpoint CSV or npz from 'nurbs interpolate', or '-' for stdin.",
        ),
    ],
    output: Annotated[
        str | None,
        typer.Option(
            "-o",
            "--output",
            metavar="PATH",
            help="Folder for the plots (default: plots/ beside the input, ./plots for stdin).",
        ),
    ] = None,
    fmt: PlotFormatOpt = "png",
    dpi: Dpi = 100,
    compare: Annotated[
        str | None,
        typer.Option(
            "--compare",
            metavar="CSV",
            help="A constant-feed setpoint CSV or npz to draw beside the chord error (Fig. 7).",
        ),
    ] = None,
) -> None:
    """Draw the path, chord error, feed and joints as headless PNG (or SVG) plots.

    Example: nurbs fit w.csv | nurbs interpolate - --robot r.yaml | nurbs plot - -o plots/
    """
    from nurbscli.io.setpoint_output import load_setpoints
    from nurbscli.plotting import default_plot_dir, render_plots

    columns, meta = load_setpoints(setpoints)
    comparison = load_setpoints(compare)[0] if compare is not None else None
    out = output if output is not None else default_plot_dir(setpoints)
    for path in render_plots(columns, meta, out, fmt=fmt, dpi=dpi, comparison=comparison):
        print(path, file=sys.stderr)
