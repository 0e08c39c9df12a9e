"""IK failures on the path, named by the taught waypoint nearest to them (formats-2 section 9).

The IK reports a failing point by its piece's grid index and arc length;
:func:`at_waypoint` turns that into ``FILE:LINE: waypoint N (FILE:LINE):
WHAT`` with the distance along the whole path (D mm), so the
user finds the place in the taught file (the exception keeps its kind,
joints and exit status 1).
"""

from __future__ import annotations

import numpy as np

from nurbscli.curve.fitting import Fit


def nearest_waypoint(fit: Fit, s: float) -> tuple[int, int | None]:
    """(number in the taught file (1-based), its line or None) of the kept
    waypoint nearest the path's arc length ``s`` [m]."""
    s_way = fit.curve.arc_length(np.asarray(fit.params, dtype=float))
    k = int(np.argmin(np.abs(s_way - s)))
    numbers = fit.waypoint_numbers or tuple(range(1, len(fit.waypoints) + 1))
    lines = fit.waypoint_lines
    return int(numbers[k]), (lines[k] if k < len(lines) else None)


def at_waypoint(exc, fit: Fit, s0: float):
    """``exc`` (a PathPointError of a piece starting at arc length ``s0`` [m])
    located at the nearest taught waypoint; returns it."""
    local = f"s = {float(exc.s):.6g} m"
    s = float(s0) + float(exc.s)
    number, line = nearest_waypoint(fit, s)
    source = fit.source
    ref = f"waypoint {number}"
    if source is not None:
        ref += f" ({source}:{line})" if line is not None else f" ({source})"
    exc.s, exc.waypoint = s, number
    if local in exc.what:  # the IK's piece-local arc length: the path's instead
        exc.what = f"{ref}: " + exc.what.replace(local, f"{1e3 * s:.3f} mm along the path", 1)
    else:
        exc.what = f"{ref}, {1e3 * s:.3f} mm along the path: {exc.what}"
    if source is not None and exc.file is None:
        exc.located(file=source, line=line)
    return exc
