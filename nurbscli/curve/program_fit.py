"""Fit a taught program: preprocessing, the pieces, the curve and its report.

:func:`fit_program` is the curve side of taught programs: merging,
Douglas-Peucker simplification for the corner tests (with ``fit_tol``),
stop/blend/smooth classification (spec section 1), then ONE cubic B-spline
on [0, 1] whose pieces meet at knots of multiplicity 3, interpolating every
non-corner waypoint or, with ``fit_tol``, approximating them; and what the
fit reports (spec section 2's ``fit`` block, section 9's warnings as records).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nurbscli.curve.banded_fit import interpolate_layout
from nurbscli.curve.fit_layout import CORNER, Layout, build_layout
from nurbscli.curve.fit_records import Blends, FitReport, FitStops, Stray
from nurbscli.curve.fitting import Fit, SegmentFeed, Stop, line_fit
from nurbscli.curve.least_squares_fit import approximate_layout
from nurbscli.curve.polyline_deviation import span_deviations
from nurbscli.curve.program_preprocess import (
    BLEND,
    STOP,
    STOP_REASONS,
    MergedProgram,
    classify,
    merge_near_duplicates,
)
from nurbscli.curve.taught_orientation import choose_mode, fit_orientations
from nurbscli.curve.taught_program import BLEND_DEFAULT, CORNER_ANGLE_DEFAULT, TaughtProgram
from nurbscli.errors import InputError
from nurbscli.modes import Corners, EndCondition, Orientation, Parametrization

STRAY_FRACTION = 0.1
STRAY_ABSOLUTE = 1e-3
"""Spec section 9: a span strays when the curve leaves its segment by more than
both this fraction of the segment and this length [m]."""

Progress = Callable[[str, float, float], None]
"""``progress(stage, done, total)``: what the fit is doing, for a progress bar."""


@dataclass(frozen=True, kw_only=True)
class FitOptions:
    """How to fit a taught program (the program's defaults; a point's own attribute wins).

    Attributes
    ----------
    param, end, start_tangent, end_tangent
        As :func:`~nurbscli.curve.fitting.fit_waypoints` (the program's own two
        ends; pieces between stops have natural ends).
    corners : Corners
        What a turn above ``corner_angle`` becomes.
    blend : float [m]
        The tolerance of corners ``blend``.
    corner_angle : float [rad], in (0, pi)
    fit_tol : float [m] or None
        Approximate the waypoints to this tolerance instead of interpolating.
    orientation : Orientation or None
        How the tool's orientation follows the path; None: ``taught`` when
        a waypoint carries an orientation, ``free`` otherwise.
    """

    param: Parametrization = Parametrization.CHORD
    end: EndCondition = EndCondition.NATURAL
    start_tangent: object = None
    end_tangent: object = None
    corners: Corners = Corners.SMOOTH
    blend: float = BLEND_DEFAULT
    corner_angle: float = CORNER_ANGLE_DEFAULT
    fit_tol: float | None = None
    orientation: Orientation | None = None

    def checked(self) -> FitOptions:
        """The options with their modes parsed; an InputError naming the field otherwise."""
        values = {
            "param": Parametrization.parse(self.param, "param"),
            "end": EndCondition.parse(self.end, "end"),
            "corners": Corners.parse(self.corners, "corners"),
        }
        if self.orientation is not None:
            values["orientation"] = Orientation.parse(self.orientation, "orientation")
        if not (self.blend > 0 and math.isfinite(self.blend)):
            raise InputError(
                f"{{blend}} is {self.blend!r} m", expected="a length > 0", fields="blend"
            )
        if not 0 < self.corner_angle < math.pi:
            raise InputError(
                f"{{corner_angle}} is {math.degrees(self.corner_angle):g} deg",
                expected="an angle between 0 and 180 deg, e.g. 30deg",
                fields="corner_angle",
            )
        tol = self.fit_tol
        if tol is not None and not (tol > 0 and math.isfinite(tol)):
            raise InputError(f"{{fit_tol}} is {tol!r} m", expected="a length > 0", fields="fit_tol")
        return FitOptions(**{**vars(self), **values})


def fit_program(
    program: TaughtProgram, options: FitOptions = FitOptions(), progress: Progress | None = None
) -> Fit:
    """Fit a taught program with one cubic B-spline.

    Parameters
    ----------
    program : TaughtProgram
        Points [m] and their optional stop/blend/dwell/feed attributes.
    options : FitOptions
    progress : callable, optional
        ``progress(stage, done, total)``, called as the fit goes on.

    Returns
    -------
    Fit
        The kept (merged) waypoints and their parameters (a blended corner's
        is its blend's point nearest the corner), the stops (interior ones,
        and the ends when they dwell), the segment feeds, the taught numbers
        of the kept waypoints when some merged, and the :class:`FitReport`.
        A program of two (kept) waypoints is the straight line of degree 1.

    Raises
    ------
    InputError
        A bad option (naming its field); :class:`~nurbscli.errors.WaypointError`
        for a waypoint the fit cannot take (naming it).
    """
    options = options.checked()
    tell = progress or (lambda stage, done, total: None)
    merged, cls = _preprocess(program, options, tell)
    if len(merged.points) == 2:
        return _two_point_fit(merged, cls, options)
    layout = build_layout(
        merged,
        cls,
        param=options.param,
        end=options.end,
        start_tangent=options.start_tangent,
        end_tangent=options.end_tangent,
    )
    trials = 0
    if options.fit_tol is None:
        tell("solving the interpolation", 0, 1)
        curve = interpolate_layout(layout)
    else:
        stage = "searching the control points"
        tell(stage, 0, 1)
        curve, trials, _ = approximate_layout(
            layout,
            options.fit_tol,
            progress=lambda done, total: tell(stage, done, total),
            vertices=cls.vertices,
        )
    tell("measuring the curve's deviations", 0, 1)
    params = waypoint_parameters(layout, len(merged.points))
    report = fit_report(curve, layout, merged, cls, params, options.fit_tol, trials)
    return _program_result(curve, merged, cls, params, report, options)


def _preprocess(program: TaughtProgram, options: FitOptions, tell: Progress):
    """Spec section 1's order: merge, then classify (on the simplified polyline)."""
    tell("merging and classifying the waypoints", 0, 1)
    merged = merge_near_duplicates(program)
    cls = classify(
        merged,
        corners=options.corners,
        blend=options.blend,
        corner_angle=options.corner_angle,
        fit_tol=options.fit_tol,
    )
    return merged, cls


