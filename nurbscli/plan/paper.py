"""The seed paper's velocity-adaptive interpolator, kept faithfully as the baseline.

A per-cycle loop (sections 2.3 and 3.2): the second-order Taylor update of u
(eqs. 10-15), the chord error pre-calculated from the radius of curvature at
the current point (eqs. 17-18), the velocity lowered by a fixed step until
that estimate fits (step 5), and the commanded feed restored for the next
cycle (step 6). Its known flaws are kept on purpose and shown as they are:
the error is only estimated at u_k, and the step-wise velocity cuts make the
joint velocities jump (the paper's Fig. 8).
"""

from __future__ import annotations

import math

import numpy as np

from nurbscli.curve.chord import chord_errors
from nurbscli.curve.nurbs import NurbsCurve, curvature_from_derivatives
from nurbscli.plan.guards import check_paper, paper_min_speed, too_many_setpoints
from nurbscli.plan.limits import Limits
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings


def paper_chord_estimate(rho: float, step: float) -> float:
    """Eq. (17): delta = rho - sqrt(rho^2 - dL^2/4) (its exact form, not the ~ dL^2/(8 rho))."""
    if not math.isfinite(rho):
        return 0.0
    half = 0.5 * step
    if half >= rho:
        return rho
    return rho - math.sqrt(rho * rho - half * half)


def interpolate_paper(
    curve: NurbsCurve,
    limits: Limits,
    *,
    adapt: bool = True,
    vstep: float | None = None,
    u_range: tuple[float, float] | None = None,
    settings: PlannerSettings = DEFAULT_PLANNER,
) -> Setpoints:
    """Run the paper's interpolator.

    Parameters
    ----------
    curve : NurbsCurve
    limits : Limits
        period, tol and vmax (amax and jmax are not part of the paper).
    adapt : bool
        False runs at constant feed: the "without velocity adaptive
        adjustment" curve of the paper's Fig. 7.
    vstep : float [m/s], optional
        The fixed velocity decrement (default 1 % of vmax).
    u_range : (u0, u1), optional
        The stretch to run (a piece between stops); default the whole curve.
    settings : PlannerSettings
        Its ``max_setpoints``: the guard before the loop and the loop's cap
        (:mod:`nurbscli.plan.guards`).

    Returns
    -------
    Setpoints
        ``feed`` is the velocity V used in each cycle, ``chord_error`` the TRUE
        error measured afterwards on the curve (not the paper's estimate).
    """
    dv = 0.01 * limits.vmax if vstep is None else vstep
    check_paper(curve.length, limits, dv, adapt, settings)
    lo, hi = curve.domain if u_range is None else u_range
    us, vs = _cycles(curve, limits, adapt, dv, (lo, hi), settings)
    return _samples(curve, np.array(us), np.array(vs), limits.period, lo)


def _cycles(curve, limits: Limits, adapt: bool, dv: float, u_range, settings):
    """The paper's per-cycle loop over the stretch: the parameters and velocities."""
    T, tol, vcmd = limits.period, limits.tol, limits.vmax
    v_min = paper_min_speed(vcmd, dv)
    lo, hi = u_range
    weights_ok = curve.derivatives  # bound method, used per cycle below
    us = [lo]
    vs = [vcmd]
    u = lo
    v_prev = vcmd
    for _ in range(settings.max_setpoints):
        _, d1, d2 = (x[0] for x in weights_ok(np.array([u]), 2))
        speed2 = float(d1 @ d1)
        speed = math.sqrt(speed2)
        kappa = float(curvature_from_derivatives(d1[None], d2[None])[0])
        rho = 1.0 / kappa if kappa > 0 else math.inf  # eq. (18)
        v = vcmd  # step 6: every cycle starts from the commanded feed
        if adapt:
            while v > dv and paper_chord_estimate(rho, v * T) > tol:  # step 5, eq. (17)
                v -= dv
            v = max(v, v_min)  # a cycle always moves on
        dvdt = (v - v_prev) / T
        # Eq. (13) in full; the paper's eq. (14) drops the dV/dt term.
        u_dot = v / speed  # eq. (12)
        u_ddot = dvdt / speed - v * v * float(d1 @ d2) / (speed2 * speed2)
        u_next = u + T * u_dot + 0.5 * T * T * u_ddot  # eq. (10)
        if u_next <= u:
            u_next = u + T * u_dot
        v_prev = v
        if u_next >= hi:
            us.append(hi)
            vs.append(v)
            return us, vs
        us.append(u_next)
        vs.append(v)
        u = u_next
    raise too_many_setpoints(limits, settings, "the paper scheduler")


def _samples(
    curve: NurbsCurve, u_arr: np.ndarray, feed: np.ndarray, T: float, lo: float
) -> Setpoints:
    """The cycles' parameters and feeds as setpoints, the TRUE chord error measured."""
    xyz, d1, d2 = curve.derivatives(u_arr, 2)
    kappa = curvature_from_derivatives(d1, d2)
    accel = np.concatenate([[0.0], np.diff(feed) / T])
    jerk = np.concatenate([[0.0], np.diff(accel) / T])
    return Setpoints(
        t=np.arange(len(u_arr)) * T,
        u=u_arr,
        s=curve.arc_length(u_arr) - float(curve.arc_length(np.array([lo]))[0]),
        xyz=xyz,
        feed=feed,
        accel=accel,
        accel_normal=feed**2 * kappa,
        jerk=jerk,
        chord_error=chord_errors(curve, u_arr, xyz),
    )
