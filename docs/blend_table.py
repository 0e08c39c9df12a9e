"""Offline design of the corner blend: the table it prints is BLEND_TABLE of
nurbscli/curve/corner_blend.py (this script is not imported by nurbscli).

Computes, for each turn angle theta on a grid, the control-point spacing of
the 6-point clamped cubic blend with uniform knots [0,0,0,0,1/3,2/3,1,1,1,1]:

    A = P - a d1, A1 = P - a r1 d1, A2 = P - a r2 d1,
    B2 = P + a r2 d2, B1 = P + a r1 d2, B = P + a d2,

minimizing the largest curvature at a given closest approach delta
(kappa_max * delta is scale-free), and among the minimizers (a flat valley
in r1) the one with the smallest peak curvature rate |dkappa/ds| * delta^2.
It also prints the comparison figure (5-point design, 6-point designs with
other knots, the G1 circular-arc bound) that docs/fit_design.md quotes.

Run:  .venv/bin/python docs/blend_table.py [--figure]
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.interpolate import BSpline
from scipy.optimize import minimize_scalar

SAMPLES = np.linspace(0.0, 1.0, 4001)


def _basis(knots, n):
    eye = np.eye(n)
    spl = BSpline(knots, eye, 3)
    return [spl(SAMPLES, nu) for nu in range(4)]


def blend_stats(theta, dists, knots, basis=None):
    """(kappa_max*delta, a/delta, max|dkappa/ds|*delta^2, t of closest approach)."""
    d1 = np.array([1.0, 0.0])
    d2 = np.array([np.cos(theta), np.sin(theta)])
    pts = np.array([x * d2 if x > 0 else x * d1 for x in dists])
    b = basis or _basis(knots, len(dists))
    c0, c1, c2, c3 = (m @ pts for m in b)
    speed = np.hypot(c1[:, 0], c1[:, 1])
    cross = c1[:, 0] * c2[:, 1] - c1[:, 1] * c2[:, 0]
    kappa = np.abs(cross) / speed**3
    cross3 = c1[:, 0] * c3[:, 1] - c1[:, 1] * c3[:, 0]
    dot12 = np.einsum("ij,ij->i", c1, c2)
    rate = np.abs((cross3 / speed**3 - 3.0 * cross * dot12 / speed**5) / speed)
    dist = np.hypot(c0[:, 0], c0[:, 1])
    delta = dist.min()
    return kappa.max() * delta, 1.0 / delta, rate.max() * delta**2, SAMPLES[np.argmin(dist)]


KNOTS6 = np.array([0, 0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1, 1.0])


def six_point(theta, r1, r2, knots=KNOTS6, basis=None):
    return blend_stats(theta, [-1, -r1, -r2, r2, r1, 1], knots, basis)


def best_r2(theta, r1, knots=KNOTS6, basis=None):
    res = minimize_scalar(
        lambda r2: six_point(theta, r1, r2, knots, basis)[0],
        bounds=(0.01, r1 - 1e-4),
        method="bounded",
        options={"xatol": 1e-9},
    )
    return res.x, res.fun


def design(theta, knots=KNOTS6, slack=1e-4):
    """(r1, r2): least kappa*delta, then least curvature rate within `slack` of it."""
    basis = _basis(knots, 6)
    grid = np.arange(0.40, 0.995, 0.005)
    r2s, kds = np.array([best_r2(theta, r1, knots, basis) for r1 in grid]).T
    ok = kds <= kds.min() * (1 + slack)
    rates = np.array(
        [six_point(theta, r1, r2, knots, basis)[2] for r1, r2 in zip(grid, r2s, strict=True)]
    )
    rates[~ok] = np.inf
    j = int(np.argmin(rates))
    lo, hi = grid[max(j - 1, 0)], grid[min(j + 1, len(grid) - 1)]

    def objective(r1):
        r2, kd = best_r2(theta, r1, knots, basis)
        penalty = 0.0 if kd <= kds.min() * (1 + slack) else 1e6 * (kd / kds.min() - 1)
        return six_point(theta, r1, r2, knots, basis)[2] * (1 + penalty)

    r1 = minimize_scalar(objective, bounds=(lo, hi), method="bounded", options={"xatol": 1e-7}).x
    return r1, best_r2(theta, r1, knots, basis)[0]


def table():
    thetas = np.arange(0, 181, 5.0)
    thetas[0], thetas[-1] = 0.5, 179.0
    rows = []
    for deg in thetas:
        r1, r2 = design(np.radians(deg))
        rows.append((deg, r1, r2))
        print(f"    ({deg:6.2f}, {r1:.6f}, {r2:.6f}),", flush=True)
    return rows


def figure():
    k4 = np.array([0, 0, 0, 0, 0.25, 0.75, 1, 1, 1, 1.0])
    k5 = np.array([0, 0, 0, 0, 0.5, 1, 1, 1, 1.0])
    b5 = _basis(k5, 5)
    print(
        "| turn | G1 arc bound | 5-point [A,A',P,B',B] | 6-point, knots 1/3,2/3 (chosen) | 6-point, knots 1/4,3/4 |"
    )
    print("|---|---|---|---|---|")
    for deg in (10, 30, 45, 60, 90, 120, 135, 150, 170):
        th = np.radians(deg)
        half = (np.pi - th) / 2
        arc = (1 - np.sin(half)) / np.sin(half)
        five = min(
            (blend_stats(th, [-1, -r, 0, r, 1], k5, b5) for r in np.arange(0.3, 0.96, 0.05)),
            key=lambda s: (round(s[0], 6), s[2]),
        )
        r1, r2 = design(th)
        six = six_point(th, r1, r2)
        r1q, r2q = design(th, k4)
        sixq = six_point(th, r1q, r2q, k4)
        cells = [
            f"{s[0]:.4g} ({s[0] / arc:.3f}x), a={s[1]:.3g}d, rate {s[2]:.3g}"
            for s in (five, six, sixq)
        ]
        print(f"| {deg} deg | {arc:.4g} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    if "--figure" in sys.argv:
        figure()
    else:
        table()
