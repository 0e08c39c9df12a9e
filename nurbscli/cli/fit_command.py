"""``nurbs fit``: waypoints to a cubic NURBS curve file."""

from __future__ import annotations

from typing import Annotated

import typer

from nurbscli.cli.options import End, EndTangent, Output, Param, StartTangent, Units, parse_vector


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
) -> None:
    """Fit a cubic NURBS through waypoints (paper section 2.2).

    Example: nurbs fit samples/ffsr_demo.yaml -o out/curve.yaml
    """
    from nurbscli.errors import InputError
    from nurbscli.modes import EndCondition, Parametrization

    # options first: their errors name the option, and stdin is not read in vain
    method = Parametrization.parse(param or Parametrization.CHORD, "param")
    ends = EndCondition.parse(end or EndCondition.NATURAL, "end")
    t0 = parse_vector(start_tangent, "start_tangent")
    t1 = parse_vector(end_tangent, "end_tangent")
    if ends is not EndCondition.TANGENT and (t0 is not None or t1 is not None):
        raise InputError(
            "{start_tangent}/{end_tangent} given without {end} tangent",
            expected="{end} tangent",
            fields=("start_tangent", "end_tangent", "end"),
        )
    from dataclasses import replace
    from pathlib import Path

    from nurbscli.curve.fitting import fit_waypoints
    from nurbscli.io.curve_file import write_curve
    from nurbscli.io.waypoint_file import load_waypoints

    points, name = load_waypoints(waypoints, units)
    try:
        result = fit_waypoints(points, param=method, end=ends, start_tangent=t0, end_tangent=t1)
    except InputError as exc:
        raise exc.located(file=name) from None
    if waypoints != "-":
        result = replace(result, name=Path(waypoints).stem)
    write_curve(result, output)
