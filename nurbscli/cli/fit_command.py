"""``nurbs fit``: waypoints to a cubic NURBS curve file."""

from __future__ import annotations

from typing import Annotated

import typer

from nurbscli.cli.options import (
    AngleUnitsOpt,
    Blend,
    CornerAngle,
    CornersOpt,
    End,
    EndTangent,
    FitTol,
    OrientationOpt,
    Output,
    Param,
    StartTangent,
    Units,
    parse_vector,
)


def fit(
    waypoints: Annotated[
        str,
        typer.Argument(
            metavar="WAYPOINTS", help="Waypoint file (.yaml or .csv), or '-' for stdin."
        ),
    ],
    output: Output = None,
    units: Units = None,
    param: Param = None,
    end: End = None,
    start_tangent: StartTangent = None,
    end_tangent: EndTangent = None,
    corners: CornersOpt = None,
    blend: Blend = None,
    corner_angle: CornerAngle = None,
    fit_tol: FitTol = None,
    angle_units: AngleUnitsOpt = None,
    orientation: OrientationOpt = None,
) -> None:
    """Fit a cubic NURBS through waypoints (paper section 2.2), with stops, blends and feeds.

    Example: nurbs fit samples/ffsr_demo.yaml -o out/curve.yaml
    """
    from nurbscli.errors import InputError, option_label
    from nurbscli.modes import AngleUnits, EndCondition

    # options first: their errors name the option, and stdin is not read in vain
    t0 = parse_vector(start_tangent, "start_tangent")
    t1 = parse_vector(end_tangent, "end_tangent")
    ends = EndCondition.parse(end or EndCondition.NATURAL, "end")
    if ends is not EndCondition.TANGENT and (t0 is not None or t1 is not None):
        raise InputError(
            "{start_tangent}/{end_tangent} given without {end} tangent",
            expected="{end} tangent",
            fields=("start_tangent", "end_tangent", "end"),
        )
    from dataclasses import replace
    from pathlib import Path

    from nurbscli.io.curve_file import write_curve
    from nurbscli.job.fit_stage import fit_file, parse_fit_options

    options = parse_fit_options(
        label=option_label,
        param=param,
        end=ends,
        start_tangent=t0,
        end_tangent=t1,
        corners=corners,
        blend=blend,
        corner_angle=corner_angle,
        fit_tol=fit_tol,
        orientation=orientation,
    )
    angles = AngleUnits.parse(angle_units or AngleUnits.RAD, "angle_units")
    result = fit_file(waypoints, options, units=units, angle_units=angles)
    if result.name is None and waypoints != "-":  # the file's own name, else its stem
        result = replace(result, name=Path(waypoints).stem)
    write_curve(result, output)
