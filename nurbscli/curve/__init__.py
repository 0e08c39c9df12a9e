"""Curves: the NURBS model, the fit of waypoints, and the geometry of servo steps.

The contract of the package:

* :class:`NurbsCurve` (an immutable NURBS in 3-D, evaluated in bulk),
  :class:`Fit` (a curve with what it was fitted from), :func:`fit_waypoints`,
  :func:`waypoint_params`, :func:`clamped_knots`, :func:`bessel_end_tangents`;
* :func:`chord_errors` (the TRUE chord error of each servo step) and
  :func:`segment_arc_lengths` (the arc of each step);
* taught programs (spec sections 1, 2, 9): :class:`TaughtProgram` (validated
  waypoints and attributes), :class:`FitOptions`, :func:`fit_program` (a
  :class:`Fit` with its stops, feeds and :class:`FitReport`), the warning
  records :class:`Merged`, :class:`Reversal`, :class:`BlendReduced`,
  :class:`Stray` and the fit block's :class:`FitStop`, :class:`Blend`; the
  building blocks, each tested on its own: :func:`merge_near_duplicates`,
  :func:`classify`, :func:`turn_angles`, :func:`douglas_peucker`,
  :func:`merge_close_vertices`, :func:`segment_distances`,
  :func:`design_blends`, :func:`blend_shape`, :func:`closest_factor`,
  :func:`build_layout`, :func:`interpolate_layout`,
  :func:`approximate_layout`, :func:`approximation_knots`,
  :func:`least_squares_piece`, :func:`search_piece`,
  :func:`fixed_control_points`, :func:`span_deviations`,
  :func:`split_spans`, :func:`cubic_basis`, :func:`basis_values`,
  :func:`derivative_rows`;
* the tool's orientation along the path (issue 14): :class:`Frames`,
  :class:`SplineOrientation` (taught/fixed, a RotationSpline in arc
  length), :class:`TangentOrientation` (the rotation-minimizing frame by
  double reflection: :func:`rotation_minimizing`, :func:`step_maps`,
  :func:`prefix_products`, :func:`minimal_turn`), :func:`unit_derivatives`,
  and the quaternion conventions :func:`to_scipy`, :func:`from_scipy`,
  :func:`continuous_signs`, :func:`filled`;
* numerics shared by the planner and the IK: :func:`row_norms`,
  :func:`curvature_from_derivatives`, :func:`gauss_arc_lengths`,
  :func:`gauss_legendre`, :func:`interval_index`, :func:`right_index`,
  :func:`quintic_coefficients`, :func:`horner5`; and the offset maximization
  of a Hermite segment (:func:`hermite_offset_max`, :func:`critical_cubic`,
  :func:`two_maxima`), exposed for its tests.
"""

from nurbscli.curve.banded_fit import interpolate_layout
from nurbscli.curve.bspline_basis import basis_values, cubic_basis, derivative_rows
from nurbscli.curve.chord import chord_errors, segment_arc_lengths
from nurbscli.curve.corner_blend import (
    BLEND_KNOTS,
    BLEND_TABLE,
    blend_shape,
    closest_factor,
    design_blends,
)
from nurbscli.curve.douglas_peucker import douglas_peucker, merge_close_vertices, segment_distances
from nurbscli.curve.fit_layout import (
    G2_END,
    NATURAL_END,
    TANGENT_END,
    build_layout,
)
from nurbscli.curve.fit_records import (
    Blend,
    BlendReduced,
    FitReport,
    FitStop,
    Merged,
    Reversal,
    Stray,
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
from nurbscli.curve.hermite_offset import critical_cubic, hermite_offset_max, two_maxima
from nurbscli.curve.least_squares_fit import (
    approximate_layout,
    approximation_knots,
    fixed_control_points,
    least_squares_piece,
    search_piece,
)
from nurbscli.curve.lookup import interval_index, right_index
from nurbscli.curve.nurbs import (
    NurbsCurve,
    curvature_from_derivatives,
    gauss_arc_lengths,
    gauss_legendre,
    row_norms,
)
from nurbscli.curve.orientation_path import (
    Frames,
    SplineOrientation,
    TangentOrientation,
    unit_derivatives,
)
from nurbscli.curve.polyline_deviation import span_deviations, split_spans
from nurbscli.curve.program_fit import FitOptions, fit_program
from nurbscli.curve.program_preprocess import (
    BLEND,
    SMOOTH,
    STOP,
    classify,
    merge_near_duplicates,
    turn_angles,
)
from nurbscli.curve.rmf import minimal_turn, prefix_products, rotation_minimizing, step_maps
from nurbscli.curve.taught_orientation import continuous_signs, filled, from_scipy, to_scipy
from nurbscli.curve.taught_program import TaughtProgram

__all__ = [
    "Frames",
    "SplineOrientation",
    "TangentOrientation",
    "continuous_signs",
    "filled",
    "from_scipy",
    "minimal_turn",
    "prefix_products",
    "rotation_minimizing",
    "step_maps",
    "to_scipy",
    "unit_derivatives",
    "BLEND",
    "BLEND_KNOTS",
    "BLEND_TABLE",
    "Blend",
    "BlendReduced",
    "Fit",
    "FitOptions",
    "FitReport",
    "FitStop",
    "G2_END",
    "Merged",
    "NATURAL_END",
    "NurbsCurve",
    "Reversal",
    "SMOOTH",
    "STOP",
    "SegmentFeed",
    "Stop",
    "Stray",
    "TANGENT_END",
    "TaughtProgram",
    "approximate_layout",
    "approximation_knots",
    "basis_values",
    "bessel_end_tangents",
    "blend_shape",
    "build_layout",
    "chord_errors",
    "clamped_knots",
    "classify",
    "closest_factor",
    "critical_cubic",
    "cubic_basis",
    "curvature_from_derivatives",
    "derivative_rows",
    "design_blends",
    "douglas_peucker",
    "fit_program",
    "fit_waypoints",
    "fixed_control_points",
    "gauss_arc_lengths",
    "gauss_legendre",
    "hermite_offset_max",
    "horner5",
    "interpolate_layout",
    "interval_index",
    "least_squares_piece",
    "merge_close_vertices",
    "merge_near_duplicates",
    "quintic_coefficients",
    "right_index",
    "row_norms",
    "search_piece",
    "segment_arc_lengths",
    "segment_distances",
    "span_deviations",
    "split_spans",
    "turn_angles",
    "two_maxima",
    "waypoint_params",
]
