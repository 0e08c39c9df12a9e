"""The approach move: a time-optimal, jerk-limited, rest-to-rest line in joint space.

All joints move together on the straight line q(t) = q0 + (q1 - q0) sigma(t)
with the path parameter sigma running from 0 to 1, so they start, peak and
stop at once. sigma(t) is the 1-D double-S of Biagiotti & Melchiorri,
"Trajectory Planning for Automatic Machines and Robots" (2008), sec. 3.4,
with v0 = v1 = 0 (rest to rest, zero acceleration at both ends): seven
phases of jerk +J, 0, -J, 0, -J, 0, +J. Along the line joint j moves
|dq_j| sigma, so its limits bound sigma's derivatives by vmax_j / |dq_j|,
amax_j / |dq_j| and jmax_j / |dq_j|; the smallest of each (the binding
joint) is the 1-D profile's limit, and the profile is the time-optimal one
under those three limits, hence the time-optimal synchronized line.

The move is period-locked: its time is stretched by lambda >= 1 (the
derivatives scale by 1/lambda, 1/lambda^2, 1/lambda^3, so every limit still
holds) so that it takes a whole number N of servo periods and lands exactly
on q1 at t = N T, at rest.

Pure numpy, SI units (rad or m, s), sample axis first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nurbscli.errors import InputError

# The profile is planned this share inside the limits, so that the finite
# differences of its samples (whose round-off grows as 1/T^3 in the third)
# stay within them; it costs a millionth of the move's time.
LIMIT_MARGIN = 1e-6


@dataclass(frozen=True, kw_only=True)
class DoubleS:
    """A rest-to-rest double-S profile of displacement ``h`` (B&M sec. 3.4).

    Attributes
    ----------
    h : float, the displacement (> 0)
    jerk : float, the jerk of the jerk phases (> 0)
    tj : float [s], each jerk phase's duration
    ta : float [s], the acceleration (and the deceleration) phase, >= 2 tj
    tv : float [s], the constant-velocity phase, >= 0
    """

    h: float
    jerk: float
    tj: float
    ta: float
    tv: float

    def __post_init__(self) -> None:
        for name in ("h", "jerk", "tj", "ta", "tv"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"DoubleS.{name} = {value!r}, expected a finite value >= 0")
        if self.ta < 2.0 * self.tj * (1.0 - 1e-12):
            raise ValueError(f"DoubleS: ta = {self.ta!r} < 2 tj = {2.0 * self.tj!r}")

    @property
    def duration(self) -> float:
        """[s] the whole move, 2 ta + tv."""
        return 2.0 * self.ta + self.tv

    @property
    def peak_acceleration(self) -> float:
        return self.jerk * self.tj

    @property
    def peak_velocity(self) -> float:
        return self.peak_acceleration * (self.ta - self.tj)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times t (N,) [s] in [0, duration].

        The second half is the mirror image of the first (p(T - t) = h - p(t)),
        so the profile ends exactly at h, at rest.
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        late = t > 0.5 * self.duration
        tau = np.where(late, self.duration - t, t)
        p, v, a = self._first_half(tau)
        return np.where(late, self.h - p, p), v, np.where(late, -a, a)

    def _first_half(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The accelerating half (jerk +J, 0, -J, then cruise) at tau <= duration / 2."""
        jerk, tj, ta = self.jerk, self.tj, self.ta
        starts = np.array([0.0, tj, ta - tj, ta])
        jerks = np.array([jerk, 0.0, -jerk, 0.0])
        p0, v0, a0 = np.zeros(4), np.zeros(4), np.zeros(4)
        for i in range(3):  # the state at each phase's start, exactly integrated
            d = starts[i + 1] - starts[i]
            a0[i + 1] = a0[i] + jerks[i] * d
            v0[i + 1] = v0[i] + a0[i] * d + jerks[i] * d * d / 2.0
            p0[i + 1] = p0[i] + v0[i] * d + a0[i] * d * d / 2.0 + jerks[i] * d**3 / 6.0
        a0[3] = 0.0  # the cruise: exactly no acceleration
        k = np.clip(np.searchsorted(starts, tau, side="right") - 1, 0, 3)
        s = tau - starts[k]
        jk, ak, vk = jerks[k], a0[k], v0[k]
        a = ak + jk * s
        v = vk + s * (ak + jk * s / 2.0)
        p = p0[k] + s * (vk + s * (ak / 2.0 + jk * s / 6.0))
        return p, v, a


