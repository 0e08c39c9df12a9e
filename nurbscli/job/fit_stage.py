"""The fit stage of ``nurbs fit`` and ``nurbs run``: a waypoint file to a :class:`~nurbscli.curve.Fit`.

It reads the program (:func:`nurbscli.io.waypoint_file.load_program`), turns
the option values into :class:`~nurbscli.curve.FitOptions` (through the one
unit parser; errors name the field), fits, and prints the fit's warnings as
spec section 9 spells them, each at its waypoint's ``FILE:LINE``. An error
about a waypoint is located at that waypoint's line.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from nurbscli.curve.fit_records import BlendReduced, FitWarning, Merged, Reversal, Stray
from nurbscli.curve.fitting import Fit
from nurbscli.curve.program_fit import FitOptions, fit_program
from nurbscli.curve.taught_program import BLEND_DEFAULT, CORNER_ANGLE_DEFAULT
from nurbscli.errors import InputError, WaypointError, warn
from nurbscli.io.waypoint_file import WaypointFile, load_program
from nurbscli.job.options import parse_value
from nurbscli.job.progress_bar import fit_progress
from nurbscli.modes import AngleUnits, Corners, EndCondition, Orientation, Parametrization

WARNINGS_PER_KIND = 20
"""Warnings of one kind printed before the rest are counted in one line: a
noisy 1e6-point file must not bury the terminal."""


def parse_fit_options(
    *,
    label: Callable[[str], str],
    param=None,
    end=None,
    start_tangent=None,
    end_tangent=None,
    corners=None,
    blend=None,
    corner_angle=None,
    fit_tol=None,
    orientation=None,
) -> FitOptions:
    """The fit's options from option (or job-file) values; ``label`` spells a field."""
    mode = Corners.parse(corners or Corners.SMOOTH, "corners")
    blend_si = parse_value(blend, "length", "blend", label)
    if blend_si is not None and mode is not Corners.BLEND:
        warn(
            f"{label('blend')} is the tolerance of {label('corners')} blend: "
            f"no corner is blended by it (a waypoint's own blend is)"
        )
    angle = parse_value(corner_angle, "angle", "corner_angle", label)
    return FitOptions(
        param=Parametrization.parse(param or Parametrization.CHORD, "param"),
        end=EndCondition.parse(end or EndCondition.NATURAL, "end"),
        start_tangent=start_tangent,
        end_tangent=end_tangent,
        corners=mode,
        blend=BLEND_DEFAULT if blend_si is None else blend_si,
        corner_angle=CORNER_ANGLE_DEFAULT if angle is None else angle,
        fit_tol=parse_value(fit_tol, "length", "fit_tol", label),
        orientation=None if orientation is None else Orientation.parse(orientation, "orientation"),
    ).checked()


def fit_file(
    path: str,
    options: FitOptions,
    *,
    units: str | None = None,
    angle_units: AngleUnits | str = AngleUnits.RAD,
    name: str | None = None,
) -> Fit:
    """Read, fit and warn: the Fit of a waypoint file, with where its waypoints came from.

    Option errors name their field (the caller renders it); a waypoint's
    error is located at its line in the waypoint file. ``name`` labels the
    fit; without it, the waypoint file's own ``name`` does.
    """
    loaded = load_program(path, units, angle_units)
    try:
        with fit_progress() as progress:
            fit = fit_program(loaded.program, options, progress=progress)
    except WaypointError as exc:
        raise exc.located(file=loaded.source, line=loaded.line_of(exc.waypoint)) from None
    except InputError as exc:
        raise exc.located(file=None if exc.fields else loaded.source) from None
    for line in warning_lines(fit.report.warnings if fit.report else (), loaded):
        warn(line)
    numbers = np.asarray(fit.waypoint_numbers or np.arange(1, len(fit.waypoints) + 1))
    lines = loaded.lines[numbers - 1].tolist()
    if 0 in lines:  # a line not known
        lines = [v or None for v in lines]
    label = name if name is not None else loaded.label
    return replace(fit, name=label, source=loaded.source, waypoint_lines=tuple(lines))


def _mm(length: float) -> str:
    """A length in mm: three decimals (a micron), or two significant digits below
    half a micron, so that a point taught twice 0.1 um apart does not read 0.000."""
    mm = length * 1e3
    return f"{mm:.3f}" if mm == 0.0 or abs(mm) >= 0.0005 else f"{mm:.1e}"


def warning_text(record: FitWarning) -> tuple[int, str]:
    """The waypoint a warning is located at, and its text after ``FILE:LINE: `` (spec section 9)."""
    if isinstance(record, Merged):
        return record.waypoint, (
            f"waypoint {record.waypoint} merged into waypoint {record.into} "
            f"({_mm(record.distance)} mm apart)"
        )
    if isinstance(record, Reversal):
        return record.waypoint, (
            f"waypoint {record.waypoint} reverses the path (turn {math.degrees(record.turn):.1f} deg): "
            "made a stop point (stop: false keeps it smooth)"
        )
    if isinstance(record, Stray):
        return record.first, (
            f"waypoints {record.first}-{record.last}: the curve strays "
            f"{_mm(record.deviation)} mm from the straight line between them"
        )
    if isinstance(record, BlendReduced):
        return record.waypoint, (
            f"waypoint {record.waypoint}: blend reduced from {_mm(record.requested)} mm to "
            f"{_mm(record.used)} mm (the corner's zone would pass half a neighbouring segment)"
        )
    raise TypeError(f"not a fit warning: {record!r}")


def warning_lines(records, loaded: WaypointFile) -> list[str]:
    """The warnings' lines, ``FILE:LINE: ...``; past WARNINGS_PER_KIND of a kind, one count."""
    out: list[str] = []
    counts: dict[type, int] = {}
    for record in records:
        kind = type(record)
        counts[kind] = counts.get(kind, 0) + 1
        if counts[kind] > WARNINGS_PER_KIND:
            continue
        waypoint, text = warning_text(record)
        line = loaded.line_of(waypoint)
        where = f"{loaded.source}:{line}" if line else loaded.source
        out.append(f"{where}: {text}")
    nouns = {
        Merged: "merges",
        Reversal: "reversals",
        Stray: "straying spans",
        BlendReduced: "reduced blends",
    }
    for kind, n in counts.items():
        if n > WARNINGS_PER_KIND:
            out.append(
                f"{loaded.source}: {n - WARNINGS_PER_KIND} more {nouns[kind]} "
                f"(the first {WARNINGS_PER_KIND} are listed above)"
            )
    return out
