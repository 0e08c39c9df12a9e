"""Helpers of the taught-program tests: sample paths, a fit shorthand, exact references."""

from __future__ import annotations

import numpy as np

from nurbscli.curve import FitOptions, TaughtProgram, classify, fit_program, merge_near_duplicates

MM = 1e-3

RECTANGLE = np.array([[0, 0, 0], [100, 0, 0], [100, 200, 0], [0, 200, 0], [0, 0, 0]]) * MM
"""A 100 x 200 mm rectangle taught by its corners, the first repeated at the end."""

VERTICAL = np.array([[450, 0, 220], [450, 0, 180], [450, 0, 160], [450, 0, 200.0]]) * MM
"""Down from 220 to 160 mm and back up to 200 mm: a reversal at waypoint 3."""

ATTRIBUTES = ("stop", "blend", "dwell", "feed")


def _split(kwargs):
    """Per-point attributes (sequences) from program options (scalars: ``blend=1e-3``)."""
    attrs = {k: kwargs.pop(k) for k in ATTRIBUTES if k in kwargs and np.ndim(kwargs[k]) == 1}
    return attrs, kwargs


def fit(points, **kwargs):
    """fit_program on ``points`` with attributes (stop=[...], blend=[...]) and options."""
    attrs, options = _split(kwargs)
    return fit_program(TaughtProgram(points=points, **attrs), FitOptions(**options))


def kinds(points, **kwargs):
    """The SMOOTH/STOP/BLEND kind of each kept waypoint, as the fit classifies them."""
    attrs, kwargs = _split(kwargs)
    options = FitOptions(**kwargs).checked()
    merged = merge_near_duplicates(TaughtProgram(points=points, **attrs))
    return classify(
        merged,
        corners=options.corners,
        blend=options.blend,
        corner_angle=options.corner_angle,
        fit_tol=options.fit_tol,
    ).kind.tolist()


def taught_points(seed: int, m: int = 9) -> np.ndarray:
    """A wandering path in mm-sized steps, in metres."""
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.02, 0.3, size=(m - 1, 1)) * rng.normal(size=(m - 1, 3))
    start = np.array([0.4, -0.1, 0.3])
    return np.vstack([start, start + np.cumsum(steps, axis=0)])


def rectangle_distance(p: np.ndarray) -> np.ndarray:
    """Distance of points (N, 3) from the rectangle's boundary (N,) [m]."""
    x, y, z = p.T
    w, h = 100 * MM, 200 * MM
    dx = np.maximum(np.maximum(-x, x - w), 0.0)
    dy = np.maximum(np.maximum(-y, y - h), 0.0)
    inside = (dx == 0) & (dy == 0)
    to_edge = np.minimum(np.minimum(x, w - x), np.minimum(y, h - y))
    planar = np.where(inside, to_edge, np.hypot(dx, dy))
    return np.hypot(planar, z)


def noisy_curve(seed, m, sigma=10e-6, clip=30e-6, scale=1.0):
    """m points on a smooth 3-D curve ~2.8 m long (times ``scale``), with
    Gaussian noise of ``sigma`` per coordinate, its norm clipped at ``clip``."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, m)
    curve = scale * np.stack(
        [0.4 + 1.2 * np.cos(3 * t), 0.8 * np.sin(2 * t), 0.3 * t + 0.1 * np.sin(7 * t)], axis=1
    )
    noise = rng.normal(scale=sigma, size=(m, 3))
    norm = np.linalg.norm(noise, axis=1, keepdims=True)
    return curve + noise * np.minimum(1.0, clip / norm)


def seam(n=11, step=20 * MM):
    """A straight weld seam along x, one point every ``step``."""
    x = np.arange(n) * step
    return np.stack([0.4 + x, np.full(n, -0.1), np.full(n, 0.25)], axis=1)
