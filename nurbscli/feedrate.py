"""Time-optimal, jerk-limited look-ahead feed planning on a geometric grid.

The planner is a time-optimal path parametrization (TOPP) in the phase plane
(s, b = s'^2). Constraints come through one interface: a speed limit per
node and linear bounds  A*s'' + B*s'^2 <= C  per node. Cartesian |a| <= amax
(tangential s'' and centripetal kappa*s'^2 together), joint velocity and
acceleration limits (q' = q_s*s', q'' = q_s*s'' + q_ss*s'^2) all become
such bounds. The forward and backward passes are min-plus scans done with
``np.minimum.accumulate``; speed-dependent bounds are resolved by a few
fixed-point rounds of whole-path scans, never by a loop over nodes.

Jerk is limited by a moving-average filter of length Tj on the velocity of
the acceleration-limited profile (Biagiotti & Melchiorri, FIR trajectory
filters): the filtered jerk is (a(t) - a(t - Tj))/Tj, so choosing
Tj >= max|a(t) - a(t - Tj)|/jmax bounds it, and on a straight line the
result is exactly the 7-phase S-curve. Speed limits are eroded and
curvature dilated by the filter's reach (v*Tj) before planning, so the
averaged profile still respects them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.constants import ACCEL_POLYGON_EDGES, SCAN_BLOCK, SCAN_CONVERGED, SCAN_ROUNDS
from nurbscli.errors import InputError


@dataclass(frozen=True, kw_only=True)
class Limits:
    """Cartesian limits of the tool point.

    Attributes
    ----------
    period : float [s]   servo period T
    tol : float [m]      chord tolerance
    vmax : float [m/s]   path speed limit
    amax : float [m/s^2] or None, bound on |tool acceleration| (tangential and centripetal)
    jmax : float [m/s^3] or None, bound on the tangential jerk d3s/dt3
    """

    period: float
    tol: float
    vmax: float
    amax: float | None = None
    jmax: float | None = None

    def __post_init__(self) -> None:
        for name in ("period", "tol", "vmax", "amax", "jmax"):
            value = getattr(self, name)
            if value is None and name in ("amax", "jmax"):
                continue
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise InputError(f"--{name} is {value!r}", expected="a finite value > 0")
        if self.jmax is not None and self.amax is None:
            raise InputError(
                "--jmax given without --amax",
                expected="--amax as well: the jerk-limited profile needs an acceleration bound",
            )


@dataclass(frozen=True, kw_only=True, eq=False)
class LinearBounds:
    """Rows  a*s'' + b*s'^2 <= c  at every node; arrays broadcast to (M, R)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    name: str = "accel"

    def take(self, idx: np.ndarray) -> LinearBounds:
        pick = [
            x if np.ndim(x) < 2 or x.shape[0] == 1 else x[idx] for x in (self.a, self.b, self.c)
        ]
        return LinearBounds(a=pick[0], b=pick[1], c=pick[2], name=self.name)

    def interval(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The s'' interval [lo, hi] these rows allow at squared speed b, (M,) each."""
        m = len(b)
        a = np.broadcast_to(self.a, (m, np.shape(self.a)[-1]))
        num = self.c - self.b * b[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = num / a
        hi = np.where(a > 0, ratio, np.inf).min(axis=1)
        lo = np.where(a < 0, ratio, -np.inf).max(axis=1)
        # rows with a == 0 bound the speed alone: infeasible if violated
        bad = ((a == 0) & (num < 0)).any(axis=1)
        return lo, np.where(bad, -np.inf, hi)


@dataclass(frozen=True, kw_only=True, eq=False)
class CirclePolygon:
    """|(s'', kappa*s'^2)| <= amax as the inscribed polygon of ``accel_polygon``.

    The same rows, evaluated in closed form: at centripetal n = kappa*b the
    boundary is the edge between the two vertices around n, so the interval
    costs O(M) instead of O(M*edges).
    """

    kappa: np.ndarray
    amax: float
    edges: int = ACCEL_POLYGON_EDGES
    inscribed: bool = True
    name: str = "amax"

    def take(self, idx: np.ndarray) -> CirclePolygon:
        return CirclePolygon(
            kappa=self.kappa[idx],
            amax=self.amax,
            edges=self.edges,
            inscribed=self.inscribed,
            name=self.name,
        )

    def interval(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        half = self.edges // 2
        theta = np.arange(half + 1) * np.pi / self.edges  # vertices on the quarter circle
        # circumscribed: the same polygon grown until its edges touch the circle
        radius = self.amax if self.inscribed else self.amax / np.cos(0.5 * np.pi / self.edges)
        n = self.kappa * b
        hi = radius * np.interp(n / radius, np.sin(theta), np.cos(theta))
        hi = np.where(n > radius * (1.0 + 1e-12), -np.inf, hi)
        return -hi, hi


@dataclass(frozen=True, kw_only=True, eq=False)
class PathConstraints:
    """What the planner honours on the grid.

    Attributes
    ----------
    speed_limit : (M,) [m/s]   upper bound on s' (vmax, chord, joint speeds)
    bounds : list of LinearBounds, rows in (s'', s'^2)
    speed_sources : dict name -> (M,) [m/s], the individual speed limits (for reports)
    """

    speed_limit: np.ndarray
    bounds: tuple[LinearBounds, ...] = ()
    speed_sources: dict | None = None


def accel_polygon(
    kappa: np.ndarray, amax: float, edges: int = ACCEL_POLYGON_EDGES, *, inscribed: bool = True
) -> LinearBounds:
    """|(s'', kappa*s'^2)| <= amax as a polygon of linear rows.

    Inscribed (the planner's, conservative): vertices on the circle at angles
    k*pi/edges, so pure tangential (+-amax) and pure centripetal (amax)
    accelerations are exact. Circumscribed (a relaxation, for lower bounds):
    edges tangent to the circle.
    """
    phi = (np.arange(edges) + 0.5) * np.pi / edges  # edge normals
    reach = amax * np.cos(0.5 * np.pi / edges) if inscribed else amax
    return LinearBounds(
        a=np.cos(phi)[None, :],
        b=kappa[:, None] * np.sin(phi)[None, :],
        c=np.full((1, edges), reach),
        name="amax",
    )


def joint_bounds(q_s: np.ndarray, q_ss: np.ndarray, amax: np.ndarray) -> LinearBounds:
    """|q_s*s'' + q_ss*s'^2| <= amax_j per joint, (M, 2n) rows; joints without amax are dropped."""
    keep = np.isfinite(amax)
    qs, qss, am = q_s[:, keep], q_ss[:, keep], amax[keep]
    return LinearBounds(
        a=np.hstack([qs, -qs]),
        b=np.hstack([qss, -qss]),
        c=np.concatenate([am, am])[None, :],
        name="joint_amax",
    )


def accel_interval(
    bounds, b: np.ndarray, idx: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Feasible s'' interval [lo, hi] at each node for squared speed b, (M,) each."""
    lo = np.full(len(b), -np.inf)
    hi = np.full(len(b), np.inf)
    for group in bounds:
        g_lo, g_hi = (group if idx is None else group.take(idx)).interval(b)
        lo = np.maximum(lo, g_lo)
        hi = np.minimum(hi, g_hi)
    return lo, hi


def max_velocity_curve(bounds, b_lim: np.ndarray, iters: int = 50) -> np.ndarray:
    """Lower b where the acceleration bounds leave no feasible s'' (bisection on those nodes only)."""
    if not bounds:
        return b_lim
    lo, hi = accel_interval(bounds, b_lim)
    bad = np.flatnonzero(lo > hi)
    if bad.size == 0:
        return b_lim
    low = np.zeros(bad.size)
    high = b_lim[bad].copy()
    for _ in range(iters):
        mid = 0.5 * (low + high)
        lo_m, hi_m = accel_interval(bounds, mid, bad)
        ok = lo_m <= hi_m
        low = np.where(ok, mid, low)
        high = np.where(ok, high, mid)
    out = b_lim.copy()
    out[bad] = low
    return out


def _scan(limit: np.ndarray, inc: np.ndarray) -> np.ndarray:
    """b[0] = limit[0]; b[j+1] = min(limit[j+1], b[j] + inc[j]), as a min-plus prefix scan."""
    offset = np.concatenate([[0.0], np.cumsum(inc)])
    return offset + np.minimum.accumulate(limit - offset)


def _compose_scan(c: np.ndarray, a: np.ndarray, b: np.ndarray, axis: int = -1) -> None:
    """In place, inclusive Hillis-Steele scan of maps x -> min(c, a*x + b) along the last axis."""
    n = c.shape[-1]
    d = 1
    with np.errstate(over="ignore", invalid="ignore"):
        while d < n:
            c_new = np.minimum(c[..., d:], a[..., d:] * c[..., :-d] + b[..., d:])
            b_new = a[..., d:] * b[..., :-d] + b[..., d:]
            a_new = a[..., d:] * a[..., :-d]
            c[..., d:], b[..., d:], a[..., d:] = c_new, b_new, a_new
            d *= 2


def _affine_min_scan(cap: np.ndarray, alpha: np.ndarray, beta: np.ndarray, x0: float) -> np.ndarray:
    """x[0] = x0; x[j+1] = min(cap[j], alpha[j]*x[j] + beta[j]) for alpha >= 0.

    Maps x -> min(c, a*x + b) are closed under composition,
    (c2, a2, b2) o (c1, a1, b1) = (min(c2, a2*c1 + b2), a2*a1, a2*b1 + b2),
    so the recurrence is a parallel-prefix scan: blocks of SCAN_BLOCK steps
    are scanned side by side (log2 of the block size whole-array steps),
    then the block totals, then each block is started from its entry value.
    """
    n = len(cap)
    blk = SCAN_BLOCK
    nb = -(-n // blk)
    pad = nb * blk - n
    # identity maps (min(inf, 1*x + 0)) pad the last block
    c = np.concatenate([cap, np.full(pad, np.inf)]).reshape(nb, blk)
    a = np.concatenate([alpha, np.ones(pad)]).reshape(nb, blk)
    b = np.concatenate([beta, np.zeros(pad)]).reshape(nb, blk)
    _compose_scan(c, a, b)
    tc, ta, tb = c[:, -1].copy(), a[:, -1].copy(), b[:, -1].copy()
    _compose_scan(tc, ta, tb)
    with np.errstate(over="ignore", invalid="ignore"):
        entry = np.concatenate([[x0], np.minimum(tc[:-1], ta[:-1] * x0 + tb[:-1])])
        out = np.minimum(c, a * entry[:, None] + b).ravel()[:n]
    out = np.where(np.isnan(out), cap, out)
    return np.concatenate([[x0], out])


def _node_room(bounds, b: np.ndarray, forward: bool) -> tuple[np.ndarray, np.ndarray]:
    """Room for b to grow at each node (hi forward, -lo backward) and its slope in b, (M,) each."""
    lo, hi = accel_interval(bounds, b)
    delta = 1e-7 * max(float(np.max(b)), 1e-12)
    lo2, hi2 = accel_interval(bounds, b + delta)
    room, room2 = (hi, hi2) if forward else (-lo, -lo2)
    with np.errstate(invalid="ignore"):
        slope = (room2 - room) / delta
    return np.where(np.isnan(room), -np.inf, room), np.where(np.isfinite(slope), slope, 0.0)


def _pass(limit: np.ndarray, h: np.ndarray, bounds, forward: bool) -> np.ndarray:
    """One direction of TOPP.

    Forward: b[j+1] = min(limit[j+1], b[j] + 2h*room), with the room (the
    acceleration bound) honoured at both ends of the interval, each at its
    own speed; backward the same from the end with the braking room. The
    bound is linearized about the current estimate (explicitly at the known
    end, implicitly at the unknown one) and the affine-min recurrence solved
    exactly by a prefix scan; these Newton rounds converge to the exact
    sequential recurrence.
    """
    if not bounds:
        return limit
    est = limit.copy()
    two_h = 2.0 * h
    for _ in range(SCAN_ROUNDS):
        room, slope = _node_room(bounds, est, forward)
        if forward:
            known, unknown = slice(None, -1), slice(1, None)
        else:
            known, unknown = slice(1, None), slice(None, -1)
        e_k, f_k, g_k = est[known], room[known], slope[known]
        e_u, f_u, g_u = est[unknown], room[unknown], slope[unknown]
        # known end: b' = x + 2h*(f + g*(x - e))
        alpha_k = 1.0 + two_h * g_k
        with np.errstate(invalid="ignore", over="ignore"):
            beta_k = two_h * (f_k - g_k * e_k)
            # unknown end: b' = x + 2h*(f + g*(b' - e)), solved for b'
            denom = np.maximum(1.0 - two_h * g_u, 1e-12)
            alpha_u = 1.0 / denom
            beta_u = two_h * (f_u - g_u * e_u) / denom
        use_u = f_u < f_k
        alpha = np.clip(np.where(use_u, alpha_u, alpha_k), 0.0, 1e6)
        beta = np.where(use_u, beta_u, beta_k)
        beta = np.where(np.isnan(beta), -np.inf, beta)
        if forward:
            new = _affine_min_scan(limit[1:], alpha, beta, float(limit[0]))
        else:
            new = _affine_min_scan(limit[:-1][::-1], alpha[::-1], beta[::-1], float(limit[-1]))[
                ::-1
            ]
        new = np.maximum(np.where(np.isnan(new), 0.0, new), 0.0)
        done = np.max(np.abs(new - est)) <= SCAN_CONVERGED * max(float(limit.max()), 1e-300)
        est = new
        if done:
            break
    return est


def plan_speed(grid_s: np.ndarray, cons: PathConstraints, *, rest_ends: bool) -> np.ndarray:
    """Time-optimal squared speed b = s'^2 at the nodes, (M,) [m^2/s^2].

    Parameters
    ----------
    grid_s : (M,) [m]
    cons : PathConstraints
    rest_ends : bool
        Start and end at rest (when accelerations are bounded).
    """
    b_lim = np.square(cons.speed_limit)
    b_lim = max_velocity_curve(cons.bounds, b_lim)
    if rest_ends:
        b_lim = b_lim.copy()
        b_lim[0] = 0.0
        b_lim[-1] = 0.0
    h = np.diff(grid_s)
    fwd = np.maximum(_pass(b_lim, h, cons.bounds, forward=True), 0.0)
    return np.maximum(_pass(fwd, h, cons.bounds, forward=False), 0.0)


# -- profiles in time ---------------------------------------------------------


@dataclass(frozen=True, kw_only=True, eq=False)
class Profile:
    """s(t) with piecewise-constant acceleration, optionally moving-averaged.

    Attributes
    ----------
    tau : (M,) [s]  node times of the raw profile
    s, v : (M,)     node positions [m] and speeds [m/s]
    acc : (M-1,)    constant acceleration on each interval [m/s^2]
    tj : float [s]  moving-average length (0: no jerk filter)
    """

    tau: np.ndarray
    s: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    tj: float = 0.0

    @property
    def duration(self) -> float:
        return float(self.tau[-1]) + self.tj

    def _locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Interval index, time into it (clamped to the profile) and 'inside' mask."""
        tau = self.tau
        j = np.clip(np.searchsorted(tau, t, side="right") - 1, 0, len(self.acc) - 1)
        dt = np.clip(t, 0.0, tau[-1]) - tau[j]
        return j, dt, (t >= 0.0) & (t <= tau[-1])

    def _raw(self, t: np.ndarray, where=None):
        """Raw position, speed and acceleration at times t (at rest outside)."""
        j, dt, inside = self._locate(t) if where is None else where
        a = self.acc[j]
        pos = self.s[j] + self.v[j] * dt + 0.5 * a * dt * dt
        vel = self.v[j] + a * dt
        return pos, np.where(inside, vel, 0.0), np.where(inside, a, 0.0)

    @property
    def _integral_table(self) -> np.ndarray:
        # Extended precision: the running integral of s grows to L*duration,
        # and the filtered position is a difference of two such values.
        cache = self.__dict__.get("_itab")
        if cache is None:
            dt = np.diff(self.tau).astype(np.longdouble)
            s, v, a = (x.astype(np.longdouble) for x in (self.s[:-1], self.v[:-1], self.acc))
            pieces = s * dt + v * dt**2 / 2 + a * dt**3 / 6
            cache = np.concatenate([[np.longdouble(0)], np.cumsum(pieces)])
            object.__setattr__(self, "_itab", cache)
        return cache

    def _integral(self, t: np.ndarray, where) -> np.ndarray:
        """The integral of the raw s from 0 to t (s = 0 before, = L after)."""
        j, dt, _ = where
        dt = dt.astype(np.longdouble)
        s, v, a = (x[j].astype(np.longdouble) for x in (self.s, self.v, self.acc))
        inner = self._integral_table[j] + dt * (s + dt * (v / 2 + dt * a / 6))
        after = np.maximum(t - self.tau[-1], 0.0).astype(np.longdouble) * np.longdouble(self.s[-1])
        return np.where(t <= 0.0, np.longdouble(0), inner + after)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s [m], v [m/s], a [m/s^2], jerk [m/s^3] at times t, (N,) each."""
        t = np.asarray(t, dtype=float)
        w1 = self._locate(t)
        if self.tj <= 0.0:
            pos, vel, a = self._raw(t, w1)
            return pos, vel, a, np.zeros_like(t)
        tj = self.tj
        t0 = t - tj
        w0 = self._locate(t0)
        pos = ((self._integral(t, w1) - self._integral(t0, w0)) / np.longdouble(tj)).astype(float)
        p1, v1, a1 = self._raw(t, w1)
        p0, v0, a0 = self._raw(t0, w0)
        p0 = np.where(t0 < 0.0, 0.0, p0)
        return pos, (p1 - p0) / tj, (v1 - v0) / tj, (a1 - a0) / tj


def profile_from_speed(grid_s: np.ndarray, b: np.ndarray, tj: float = 0.0) -> Profile:
    """Node times of a phase-plane profile with constant acceleration per interval."""
    v = np.sqrt(np.maximum(b, 0.0))
    h = np.diff(grid_s)
    vsum = v[:-1] + v[1:]
    if np.any(vsum <= 0):
        k = int(np.flatnonzero(vsum <= 0)[0])
        from nurbscli.errors import InfeasibleError

        raise InfeasibleError(
            f"the feed falls to zero at s = {grid_s[k] * 1e3:.3f} mm",
            expected="a path the limits allow to traverse",
        )
    dt = 2.0 * h / vsum
    tau = np.concatenate([[0.0], np.cumsum(dt)])
    acc = (v[1:] - v[:-1]) / dt
    return Profile(tau=tau, s=grid_s, v=v, acc=acc, tj=tj)


def accel_jump(profile: Profile, tj: float) -> float:
    """max over t of |a(t) - a(t - tj)| for the raw piecewise-constant acceleration."""
    tau = profile.tau
    eps = 1e-12 * max(float(tau[-1]), 1.0)
    probes = np.concatenate([tau + eps, tau + tj + eps])
    _, _, a1 = profile._raw(probes)
    _, _, a0 = profile._raw(probes - tj)
    return float(np.max(np.abs(a1 - a0)))


def variable_min_filter(values: np.ndarray, s: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """out[i] = min{values[j] : |s[i] - s[j]| <= radius[j]}, exactly, vectorized.

    Each node j covers the index range [lo_j, hi_j] of nodes within its own
    radius (``searchsorted`` on the nonuniform grid). A range is the union of
    two power-of-two blocks (one from each end, as in a sparse table); the
    blocks are scattered with ``np.minimum.at`` per level and pushed down
    level by level, so every range is covered exactly, with no index-space
    widening on a grid whose spacing varies.
    """
    m = len(values)
    if m < 2:
        return values.copy()
    r = np.maximum(radius, 0.0)
    lo = np.searchsorted(s, s - r, side="left")
    hi = np.searchsorted(s, s + r, side="right") - 1
    length = hi - lo + 1
    level = np.floor(np.log2(length)).astype(np.int64)
    top = int(level.max())
    table = np.full((top + 1, m), np.inf)
    np.minimum.at(table, (level, lo), values)
    np.minimum.at(table, (level, hi - (1 << level) + 1), values)
    for k in range(top, 0, -1):  # a loop over levels (~log2 M), not nodes
        half = 1 << (k - 1)
        np.minimum(table[k - 1], table[k], out=table[k - 1])
        np.minimum(table[k - 1, half:], table[k, : m - half], out=table[k - 1, half:])
    return table[0]