def double_s(h: float, vmax: float, amax: float, jmax: float) -> DoubleS:
    """The time-optimal rest-to-rest double-S over ``h`` under vmax, amax, jmax (all > 0).

    B&M sec. 3.4 with v0 = v1 = 0: the cruise at vmax when the line is long
    enough; otherwise no cruise, with amax reached (Ta from the quadratic
    h = A Ta (Ta - Tj)) or, shorter still, not (Tj = (h / 2J)^(1/3)).
    """
    for name, value in (("h", h), ("vmax", vmax), ("amax", amax), ("jmax", jmax)):
        if not (math.isfinite(value) and value > 0.0):
            raise InputError(f"double-S {name} = {value!r}", expected="a finite value > 0")
    if vmax * jmax >= amax * amax:  # vmax reached with amax reached
        tj = amax / jmax
        ta = tj + vmax / amax
    else:  # vmax reached before amax
        tj = math.sqrt(vmax / jmax)
        ta = 2.0 * tj
    tv = h / vmax - ta  # h = vmax (ta + tv) for rest to rest
    if tv >= 0.0:
        return DoubleS(h=h, jerk=jmax, tj=tj, ta=ta, tv=tv)
    tj = amax / jmax  # no cruise: try amax reached
    ta = 0.5 * tj + math.sqrt(0.25 * tj * tj + h / amax)
    if ta >= 2.0 * tj:
        return DoubleS(h=h, jerk=jmax, tj=tj, ta=ta, tv=0.0)
    tj = (h / (2.0 * jmax)) ** (1.0 / 3.0)  # neither vmax nor amax: jerk phases only
    return DoubleS(h=h, jerk=jmax, tj=tj, ta=2.0 * tj, tv=0.0)


