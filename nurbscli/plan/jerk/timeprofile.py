"""The jerk-limited time profile: closed-form motion per interval of the LP grid.

The plan lives in the phase plane: at each node s_j the squared speed
x_j = s'^2 and the acceleration a_j = s'' = x'(s)/2, with a(s) linear on each
interval (da/ds = k_j = (a_{j+1} - a_j)/h_j) and hence x(s) quadratic,

    x(s_j + sigma) = x_j + 2 a_j sigma + k_j sigma^2,   x_{j+1} - x_j = h_j (a_j + a_{j+1}).

In time this is a LINEAR ODE with constant coefficients: da/dt = k*v,
dv/dt = a, so v'' = k v, and from the node state (s_j, v_j, a_j), with
z = k*tau^2 and the Stumpff functions c0, c1, c2 of z (cosh/sinh for k > 0,
cos/sin for k < 0, entire in z):

    s = s_j + v_j tau c1 + a_j tau^2 c2,   v = v_j c0 + a_j tau c1,
    a = a_j c0 + k v_j tau c1,             jerk = k v.

So the profile IS the plan (no fitting): v(s) = sqrt(x(s)) exactly, the
acceleration is continuous (a is continuous in s), and the jerk on an
interval is k_j*v, largest in magnitude where x is largest on the interval,
which the planner bounds (:func:`interval_jerk_max` is the exact value).

Rest pieces: the interval after a rest node (x = 0, a = 0) is the
constant-jerk start s = J tau^3/6 (x ~ s^(4/3), where no quadratic x(s) can
leave rest), the interval before one the mirrored stop; the LP's linear
equation x = 1.5 h a at the moving end makes them consistent.

Why the SAMPLED jerk is bounded: s(t) is C2 with a piecewise continuous
third derivative, so the third difference of its samples is the integral of
s''' against the degree-2 B-spline kernel of the three periods it spans,
a non-negative kernel of total mass T^3 (Peano):
|s(t+3T) - 3 s(t+2T) + 3 s(t+T) - s(t)| <= T^3 max|s'''|, and likewise the
first and second differences of the 3-D points are bounded by T max|p'|
and T^2 max|p''| (the norm of an average is at most the average of the
norms). The period-lock stretch t -> t/lambda, lambda >= 1, scales jerk by
lambda^-3 <= 1. Every bound that holds in continuous time thus holds on the
samples; the 1 % slack only covers what varies between nodes (curvature,
joint coefficients), which the final exact check of the samples repairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.lookup import interval_index

# Kinds of interval.
NORMAL, REST_START, REST_END = 0, 1, 2

# Below this |z| = |k| tau^2 the Stumpff functions are summed as series: the
# closed forms divide by z; four terms leave an error ~ z^4/10! < 1e-18.
SERIES_Z = 1e-3

# Newton steps for an interval's duration: quadratic convergence from the
# trapezoid estimate 2h/(v_j + v_{j+1}), which is already within ~(dv/v)^2.
NEWTON_STEPS = 8


def stumpff(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """c0(z) = cosh(sqrt z), c1(z) = sinh(sqrt z)/sqrt z, c2(z) = (cosh(sqrt z) - 1)/z, (N,) each.

    For z < 0 the same entire functions are cos, sin/r, (1 - cos)/r^2 with
    r = sqrt(-z); c2 is written 2 sinh^2(r/2)/z (2 sin^2(r/2)/r^2), free of
    cancellation, and |z| < SERIES_Z uses the Taylor series.
    """
    z = np.asarray(z, dtype=float)
    small = np.abs(z) < SERIES_Z
    r = np.sqrt(np.abs(np.where(small, 1.0, z)))
    pos = z > 0
    with np.errstate(over="ignore", invalid="ignore"):
        c0 = np.where(pos, np.cosh(r), np.cos(r))
        c1 = np.where(pos, np.sinh(r), np.sin(r)) / r
        half = np.where(pos, np.sinh(0.5 * r), np.sin(0.5 * r))
        c2 = 2.0 * half * half / (r * r)
    zs = np.where(small, z, 0.0)
    c0 = np.where(small, 1.0 + zs * (0.5 + zs * (1 / 24 + zs * (1 / 720 + zs / 40320))), c0)
    c1 = np.where(small, 1.0 + zs * (1 / 6 + zs * (1 / 120 + zs * (1 / 5040 + zs / 362880))), c1)
    c2 = np.where(small, 0.5 + zs * (1 / 24 + zs * (1 / 720 + zs * (1 / 40320 + zs / 3628800))), c2)
    return c0, c1, c2


def normal_state(tau, s0, v0, a0, k):
    """(s, v, a, jerk) at time tau into a normal interval from (s0, v0, a0), each (N,)."""
    c0, c1, c2 = stumpff(k * tau * tau)
    v = v0 * c0 + a0 * tau * c1
    s = s0 + tau * (v0 * c1 + a0 * tau * c2)
    a = a0 * c0 + k * v0 * tau * c1
    return s, v, a, k * v


# |k| tau^2 of the trapezoid start above which a hump's exact time starts
# Newton instead (below it the trapezoid is within a few per cent).
HUMP_Z = 0.5


def durations(h, v0, v1, a0, k) -> np.ndarray:
    """Duration of each normal interval: the root of s(tau) - s_j = h, (K,) [s].

    s(tau) - s_j is increasing (its derivative is v > 0), so Newton from the
    trapezoid estimate converges; a step is clipped to keep tau > 0. Where
    the speed bulges far above both ends (k < 0 and |k| tau^2 large: a hump
    between two near-rests, as beside a cusp) the trapezoid overshoots by
    periods of the oscillating closed form, so the start is the exact time
    of x = x0 + 2 a0 d + k d^2 instead: with m = -k, x = m (R^2 - (d - c)^2),
    c = a0/m, and tau = (asin((h - c)/R) + asin(c/R))/sqrt(m).
    """
    tau = 2.0 * h / (v0 + v1)
    hump = (k < 0.0) & (-k * tau * tau > HUMP_Z)
    if hump.any():
        m = -k[hump]
        c = a0[hump] / m
        r = np.sqrt(v0[hump] ** 2 / m + c * c)
        arc = np.arcsin(np.clip((h[hump] - c) / r, -1.0, 1.0)) + np.arcsin(
            np.clip(c / r, -1.0, 1.0)
        )
        tau[hump] = arc / np.sqrt(m)
    for _ in range(NEWTON_STEPS):
        ds, v, _, _ = normal_state(tau, 0.0, v0, a0, k)
        step = (ds - h) / np.maximum(v, 1e-300)
        tau = np.maximum(tau - step, 0.5 * tau)
    return tau


@dataclass(frozen=True, kw_only=True, eq=False)
class JerkProfile:
    """s(t) of a plan: closed-form motion on each interval of its grid.

    Attributes
    ----------
    s : (n,) [m]         node positions
    x : (n,) [m^2/s^2]   squared speed at the nodes (0 at rest nodes)
    a : (n,) [m/s^2]     acceleration at the nodes
    kind : (n-1,) int    NORMAL, REST_START or REST_END per interval
    k : (n-1,)           da/ds [1/s^2] on normal intervals, the constant jerk
                         J [m/s^3] on rest pieces
    tau : (n,) [s]       node times, tau[0] = 0
    """

    s: np.ndarray
    x: np.ndarray
    a: np.ndarray
    kind: np.ndarray
    k: np.ndarray
    tau: np.ndarray

    # the acceleration is continuous: the jerk column is the profile's own
    jerk_limited = True

    @property
    def duration(self) -> float:
        return float(self.tau[-1])

    @property
    def v(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.x, 0.0))

    @classmethod
    def from_nodes(cls, s, x, a, kind) -> JerkProfile:
        """The profile of a plan given at its nodes.

        Parameters
        ----------
        s, x, a : (n,)  positions [m], squared speeds [m^2/s^2], accelerations [m/s^2]
        kind : (n-1,)   interval kinds; a REST_START interval starts at a node
                        with x = a = 0, a REST_END one ends at one.
        """
        s, x, a = (np.asarray(q, dtype=float) for q in (s, x, a))
        kind = np.asarray(kind)
        x = np.maximum(x, 0.0)
        v = np.sqrt(x)
        h = np.diff(s)
        normal = kind == NORMAL
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.where(normal, np.diff(a) / h, 0.0)
            # rest pieces: s = J t^3/6 over h, reaching v at the moving end
            v_move = np.where(kind == REST_START, v[1:], v[:-1])
            dt_rest = 3.0 * h / v_move
            jerk_rest = 6.0 * h / dt_rest**3
        dt = np.empty(len(h))
        dt[~normal] = dt_rest[~normal]
        # a cruise (k = 0, a = 0) lasts h/v; the rest by Newton on the closed form
        cruise = normal & (k == 0) & (a[:-1] == 0)
        dt[cruise] = h[cruise] / v[:-1][cruise]
        move = normal & ~cruise
        dt[move] = durations(h[move], v[:-1][move], v[1:][move], a[:-1][move], k[move])
        k = np.where(normal, k, jerk_rest)
        if not np.all(np.isfinite(dt) & (dt > 0)):
            bad = int(np.flatnonzero(~(np.isfinite(dt) & (dt > 0)))[0])
            raise ValueError(f"interval {bad} at s = {s[bad]:.6g} m has no finite duration")
        tau = np.concatenate([[0.0], np.cumsum(dt)])
        return cls(s=s, x=x, a=a, kind=kind, k=k, tau=tau)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s [m], v [m/s], a [m/s^2], jerk [m/s^3] at times t, (N,) each.

        Times outside [0, duration] are clamped (the ends are at rest).
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        j = np.clip(interval_index(self.tau, t) - 1, 0, len(self.kind) - 1)
        dt = t - self.tau[j]
        kind, k = self.kind[j], self.k[j]
        s0, a0, v0 = self.s[j], self.a[j], np.sqrt(self.x[j])
        # cruise intervals (k = 0, a = 0) move at constant speed; the others
        # (and the rest pieces, overwritten below) take the closed form
        s, v = s0 + v0 * dt, v0.copy()
        a, jerk = np.zeros_like(dt), np.zeros_like(dt)
        busy = np.flatnonzero((kind != NORMAL) | (k != 0) | (a0 != 0))
        if busy.size:
            kb = np.where(kind[busy] == NORMAL, k[busy], 0.0)
            s[busy], v[busy], a[busy], jerk[busy] = normal_state(
                dt[busy], s0[busy], v0[busy], a0[busy], kb
            )
        start = kind == REST_START
        if np.any(start):
            ts = dt[start]
            js = k[start]
            s[start] = s0[start] + js * ts**3 / 6.0
            v[start], a[start], jerk[start] = 0.5 * js * ts * ts, js * ts, js
        end = kind == REST_END
        if np.any(end):
            r = np.maximum(self.tau[j[end] + 1] - t[end], 0.0)
            je = k[end]
            s[end] = self.s[j[end] + 1] - je * r**3 / 6.0
            v[end], a[end], jerk[end] = 0.5 * je * r * r, -je * r, je
        return s, v, a, jerk


def interval_x_range(profile: JerkProfile) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest x on each interval, (n-1,) each [m^2/s^2].

    On a normal interval x(sigma) = x_j + 2 a_j sigma + k sigma^2 is extremal at
    its ends or at the vertex sigma* = -a_j/k when that lies inside; on a rest
    piece x is monotone between 0 and the moving end.
    """
    x0, x1, a0, k = profile.x[:-1], profile.x[1:], profile.a[:-1], profile.k
    h = np.diff(profile.s)
    normal = profile.kind == NORMAL
    with np.errstate(divide="ignore", invalid="ignore"):
        sig = np.where(normal & (k != 0), -a0 / k, -1.0)
        vertex = x0 - a0 * a0 / np.where(k != 0, k, 1.0)
    inside = (sig > 0) & (sig < h)
    lo = np.minimum(x0, x1)
    hi = np.maximum(x0, x1)
    lo = np.where(inside & (k > 0), np.minimum(lo, vertex), lo)
    hi = np.where(inside & (k < 0), np.maximum(hi, vertex), hi)
    return lo, hi


def interval_jerk_max(profile: JerkProfile) -> np.ndarray:
    """The exact largest |jerk| on each interval of the profile, (n-1,) [m/s^3].

    |jerk| = |k| v on a normal interval (largest where x is), J on a rest piece.
    """
    _, hi = interval_x_range(profile)
    normal = profile.kind == NORMAL
    return np.where(normal, np.abs(profile.k) * np.sqrt(np.maximum(hi, 0.0)), profile.k)
