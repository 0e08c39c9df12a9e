"""Shared references for the interpolation tests: exact curves, random taught
paths, and independent (brute-force) measures of what the servo sees.

Nothing here calls the code under test except to evaluate the curve itself.
"""

from __future__ import annotations

import numpy as np

from nurbscli.curve import NurbsCurve, fit_waypoints, gauss_arc_lengths

T = 2e-3  # the paper's servo period [s]
TOL = 2e-6  # the paper's chord tolerance [m]
VMAX = 0.5  # [m/s]
AMAX = 5.0  # [m/s^2]
JMAX = 200.0  # [m/s^3]
SLACK = 1.01  # the contract's 1 % on finite differences


def circle_curve(radius: float, center=(0.0, 0.0, 0.0)) -> NurbsCurve:
    """The exact circle as a rational quadratic NURBS (9 control points)."""
    w = np.sqrt(2.0) / 2.0
    square = np.array(
        [[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float
    )
    cps = np.hstack([square * radius, np.zeros((9, 1))]) + np.asarray(center, float)
    return NurbsCurve(
        degree=2,
        knots=np.array([0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], float),
        control_points=cps,
        weights=np.array([1, w, 1, w, 1, w, 1, w, 1], float),
    )


def line_fit(length: float, start=(0.1, -0.2, 0.3), direction=(1.0, 2.0, 2.0)):
    """A straight line of the given length: the degree-1 two-point fit."""
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    a = np.asarray(start, float)
    return fit_waypoints(np.vstack([a, a + length * d]))


def random_waypoints(seed: int, m: int, max_turn_deg: float | None = None) -> np.ndarray:
    """m taught points in 2-15 cm steps from np.random.default_rng(seed), in metres.

    With ``max_turn_deg`` the direction between consecutive steps turns by at
    most that angle (no near-reversals, hence no near-cusps in the fit).
    """
    rng = np.random.default_rng(seed)
    pts = [np.zeros(3)]
    prev = None
    while len(pts) < m:
        step = rng.uniform(0.02, 0.15) * rng.normal(size=3)
        n = np.linalg.norm(step)
        if n < 5e-3:
            continue
        if max_turn_deg is not None and prev is not None:
            cos = step @ prev / (n * np.linalg.norm(prev))
            if cos < np.cos(np.radians(max_turn_deg)):
                continue
        pts.append(pts[-1] + step)
        prev = step
    return np.array(pts)


def true_chord_errors(curve: NurbsCurve, u: np.ndarray, samples: int = 33) -> np.ndarray:
    """Brute-force chord error of each segment [u_{k-1}, u_k], (N,) with 0 first.

    The arc is sampled at ``samples`` parameters per segment; the largest
    distance to the chord's line is refined by the parabola through the
    best sample and its neighbours (exact for the near-parabolic bump).
    """
    u = np.asarray(u, float)
    ua, ub = u[:-1], u[1:]
    frac = np.linspace(0.0, 1.0, samples)
    uu = ua[:, None] + (ub - ua)[:, None] * frac
    p0, p1 = curve(ua), curve(ub)
    chord = p1 - p0
    e = chord / np.maximum(np.linalg.norm(chord, axis=1), 1e-300)[:, None]

    def dist(par):
        pts = curve(par.ravel()).reshape(par.shape + (3,))
        r = pts - p0[:, None, :]
        n = r - np.einsum("kij,kj->ki", r, e)[:, :, None] * e[:, None, :]
        return np.linalg.norm(n, axis=2)

    d = dist(uu)
    k = np.clip(np.argmax(d, axis=1), 1, samples - 2)
    rows = np.arange(len(ua))
    y0, y1, y2 = d[rows, k - 1], d[rows, k], d[rows, k + 1]
    denom = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(denom < 0, 0.5 * (y0 - y2) / denom, 0.0)
    shift = np.clip(shift, -1.0, 1.0)
    h = frac[1] - frac[0]
    u_best = ua + (ub - ua) * (frac[k] + shift * h)
    refined = dist(u_best[:, None])[:, 0]
    return np.concatenate([[0.0], np.maximum(d.max(axis=1), refined)])


def fine_arc_lengths(curve: NurbsCurve, u: np.ndarray, pieces: int = 4) -> np.ndarray:
    """Arc length of each segment, (N-1,): composite Gauss-Legendre (pieces x 8
    nodes) between the segment ends and every knot inside a segment (|C'| is
    only piecewise smooth)."""
    u = np.asarray(u, float)
    cuts = np.union1d(u, curve.breakpoints)
    frac = np.linspace(0.0, 1.0, pieces + 1)
    sub = cuts[:-1, None] + np.diff(cuts)[:, None] * frac
    parts = gauss_arc_lengths(curve, sub[:, :-1].ravel(), sub[:, 1:].ravel(), nodes=8)
    total = np.concatenate([[0.0], np.cumsum(parts.reshape(len(cuts) - 1, pieces).sum(axis=1))])
    at = np.searchsorted(cuts, u)
    return total[at[1:]] - total[at[:-1]]


def servo_fd(sp, period: float) -> dict:
    """Finite differences of the samples: max speed, |acceleration| and jerk."""
    x = sp.xyz
    return {
        "speed": float(np.linalg.norm(np.diff(x, axis=0), axis=1).max() / period),
        "accel": float(np.linalg.norm(np.diff(x, 2, axis=0), axis=1).max(initial=0.0) / period**2),
        "jerk": float(np.abs(np.diff(sp.s, 3)).max(initial=0.0) / period**3),
    }


def check_lookahead_contract(
    sp, curve: NurbsCurve, limits, end_point=None, *, fluctuation: bool = True
) -> None:
    """Every per-sample guarantee of the look-ahead interpolator (asserts)."""
    n = sp.count
    T_ = limits.period
    # period lock: t == k*T exactly, first row at the start, last row exactly the end
    np.testing.assert_array_equal(sp.t, np.arange(n) * T_)
    assert sp.u[0] == curve.domain[0] and sp.s[0] == 0.0
    assert sp.u[-1] == curve.domain[1]
    np.testing.assert_array_equal(sp.xyz[-1], curve(np.array([curve.domain[1]]))[0])
    np.testing.assert_array_equal(sp.xyz[0], curve(np.array([curve.domain[0]]))[0])
    if end_point is not None:
        np.testing.assert_allclose(sp.xyz[-1], end_point, rtol=0, atol=1e-12)
    length = float(fine_arc_lengths(curve, np.linspace(*curve.domain, 4097)).sum())
    assert abs(sp.s[-1] - length) <= 1e-9 * max(length, 1.0), (sp.s[-1], length)
    # monotone
    assert np.all(np.diff(sp.u) >= 0), "u not monotone"
    assert np.all(np.diff(sp.s) >= 0), "s not monotone"
    # TRUE chord error <= tol: the reported column and a brute-force reference
    assert sp.chord_error[0] == 0.0
    assert sp.chord_error.max() <= limits.tol
    ref = true_chord_errors(curve, sp.u)
    assert ref.max() <= limits.tol * (1 + 1e-6), f"brute-force chord error {ref.max():.6g} > tol"
    np.testing.assert_allclose(sp.chord_error, ref, rtol=2e-3, atol=1e-3 * limits.tol)
    # finite differences within 1 % of the limits
    fd = servo_fd(sp, T_)
    assert fd["speed"] <= SLACK * limits.vmax, fd
    if limits.amax is not None:
        assert fd["accel"] <= SLACK * limits.amax, fd
        # at rest at both ends
        assert sp.feed[0] == 0.0
        assert abs(sp.feed[-1]) <= 1e-9 * limits.vmax
    if limits.jmax is not None:
        assert fd["jerk"] <= SLACK * limits.jmax, fd
        assert abs(sp.accel[0]) <= 1e-9 * limits.amax and abs(sp.accel[-1]) <= 1e-9 * limits.amax
    if fluctuation:
        check_fluctuation(sp, curve, limits)


def check_fluctuation(sp, curve: NurbsCurve, limits, bound_rel: float = 1e-6) -> None:
    """|arc_k - ds_k| <= 1e-6*max(ds_k, vmax*T): the servo's real advance is the scheduled one."""
    T_ = limits.period
    ds = np.diff(sp.s)
    arc = fine_arc_lengths(curve, sp.u)
    bound = bound_rel * np.maximum(ds, limits.vmax * T_)
    worst = float(np.max(np.abs(arc - ds) / np.maximum(ds, limits.vmax * T_)))
    assert np.all(np.abs(arc - ds) <= bound), f"feed fluctuation {worst:.3g} > {bound_rel:g}"
