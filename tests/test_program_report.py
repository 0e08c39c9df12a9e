"""What the fit of a taught program reports: polyline deviation, strays, option errors."""

from __future__ import annotations

import numpy as np
import pytest
from program_helpers import MM, fit, taught_points
from scipy.optimize import minimize_scalar

from nurbscli.curve import (
    FitOptions,
    Merged,
    Stray,
    TaughtProgram,
    fit_program,
    fit_waypoints,
    segment_distances,
    span_deviations,
    split_spans,
)
from nurbscli.errors import InputError


def reference_span_max(curve, u0, u1, a, b):
    """Dense sampling, then a bounded scalar polish of the best sample."""
    u = np.linspace(u0, u1, 20001)
    n = len(u)
    d = segment_distances(curve(u), np.repeat(a[None], n, 0), np.repeat(b[None], n, 0))
    k = int(np.argmax(d))

    def neg(x):
        return -segment_distances(curve([x]), a[None], b[None])[0]

    res = minimize_scalar(
        neg,
        bounds=(u[max(k - 1, 0)], u[min(k + 1, n - 1)]),
        method="bounded",
        options={"xatol": 1e-14},
    )
    return max(d.max(), -res.fun)


def test_span_deviation_is_the_true_maximum():
    q = taught_points(21, 30)
    plain = fit_waypoints(q)
    u = plain.params
    dev, _ = span_deviations(plain.curve, u[:-1], u[1:], q[:-1], q[1:])
    ref = np.array(
        [reference_span_max(plain.curve, u[k], u[k + 1], q[k], q[k + 1]) for k in range(len(q) - 1)]
    )
    np.testing.assert_allclose(dev, ref, rtol=1e-9, atol=0)


def test_span_deviation_across_knots_and_beyond_segment_ends():
    rng = np.random.default_rng(22)
    plain = fit_waypoints(taught_points(23, 20))
    u0 = np.sort(rng.uniform(0, 1, 12))
    u1 = np.minimum(u0 + rng.uniform(0.01, 0.4, 12), 1.0)
    a, b = rng.normal(size=(12, 3)) * 0.1 + 0.4, rng.normal(size=(12, 3)) * 0.1 + 0.4
    span, s0, s1, starts = split_spans(plain.curve, u0, u1)
    assert np.all(np.diff(span) >= 0) and np.all(s1 >= s0)
    dev, _ = span_deviations(plain.curve, u0, u1, a, b)
    ref = np.array([reference_span_max(plain.curve, u0[k], u1[k], a[k], b[k]) for k in range(12)])
    np.testing.assert_allclose(dev, ref, rtol=1e-9, atol=0)


def test_straying_spans_are_reported_in_the_taught_numbering():
    # a smooth curve forced through a sharp zigzag strays; point 2 is taught twice
    pts = (
        np.array([[0, 0, 0], [40, 0, 0], [40.0001, 0, 0], [45, 30, 0], [50, 0, 0], [90, 0, 0]]) * MM
    )
    result = fit(pts)
    warnings = result.report.warnings
    assert warnings[0] == Merged(waypoint=3, into=2, distance=pytest.approx(1e-7, rel=1e-6))
    strays = [w for w in warnings if isinstance(w, Stray)]
    assert strays and strays == list(result.report.strays)
    q, u, numbers = result.waypoints, result.params, result.waypoint_numbers
    dev, _ = span_deviations(result.curve, u[:-1], u[1:], q[:-1], q[1:])
    seg = np.linalg.norm(np.diff(q, axis=0), axis=1)
    expect = [
        (numbers[k], numbers[k + 1])
        for k in range(len(q) - 1)
        if dev[k] > max(0.1 * seg[k], 1 * MM)
    ]
    assert [(s.first, s.last) for s in strays] == expect
    assert (1, 2) in expect or (2, 4) in expect  # numbers skip the merged point 3
    assert result.report.polyline_deviation == pytest.approx(dev.max(), rel=1e-15)


def test_straight_program_has_zero_deviation():
    q = np.linspace([0.1, 0.2, 0.3], [0.5, 0.1, 0.3], 7)
    q[3] = q[2] + 0.3 * (q[4] - q[2])  # uneven spacing along the line
    result = fit(q)
    assert result.report.polyline_deviation <= 1e-15
    assert result.report.waypoint_deviation == 0.0 and result.report.n_control_points == 9


@pytest.mark.parametrize(
    ("kwargs", "field", "text"),
    [
        ({"corners": "round"}, "corners", "not a corner mode"),
        ({"fit_tol": -1.0}, "fit_tol", "--fit-tol"),
        ({"fit_tol": float("nan")}, "fit_tol", "--fit-tol"),
        ({"blend": 0.0}, "blend", "--blend"),
        ({"corner_angle": 4.0}, "corner_angle", "--corner-angle is 229.183 deg"),
        ({"param": "foley"}, "param", "parametrization"),
        ({"end": "clamped"}, "end", "end condition"),
        ({"start_tangent": [1, 0, 0]}, "start_tangent", "--end tangent"),
        ({"end": "tangent", "start_tangent": [0, 0, 0]}, "start_tangent", "zero vector"),
    ],
)
def test_option_errors_name_their_field(kwargs, field, text):
    program = TaughtProgram(points=taught_points(24, 6))
    with pytest.raises(InputError) as err:
        fit_program(program, FitOptions(**kwargs))
    assert err.value.field == field and text in str(err.value) and err.value.expected