def _program_result(curve, merged, cls, params, report, options) -> Fit:
    numbers = merged.numbers
    mode = choose_mode(options.orientation, merged.orientation is not None)
    orientations, departures = fit_orientations(mode, merged.orientation, merged.departure, params)
    return Fit(
        orientation=mode,
        orientations=orientations,
        departures=departures,
        curve=curve,
        waypoints=merged.points,
        params=params,
        parametrization=options.param,
        end=options.end,
        stops=program_stops(merged, cls, params),
        feeds=segment_feeds(merged, params),
        waypoint_numbers=tuple(numbers.tolist()) if merged.merged else (),
        report=report,
    )


def _two_point_fit(merged: MergedProgram, cls, options: FitOptions) -> Fit:
    """Two kept waypoints: the straight line of degree 1 (as the plain fit)."""
    line = line_fit(
        merged.points,
        param=options.param,
        end=options.end,
        start_tangent=options.start_tangent,
        end_tangent=options.end_tangent,
    )
    params = line.params
    report = FitReport(
        polyline_deviation=0.0,
        waypoint_deviation=0.0,
        n_control_points=2,
        merged=merged.merged,
        approximating=options.fit_tol is not None,
    )
    return _program_result(line.curve, merged, cls, params, report, options)


def program_stops(merged: MergedProgram, cls, params: np.ndarray) -> tuple[Stop, ...]:
    """Every interior stop at its knot, and the two ends when they dwell."""
    dwell = np.nan_to_num(merged.dwell, nan=0.0)
    at = np.flatnonzero(cls.kind == STOP)
    last = len(params) - 1
    keep = at[((at > 0) & (at < last)) | (dwell[at] > 0)]
    return tuple(
        Stop(u=float(params[i]), dwell=float(dwell[i]), waypoint=int(merged.numbers[i]))
        for i in keep
    )


