"""NurbsCurve against exact geometry, an independent Cox-de Boor evaluation,
finite differences and scipy's adaptive quadrature."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import BSpline

from nurbscli.curve import NurbsCurve, gauss_legendre
from nurbscli.errors import InputError

SQ2 = np.sqrt(2.0) / 2.0


def quarter_circle(r: float, center=(0.0, 0.0, 0.0)) -> NurbsCurve:
    c = np.asarray(center, dtype=float)
    return NurbsCurve(
        degree=2,
        knots=[0, 0, 0, 1, 1, 1],
        control_points=np.array([[r, 0, 0], [r, r, 0], [0, r, 0]]) + c,
        weights=[1.0, SQ2, 1.0],
    )


def rational_cubic() -> NurbsCurve:
    """A 3-D cubic with interior knots (one of them double) and weights far from 1."""
    rng = np.random.default_rng(20240611)
    knots = np.array([0, 0, 0, 0, 0.25, 0.5, 0.5, 0.8, 1, 1, 1, 1], dtype=float)
    cps = rng.uniform(-1.0, 1.0, size=(8, 3))
    weights = rng.uniform(0.3, 3.0, size=8)
    return NurbsCurve(degree=3, knots=knots, control_points=cps, weights=weights)


def cox_de_boor(knots: np.ndarray, p: int, u: float) -> np.ndarray:
    """All degree-p basis values at u by the textbook recursion (NURBS Book eq. 2.5)."""
    t = np.asarray(knots, dtype=float)
    n = len(t) - p - 1
    last = np.flatnonzero(t < t[-1])[-1]  # the last non-empty span closes at the right end
    basis = np.array(
        [
            1.0 if (t[i] <= u < t[i + 1]) or (i == last and u == t[-1]) else 0.0
            for i in range(len(t) - 1)
        ]
    )
    for k in range(1, p + 1):
        nxt = np.zeros(len(t) - 1 - k)
        for i in range(len(nxt)):
            left = (u - t[i]) / (t[i + k] - t[i]) * basis[i] if t[i + k] > t[i] else 0.0
            right = (
                (t[i + k + 1] - u) / (t[i + k + 1] - t[i + 1]) * basis[i + 1]
                if t[i + k + 1] > t[i + 1]
                else 0.0
            )
            nxt[i] = left + right
        basis = nxt
    assert len(basis) == n
    return basis


# -- exact geometry -----------------------------------------------------------
@pytest.mark.parametrize("r", [1.0, 0.05, 431.8])
def test_quarter_circle_is_exact(r):
    c = quarter_circle(r, center=(0.3, -0.2, 1.5))
    u = np.linspace(0.0, 1.0, 257)
    pts = c(u)
    radius = np.linalg.norm(pts - [0.3, -0.2, 1.5], axis=1)
    np.testing.assert_allclose(radius, r, rtol=1e-14)
    np.testing.assert_allclose(pts[:, 2], 1.5, rtol=1e-15)
    np.testing.assert_allclose(c.curvature(u), 1.0 / r, rtol=1e-12)
    np.testing.assert_allclose(c.radius_of_curvature(u), r, rtol=1e-12)
    assert c.length == pytest.approx(np.pi * r / 2, rel=1e-13)
    # The arc length to C(u) is r times the swept angle.
    angle = np.arctan2(pts[:, 1] - (-0.2), pts[:, 0] - 0.3)
    np.testing.assert_allclose(c.arc_length(u), r * angle, rtol=1e-12, atol=1e-14 * r)
    assert c.is_rational
    assert c.domain == (0.0, 1.0)


def test_quarter_circle_derivative_identities():
    # |C|^2 = r^2 differentiated once, twice and three times: exact relations
    # between the derivatives that no finite difference is needed for.
    r = 2.5
    c = quarter_circle(r)
    u = np.linspace(0.0, 1.0, 101)
    p0, p1, p2, p3 = c.derivatives(u, 3)
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    scale = np.linalg.norm(p1, axis=1).max() ** 2
    np.testing.assert_allclose(dot(p0, p1) / scale, 0.0, atol=1e-14)
    np.testing.assert_allclose((dot(p0, p2) + dot(p1, p1)) / scale, 0.0, atol=1e-13)
    np.testing.assert_allclose((dot(p0, p3) + 3 * dot(p1, p2)) / scale, 0.0, atol=1e-12)
    # The rational parametrization's end speeds: |C'(0)| = |C'(1)| = 2 w1 r / w0 = sqrt(2) r.
    np.testing.assert_allclose(np.linalg.norm(p1[[0, -1]], axis=1), np.sqrt(2) * r, rtol=1e-14)


@pytest.mark.floor
def test_straight_line_has_zero_curvature():
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=3), rng.normal(size=3)
    # A cubic with collinear, unevenly spaced control points: a line with varying speed.
    cps = a + np.array([0.0, 0.1, 0.7, 1.0])[:, None] * (b - a)
    c = NurbsCurve(degree=3, knots=[0, 0, 0, 0, 1, 1, 1, 1], control_points=cps, weights=np.ones(4))
    u = np.linspace(0, 1, 51)
    np.testing.assert_allclose(c.curvature(u), 0.0, atol=1e-12)
    rho = c.radius_of_curvature(u)
    assert np.all(rho > 1e10)  # inf, or round-off of a cross product of parallel vectors
    line = NurbsCurve(degree=1, knots=[0, 0, 1, 1], control_points=[a, b], weights=[1, 1])
    np.testing.assert_array_equal(line.curvature(u), 0.0)
    assert np.all(np.isinf(line.radius_of_curvature(u)))
    assert line.length == pytest.approx(np.linalg.norm(b - a), rel=1e-14)
    assert not line.is_rational


def test_evaluation_matches_cox_de_boor():
    c = rational_cubic()
    rng = np.random.default_rng(11)
    u = np.concatenate([[0.0, 0.25, 0.5, 0.8, 1.0], rng.uniform(0, 1, 40)])
    got = c(u)
    for ui, gi in zip(u, got, strict=True):
        n = cox_de_boor(c.knots, 3, ui)
        rw = n * c.weights
        ref = rw @ c.control_points / rw.sum()
        np.testing.assert_allclose(gi, ref, rtol=0, atol=1e-14)


def test_unit_weights_equal_plain_bspline_and_weights_scale_invariantly():
    c = rational_cubic()
    u = np.linspace(0, 1, 77)
    plain = NurbsCurve(degree=3, knots=c.knots, control_points=c.control_points, weights=np.ones(8))
    ref = BSpline(c.knots, c.control_points, 3)(u)
    np.testing.assert_allclose(plain(u), ref, rtol=0, atol=1e-15)
    scaled = NurbsCurve(
        degree=3, knots=c.knots, control_points=c.control_points, weights=c.weights * 37.0
    )
    for a, b in zip(c.derivatives(u, 3), scaled.derivatives(u, 3), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(a).max())


# -- derivatives against finite differences ------------------------------------
def test_derivatives_against_finite_differences():
    c = rational_cubic()
    rng = np.random.default_rng(3)
    breaks = np.array([0.25, 0.5, 0.8])
    u = rng.uniform(0.02, 0.98, 200)
    u = u[np.min(np.abs(u[:, None] - breaks), axis=1) > 0.02][:40]  # C''' jumps at the knots
    assert len(u) >= 20
    h = 1e-3
    f = lambda x: c(x)  # noqa: E731
    d1 = (-f(u + 2 * h) + 8 * f(u + h) - 8 * f(u - h) + f(u - 2 * h)) / (12 * h)
    d2 = (-f(u + 2 * h) + 16 * f(u + h) - 30 * f(u) + 16 * f(u - h) - f(u - 2 * h)) / (12 * h**2)
    h3 = 4e-3
    d3 = (
        -f(u + 3 * h3)
        + 8 * f(u + 2 * h3)
        - 13 * f(u + h3)
        + 13 * f(u - h3)
        - 8 * f(u - 2 * h3)
        + f(u - 3 * h3)
    ) / (8 * h3**3)
    got = c.derivatives(u, 3)
    np.testing.assert_allclose(got[0], c(u), rtol=0, atol=0)
    for k, (fd, tol) in enumerate([(d1, 1e-8), (d2, 1e-5), (d3, 1e-3)], start=1):
        scale = np.abs(got[k]).max()
        np.testing.assert_allclose(got[k], fd, rtol=0, atol=tol * scale, err_msg=f"order {k}")


def test_derivative_orders_and_shapes():
    c = rational_cubic()
    assert len(c.derivatives(0.3, 0)) == 1
    out = c.derivatives([0.1, 0.2], 3)
    assert len(out) == 4 and all(o.shape == (2, 3) for o in out)
    assert c(0.5).shape == (1, 3)
    with pytest.raises(ValueError):
        c.derivatives([0.1], 4)
    # Outside the domain, parameters are clipped to it.
    np.testing.assert_array_equal(c([-1.0, 2.0]), c([0.0, 1.0]))


def test_curvature_against_frenet_formula_by_finite_differences():
    c = rational_cubic()
    u = np.array([0.1, 0.37, 0.62, 0.9])
    h = 1e-4
    d1 = (c(u + h) - c(u - h)) / (2 * h)
    d2 = (c(u + h) - 2 * c(u) + c(u - h)) / h**2
    ref = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    np.testing.assert_allclose(c.curvature(u), ref, rtol=1e-5)
    np.testing.assert_allclose(c.speed(u), np.linalg.norm(d1, axis=1), rtol=1e-6)


# -- arc length --------------------------------------------------------------------
def test_arc_length_against_quad():
    c = rational_cubic()
    speed = lambda x: float(c.speed([x])[0])  # noqa: E731
    for x in [0.0, 0.13, 0.25, 0.5, 0.61, 0.99, 1.0]:
        ref, err = quad(
            speed, 0.0, x, points=[0.25, 0.5, 0.8], epsabs=1e-14, epsrel=1e-13, limit=200
        )
        assert err < 1e-11
        assert c.arc_length([x])[0] == pytest.approx(ref, rel=1e-11, abs=1e-13)
    assert c.length == pytest.approx(
        quad(speed, 0, 1, points=[0.25, 0.5, 0.8], epsabs=1e-14, epsrel=1e-13, limit=200)[0],
        rel=1e-11,
    )


def test_arc_length_inverse_round_trip():
    for c in (rational_cubic(), quarter_circle(0.7)):
        rng = np.random.default_rng(5)
        u = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 300)]))
        s = c.arc_length(u)
        assert np.all(np.diff(s) >= 0)
        assert s[0] == 0.0 and s[-1] == pytest.approx(c.length, rel=1e-15)
        np.testing.assert_allclose(c.param_at_length(s), u, rtol=0, atol=1e-12)
        # ... and the other way round, from lengths.
        ss = np.linspace(0, c.length, 101)
        np.testing.assert_allclose(
            c.arc_length(c.param_at_length(ss)), ss, rtol=0, atol=1e-12 * c.length
        )


def test_param_at_length_clips_to_the_domain():
    c = quarter_circle(1.0)
    np.testing.assert_array_equal(
        c.param_at_length([-1.0, 0.0, c.length, 10.0]), [0.0, 0.0, 1.0, 1.0]
    )


def test_gauss_legendre_is_exact_for_degree_15():
    x, w = gauss_legendre(8)
    assert w.sum() == pytest.approx(1.0, rel=1e-15)
    assert np.all((x > 0) & (x < 1))
    for k in range(16):
        assert w @ x**k == pytest.approx(1.0 / (k + 1), rel=1e-13)


# -- validation (the curve file loader relies on it) ----------------------------------
GOOD = dict(
    degree=2,
    knots=[0, 0, 0, 1, 1, 1],
    control_points=[[1, 0, 0], [1, 1, 0], [0, 1, 0]],
    weights=[1, 0.5, 1],
)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"degree": 0}, "degree"),
        ({"degree": True}, "degree"),
        ({"degree": 2.0}, "degree"),
        ({"knots": [0, 0, 0, 1, 1]}, "knots"),
        ({"knots": [0, 0, 0.5, 0.2, 1, 1]}, "non-decreasing"),
        ({"knots": [1, 1, 1, 1, 1, 1]}, "empty domain"),
        ({"knots": [0, 0, 0, np.nan, 1, 1]}, "not finite"),
        ({"weights": [1, 0, 1]}, "weights"),
        ({"weights": [1, -0.5, 1]}, "weights"),
        ({"weights": [1, 1]}, "weights"),
        ({"control_points": [[1, 0], [1, 1], [0, 1]]}, "columns"),
        ({"control_points": [[1, 0, 0], [1, 1, 0]], "weights": [1, 1]}, "control points"),
        ({"control_points": [[1, 0, 0], [1, np.inf, 0], [0, 1, 0]]}, r"control_points\[1\]"),
        ({"control_points": [[1, 0, 0], [1, "a", 0], [0, 1, 0]]}, "numeric"),
    ],
)
def test_invalid_curves_are_input_errors(change, match):
    with pytest.raises(InputError, match=match):
        NurbsCurve(**{**GOOD, **change})


def test_interior_knot_multiplicity_above_degree_is_rejected():
    with pytest.raises(InputError, match="repeats"):
        NurbsCurve(
            degree=1,
            knots=[0, 0, 0.5, 0.5, 1, 1],
            control_points=np.zeros((4, 3)) + np.arange(4)[:, None],
            weights=np.ones(4),
        )


def test_curve_arrays_are_read_only_copies():
    cps = np.array(GOOD["control_points"], dtype=float)
    c = NurbsCurve(**{**GOOD, "control_points": cps})
    cps[0, 0] = 99.0
    assert c.control_points[0, 0] == 1.0
    with pytest.raises(ValueError):
        c.control_points[0, 0] = 5.0
    with pytest.raises(ValueError):
        c.knots[0] = 5.0