@dataclass(frozen=True, kw_only=True, eq=False)
class JointMove:
    """The approach sampled at the servo period.

    Attributes
    ----------
    q, dq, ddq : (N + 1, n) [rad or m, /s, /s^2] at t = k T, k = 0..N; row 0
        is exactly the start, row N exactly the target, both at rest
    period : float [s]
    profile : DoubleS or None, sigma's time-optimal profile on [0, 1]
        (None when start and target coincide)
    stretch : float, lambda >= 1 (the period lock's time scale)
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    period: float
    profile: DoubleS | None
    stretch: float = 1.0

    def __post_init__(self) -> None:
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2 or len(q) < 1:
            raise ValueError(f"JointMove.q has shape {q.shape}, expected (N + 1, n)")
        for name in ("dq", "ddq"):
            if np.shape(getattr(self, name)) != q.shape:
                raise ValueError(f"JointMove.{name} has shape {np.shape(getattr(self, name))}")
        if not (math.isfinite(self.period) and self.period > 0 and self.stretch >= 1.0):
            raise ValueError(f"JointMove: period {self.period!r}, stretch {self.stretch!r}")
        for name in ("q", "dq", "ddq"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def periods(self) -> int:
        """N, the whole number of periods the move takes."""
        return len(self.q) - 1

    @property
    def duration(self) -> float:
        """[s] N T."""
        return self.periods * self.period


def line_limits(dq, vmax, amax, jmax) -> tuple[float, float, float]:
    """sigma's limits on the line q0 + dq sigma: min over the moving joints of
    each limit over |dq_j| (the binding joint decides); inf when none moves."""
    move = np.abs(np.asarray(dq, dtype=float))
    moving = move > 0.0
    if not moving.any():
        return math.inf, math.inf, math.inf
    out = []
    for lim in (vmax, amax, jmax):
        ratio = np.asarray(lim, dtype=float)[moving] / move[moving]
        out.append(float(ratio.min()))
    return out[0], out[1], out[2]


def plan_approach(q0, q1, *, vmax, amax, jmax, period: float, caps=None) -> JointMove:
    """The synchronized, time-optimal, jerk-limited joint-space line from q0 to q1.

    Parameters
    ----------
    q0, q1 : (n,) [rad or m] start and target, the move from rest to rest
    vmax, amax, jmax : (n,) [rad/s.., /s^2, /s^3] finite positive per-joint limits
    period : float [s] the servo period
    caps : (sigma' [1/s], sigma'' [1/s^2]) or None, further bounds on the
        line's parameter (the tool's Cartesian limits, :func:`tool_caps`)

    Returns
    -------
    JointMove, N = ceil(optimal time / T) periods (0 when q0 == q1)
    """
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    limits = [np.asarray(v, dtype=float) for v in (vmax, amax, jmax)]
    if q0.shape != q1.shape or q0.ndim != 1 or any(v.shape != q0.shape for v in limits):
        raise InputError(f"approach: joints {q0.shape} to {q1.shape}", expected="(n,) each")
    if not all(np.all(np.isfinite(v) & (v > 0)) for v in limits):
        raise InputError("approach: a joint limit is not finite", expected="finite limits > 0")
    if not (math.isfinite(period) and period > 0):
        raise InputError(f"approach: period {period!r}", expected="a period > 0")
    delta = q1 - q0
    if not delta.any():  # nothing to move: no period
        rest = np.zeros((1, q0.size))
        return JointMove(q=q0[None].copy(), dq=rest, ddq=rest.copy(), period=period, profile=None)
    v, a, j = line_limits(delta, *limits)
    if caps is not None:
        v, a = min(v, caps[0]), min(a, caps[1])
    v, a, j = (lim * (1.0 - LIMIT_MARGIN) for lim in (v, a, j))
    if not (math.isfinite(v) and math.isfinite(a) and math.isfinite(j)):
        # a move below round-off of the limits (|dq| ~ 1e-300): one period to q1
        rest = np.zeros((2, q0.size))
        return JointMove(
            q=np.stack([q0, q1]), dq=rest, ddq=rest.copy(), period=period, profile=None
        )
    profile = double_s(1.0, v, a, j)
    n = max(1, math.ceil(profile.duration / period * (1.0 - 1e-12)))
    stretch = n * period / profile.duration
    t = np.arange(n + 1) * period / stretch
    sigma, rate, accel = profile.evaluate(t)
    sigma[-1], rate[-1], accel[-1] = 1.0, 0.0, 0.0
    q = q0[None, :] + sigma[:, None] * delta[None, :]
    q[0], q[-1] = q0, q1
    dq = (rate / stretch)[:, None] * delta[None, :]
    ddq = (accel / stretch**2)[:, None] * delta[None, :]
    return JointMove(q=q, dq=dq, ddq=ddq, period=period, profile=profile, stretch=stretch)


# Samples of the line on which the tool's rates per unit sigma are measured,
# and the margin on their largest values (the samples miss the peak between
# them by ~(1/M)^2 of it).
TOOL_SAMPLES = 1025
TOOL_MARGIN = 1e-3

# Share of the tool's amax left for sigma'' after the speed's centripetal term.
TOOL_ACCEL_SHARE = 0.5


def tool_caps(positions, sigma_limits, vmax: float, amax: float | None) -> tuple[float, float]:
    """(sigma' cap [1/s], sigma'' cap [1/s^2]) that keep the tool within ``vmax``
    [m/s] and ``amax`` [m/s^2] (None: no bound) along the line.

    ``positions`` (M, 3) [m] are the tool at sigma = linspace(0, 1, M) and
    ``sigma_limits`` (V, A) the joints' bounds on sigma' and sigma''. The tool's
    velocity is p_s sigma' and its acceleration p_s sigma'' + p_ss sigma'^2, so
    |p_s| V <= vmax and |p_s| A + |p_ss| V^2 <= amax suffice (on every sample,
    hence on their finite differences too).
    """
    p = np.asarray(positions, dtype=float)
    sigma = np.linspace(0.0, 1.0, len(p))
    p_s = np.gradient(p, sigma, axis=0, edge_order=2)
    p_ss = np.gradient(p_s, sigma, axis=0, edge_order=2)
    grow = 1.0 + TOOL_MARGIN
    ps = grow * float(np.linalg.norm(p_s, axis=1).max())
    pss = grow * float(np.linalg.norm(p_ss, axis=1).max())
    v_cap = vmax / ps if ps > 0 else math.inf
    if amax is None:
        return v_cap, math.inf
    if pss > 0:
        v_cap = min(v_cap, math.sqrt(TOOL_ACCEL_SHARE * amax / pss))
    v = min(v_cap, sigma_limits[0])
    a_cap = (amax - pss * v * v) / ps if ps > 0 else math.inf
    return v_cap, a_cap
