"""The quintic Hermite piece: one implementation for the s -> u map and the joint splines.

On an interval of length h with the variable t = (x - x0)/h in [0, 1], the
quintic with end values y0, y1, slopes d0, d1 and second derivatives c0, c1
(per unit x) is, in power form,
y(t) = y0 + v0 t + a0/2 t^2 + k3 t^3 + k4 t^4 + k5 t^5 with v = h d, a = h^2 c.
"""

from __future__ import annotations

import numpy as np


def quintic_coefficients(y0, y1, d0, d1, c0, c1, h) -> tuple[np.ndarray, ...]:
    """Power-form coefficients (k0..k5) of the quintic Hermite piece(s), in t = (x - x0)/h.

    Parameters
    ----------
    y0, y1, d0, d1, c0, c1 : arrays (broadcast together)
        End values, slopes and second derivatives per unit x.
    h : array, the interval lengths.
    """
    rise = y1 - y0
    v0, v1 = h * d0, h * d1
    a0, a1 = h * h * c0, h * h * c1
    return (
        y0,
        v0,
        0.5 * a0,
        10.0 * rise - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
        -15.0 * rise + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
        6.0 * rise - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1,
    )


def horner5(k: tuple[np.ndarray, ...], t: np.ndarray) -> np.ndarray:
    """sum_i k_i t^i for the six coefficients of :func:`quintic_coefficients`."""
    k0, k1, k2, k3, k4, k5 = k
    return k0 + t * (k1 + t * (k2 + t * (k3 + t * (k4 + t * k5))))