def segment_feeds(merged: MergedProgram, params: np.ndarray) -> tuple[SegmentFeed, ...]:
    """Segment feeds: each on [u_{i-1}, u_i], the segment ending at waypoint i."""
    at = np.flatnonzero(~np.isnan(merged.feed))
    at = at[at > 0]
    return tuple(
        SegmentFeed(
            u0=float(params[i - 1]),
            u1=float(params[i]),
            vmax=float(merged.feed[i]),
            waypoint=int(merged.numbers[i]),
        )
        for i in at
    )


def waypoint_parameters(layout: Layout, k: int) -> np.ndarray:
    """Parameter of each kept waypoint, (k,): its own in the fit sequence; a
    blended corner's is the middle of its blend (the point nearest the corner);
    a point inside a blend's zone (approximating fits) takes its corner's."""
    params = np.empty(k)
    plain = np.flatnonzero(layout.role == 0)
    params[layout.owner[plain]] = layout.u[plain]
    c = np.flatnonzero(layout.role == CORNER)
    params[layout.owner[c]] = 0.5 * (layout.u[c - 1] + layout.u[c + 1])
    drop = np.flatnonzero(layout.dropped)
    params[drop] = params[layout.zone_owner[drop]]
    return params


def blend_records(layout: Layout, numbers: np.ndarray) -> Blends:
    """The blended corners' records, as columns."""
    c = np.flatnonzero(layout.role == CORNER)
    b = layout.blends
    u0, u1 = layout.u[c - 1], layout.u[c + 1]
    return Blends(
        waypoint=numbers[layout.blend_owner],
        u=0.5 * (u0 + u1),
        requested=b.requested,
        used=b.used,
        turn=b.turn,
        u_start=u0,
        u_end=u1,
        zone=b.zone,
    )


def fit_report(curve, layout, merged, cls, params, fit_tol, trials: int) -> FitReport:
    """Deviations, strays and the record lists of a fitted program."""
    blends = blend_records(layout, merged.numbers)
    idx = np.flatnonzero(~layout.dropped)
    q, numbers = merged.points, merged.numbers
    a, b = q[idx[:-1]], q[idx[1:]]
    skip = np.stack([blends.u_start, blends.u_end], axis=1)
    dev_all, dev_out = span_deviations(curve, params[idx[:-1]], params[idx[1:]], a, b, skip)
    seg = np.linalg.norm(b - a, axis=1)
    stray = np.flatnonzero(dev_out > np.maximum(STRAY_FRACTION * seg, STRAY_ABSOLUTE))
    strays = tuple(
        Stray(
            first=int(numbers[idx[i]]), last=int(numbers[idx[i + 1]]), deviation=float(dev_out[i])
        )
        for i in stray
    )
    waypoint_dev = 0.0
    if fit_tol is not None:
        fitted = np.flatnonzero(~layout.dropped & (cls.kind != BLEND))
        off = q[fitted] - curve(params[fitted])
        waypoint_dev = float(np.sqrt(np.max(np.einsum("ij,ij->i", off, off))))
    at = np.flatnonzero(cls.kind == STOP)[1:-1]
    stops = FitStops(
        waypoint=numbers[at],
        u=params[at],
        dwell=np.nan_to_num(merged.dwell[at], nan=0.0),
        reason=np.array(STOP_REASONS)[cls.reason[at]],
    )
    return FitReport(
        polyline_deviation=float(dev_all.max()),
        waypoint_deviation=waypoint_dev,
        n_control_points=len(curve.control_points),
        merged=merged.merged,
        stops=stops,
        blends=blends,
        reversals=cls.reversals,
        strays=strays,
        approximating=fit_tol is not None,
        trials=trials,
    )
