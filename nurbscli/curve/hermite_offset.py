"""The largest normal offset of a cubic Hermite segment from its chord, in closed-form arithmetic.

On a polynomial curve a servo step inside one knot span IS the cubic
Hermite of its end points and end derivatives; its offset normal to the
chord is n(t) = t(1-t)[(1-t)A - tB], with A, B the end derivatives'
components normal to the chord (:func:`nurbscli.curve.chord_errors` uses it).
"""

from __future__ import annotations

import numpy as np

# Newton steps on the cubic whose root maximizes the offset |t(1-t)(A - t(A+B))|:
# the start is exact on a planar segment and off by the torsion's tiny share
# on a twisted one. Newton squares the error in t, and the offset's value
# errs by the square of that, so after one step of size h the value is
# within ~h^4 (relative); segments with h > HERMITE_CONVERGED (value error
# ~1e-16 at the bound) are redone from probes.
HERMITE_NEWTON_STEPS = 1
HERMITE_CONVERGED = 1e-4

# Starting points probed for the cubic offset's maximum on the few segments
# where it may have two local maxima on [0, 1] (S-shaped) or the direct
# Newton did not converge; 7 probes put Newton in the right basin (15 gave
# the same maxima on the test corpus).
HERMITE_PROBES = 7


def _offset_squared(t, a2, ag, g2):
    """|n(t)|^2 = t^2 (1-t)^2 (|A|^2 - 2t A.G + t^2 |G|^2), G = A + B."""
    return np.square(t * (1.0 - t)) * np.maximum(a2 - t * (2.0 * ag - t * g2), 0.0)


def critical_cubic(a2, ag, g2):
    """Coefficients (c0, c1, c2, c3) of p(t) = c0 - c1 t + c2 t^2 - c3 t^3.

    p is t(1-t)|n|^2 times the derivative of log|n|^2, halved: its roots in
    (0, 1) are the critical points of |n|, and p(0) >= 0 >= p(1).
    """
    return a2, 3.0 * ag + 2.0 * a2, 2.0 * g2 + 5.0 * ag, 3.0 * g2


def _newton_on_cubic(t, coeffs, steps: int):
    """Newton's method on p, kept inside (0, 1); returns t and the last step
    (inf where p does not fall there, as it must at a maximum of |n|)."""
    c0, c1, c2, c3 = coeffs
    step = np.zeros_like(t)
    for _ in range(steps):
        p = c0 - t * (c1 - t * (c2 - t * c3))
        dp = -c1 + t * (2.0 * c2 - t * (3.0 * c3))
        falls = dp < 0
        step = np.where(falls, p / np.where(falls, dp, -1.0), np.inf)
        t = np.clip(t - np.where(falls, step, 0.0), 1e-6, 1.0 - 1e-6)
    return t, step


def two_maxima(coeffs) -> np.ndarray:
    """Whether |n| has two local maxima on (0, 1), (K,) bool: p has three roots
    in [0, 1], i.e. both its turning points inside, the first below zero
    and the second above."""
    c0, c1, c2, c3 = coeffs
    disc = c2 * c2 - 3.0 * c1 * c3
    root = np.sqrt(np.maximum(disc, 0.0))
    # turning points: 3 c3 t^2 - 2 c2 t + c1 = 0, in the stable form
    qq = c2 + np.where(c2 >= 0, root, -root)
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = qq / (3.0 * c3)
        tb = c1 / qq
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        p_lo = c0 - lo * (c1 - lo * (c2 - lo * c3))
        p_hi = c0 - hi * (c1 - hi * (c2 - hi * c3))
        return (disc > 0) & (lo > 0) & (hi < 1) & (p_lo < 0) & (p_hi > 0)


def hermite_offset_max(a_vec: np.ndarray, b_vec: np.ndarray) -> np.ndarray:
    """max over t in [0, 1] of |n(t)|, n(t) = t(1-t)[(1-t)A - tB], (K,).

    * If A.B <= 0 (every segment that bends one way), log|n| is strictly
      concave on (0, 1): with r(t) = (1-t)A - tB, t|r'| <= |r| for t <= 1/2
      (and (1-t)|r'| <= |r| beyond), so (log|r|)'' <= |r'|^2/|r|^2 is below
      1/t^2 + 1/(1-t)^2. The one maximum is the root of the cubic p of
      :func:`critical_cubic` in (0, 1).
    * Newton's method on p starts from the extremum of n's component along
      its principal direction w (the longer of A - B and A + B), the cubic
      f(t) = t(1-t)[(1-t)a - tb] with a = A.w, b = B.w, extremal at
      t = a / (2a + b +- sqrt(a^2 + ab + b^2)): exact on a planar segment and
      off by the torsion's tiny share on a twisted one.
    * Segments where p has three roots (S-shaped, only possible when A.B > 0),
      or where Newton has not converged, are maximized from HERMITE_PROBES
      starting points instead.
    """
    a2r = np.einsum("ij,ij->i", a_vec, a_vec)
    b2r = np.einsum("ij,ij->i", b_vec, b_vec)
    abr = np.einsum("ij,ij->i", a_vec, b_vec)
    # normalize per segment: the offsets are tiny and their squares underflow
    scale2 = np.maximum(a2r, b2r)
    flat = scale2 <= 0
    inv2 = 1.0 / np.where(flat, 1.0, scale2)
    a2, ab, b2 = a2r * inv2, abr * inv2, b2r * inv2
    ag, g2 = a2 + ab, a2 + 2.0 * ab + b2  # with G = A + B
    # projections on w, up to its length, which the extremum does not depend on
    along_diff = a2 - 2.0 * ab + b2 >= g2
    pa = np.where(along_diff, a2 - ab, ag)
    pb = np.where(along_diff, ab - b2, ab + b2)
    lin = 2.0 * pa + pb
    root = np.sqrt(np.maximum(pa * (pa + pb) + pb * pb, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = pa / (lin + np.where(lin >= 0, root, -root))
    t = np.where((t > 1e-6) & (t < 1.0 - 1e-6), t, 0.5)
    coeffs = critical_cubic(a2, ag, g2)
    t, step = _newton_on_cubic(t, coeffs, HERMITE_NEWTON_STEPS)
    best = np.maximum(_offset_squared(t, a2, ag, g2), _offset_squared(0.5, a2, ag, g2))
    bends_back = np.flatnonzero(ab > 0)
    two = bends_back[two_maxima([c[bends_back] for c in coeffs])]
    hard = np.union1d(two, np.flatnonzero(~flat & (np.abs(step) > HERMITE_CONVERGED)))
    if hard.size:
        a2h, agh, g2h = a2[hard], ag[hard], g2[hard]
        probe = np.arange(1, HERMITE_PROBES + 1) / (HERMITE_PROBES + 1.0)
        f_probe = _offset_squared(probe, a2h[:, None], agh[:, None], g2h[:, None])
        th = probe[np.argmax(f_probe, axis=1)]
        th, _ = _newton_on_cubic(th, [c[hard] for c in coeffs], HERMITE_NEWTON_STEPS + 5)
        best[hard] = np.maximum(best[hard], _offset_squared(th, a2h, agh, g2h))
    return np.where(flat, 0.0, np.sqrt(best * scale2))
