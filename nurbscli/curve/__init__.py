"""Curves: the NURBS model, the fit of waypoints, and the geometry of servo steps.

The contract of the package:

* :class:`NurbsCurve` (an immutable NURBS in 3-D, evaluated in bulk),
  :class:`Fit` (a curve with what it was fitted from), :func:`fit_waypoints`,
  :func:`waypoint_params`, :func:`clamped_knots`, :func:`bessel_end_tangents`;
* :func:`chord_errors` (the TRUE chord error of each servo step) and
  :func:`segment_arc_lengths` (the arc of each step);
* numerics shared by the planner and the IK: :func:`row_norms`,
  :func:`curvature_from_derivatives`, :func:`gauss_arc_lengths`,
  :func:`gauss_legendre`, :func:`interval_index`, :func:`right_index`,
  :func:`quintic_coefficients`, :func:`horner5`; and the offset maximization
  of a Hermite segment (:func:`hermite_offset_max`, :func:`critical_cubic`,
  :func:`two_maxima`), exposed for its tests.
"""

from nurbscli.curve.chord import (
    chord_errors,
    critical_cubic,
    hermite_offset_max,
    segment_arc_lengths,
    two_maxima,
)
from nurbscli.curve.fitting import (
    Fit,
    SegmentFeed,
    Stop,
    bessel_end_tangents,
    clamped_knots,
    fit_waypoints,
    waypoint_params,
)
from nurbscli.curve.hermite import horner5, quintic_coefficients
from nurbscli.curve.lookup import interval_index, right_index
from nurbscli.curve.nurbs import (
    NurbsCurve,
    curvature_from_derivatives,
    gauss_arc_lengths,
    gauss_legendre,
    row_norms,
)

__all__ = [
    "Fit",
    "NurbsCurve",
    "SegmentFeed",
    "Stop",
    "bessel_end_tangents",
    "chord_errors",
    "clamped_knots",
    "critical_cubic",
    "curvature_from_derivatives",
    "fit_waypoints",
    "gauss_arc_lengths",
    "gauss_legendre",
    "hermite_offset_max",
    "horner5",
    "interval_index",
    "quintic_coefficients",
    "right_index",
    "row_norms",
    "segment_arc_lengths",
    "two_maxima",
    "waypoint_params",
]
