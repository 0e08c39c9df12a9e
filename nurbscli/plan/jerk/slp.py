"""The jerk-limited feed plan: a sequential LP near the jerk-limited optimum.

1. The acceleration-only optimum x_acc (nurbscli.plan.topp.plan_speed) on the
   planning grid: an upper bound, and where it is flat on a constant speed
   limit far from any change (a cruise) it IS the jerk-limited plan.
2. Rest nodes: both ends, and the slowest node of any interior stretch the
   acceleration-only plan crosses below rest_speed_share*vmax (a near-cusp):
   the path is cut into pieces that start and stop at rest.
3. The LP grid: planning nodes, refined between cruises (lpgrid.py).
4. Sequential LP (lp.py) from x_acc, over windows of a bounded size that
   overlap, alternately solved: every step's solution is feasible (the
   tangent of x^(-1/2) under-estimates it), a line search on the convex time
   keeps the time decreasing once the iterate is feasible.
5. The closed-form time profile of the result (timeprofile.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.plan.jerk.layout import (
    Layout,
    first_iterate,
    kinds,
    layout,
    limits_on_grid,
    rest_caps,
)
from nurbscli.plan.jerk.lp import StepState, interval_time, solve_step
from nurbscli.plan.jerk.problem import JerkProblem
from nurbscli.plan.jerk.timeprofile import JerkProfile
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings
from nurbscli.plan.topp import variable_min_filter

# A free node next to a cruise is "pinned" below it by more than this share
# of x: LP round-off leaves ~1e-6, a plan that must leave the cruise earlier
# drops by ~jmax*h^2/v^3 ~ 1e-3 in its first interval.
_PINNED = 1e-4


@dataclass(frozen=True, kw_only=True, eq=False)
class JerkPlan:
    """The plan on its LP grid.

    Attributes
    ----------
    problem : JerkProblem     the limits on the LP grid (n nodes)
    layout : Layout           rest nodes, cruises, the LP grid
    x, a : (n,)               squared speeds [m^2/s^2], accelerations [m/s^2]
    kind : (n-1,)             interval kinds
    x_acc : (n,)              the first iterate: the acceleration-only optimum on the
                              LP grid, below the full-jerk start near rest nodes
    free : (n,) bool          nodes the SLP optimized (the rest: cruise or rest)
    profile : JerkProfile
    iterations : int          SLP steps taken (all windows)
    lp_nodes : int            free nodes summed over all LP solves
    """

    problem: JerkProblem
    layout: Layout
    x: np.ndarray
    a: np.ndarray
    kind: np.ndarray
    x_acc: np.ndarray
    free: np.ndarray
    profile: JerkProfile
    iterations: int
    lp_nodes: int


@dataclass(frozen=True, kw_only=True, eq=False)
class NodePlan:
    """The sequential LP on a problem's own nodes (no LP grid, no cruises).

    Attributes
    ----------
    x, a : (n,)          squared speeds [m^2/s^2], accelerations [m/s^2]
    kind : (n-1,)        interval kinds (NORMAL, REST_START, REST_END)
    rest_cap : (n,)      |a| bound at the moving node of each rest piece (inf elsewhere)
    time : float [s]     the traversal time of the node equations' motion
    """

    x: np.ndarray
    a: np.ndarray
    kind: np.ndarray
    rest_cap: np.ndarray
    time: float


def slp_on_nodes(
    prob: JerkProblem,
    rest: np.ndarray,
    x0: np.ndarray,
    settings: PlannerSettings = DEFAULT_PLANNER,
) -> NodePlan:
    """The sequential LP of ``prob`` on its own nodes, from the iterate x0 (n,),
    with the nodes ``rest`` (n,) bool at rest: the method of plan_jerk without
    its layout, for a comparison with another solver of the same problem."""
    kind = kinds(rest)
    rest_cap = rest_caps(prob, kind, np.diff(prob.s))
    x_cap = np.where(rest, 0.0, np.square(prob.speed_limit))
    st = StepState(
        x=np.where(rest, 0.0, x0),
        a=np.zeros(len(x0)),
        free=~rest,
        x_cap=x_cap,
        kind=kind,
        rest_cap=rest_cap,
    )
    x, a, _, _ = _slp(prob, st, settings, open_first=True)
    time = float(np.sum(interval_time(prob.s, x, kind)))
    return NodePlan(x=x, a=a, kind=kind, rest_cap=rest_cap, time=time)


def _windows(free: np.ndarray, size: int, overlap: int) -> list[list[tuple[int, int]]]:
    """Windows [lo, hi) of at most ``size`` nodes covering each free run, overlapping
    by ``overlap``; list k holds the k-th window of every run that has one."""
    d = np.diff(np.concatenate([[0], free.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    out: list[list[tuple[int, int]]] = []
    step = max(size - overlap, 1)
    for lo, hi in zip(starts.tolist(), stops.tolist(), strict=True):
        edges = list(range(lo, max(hi - size, lo) + 1, step))
        if edges[-1] + size < hi:
            edges.append(hi - size)
        for k, e in enumerate(edges):
            if len(out) <= k:
                out.append([])
            out[k].append((e, min(e + size, hi)))
    return out


def _groups(windows: list[tuple[int, int]], size: int) -> list[list[tuple[int, int]]]:
    """Consecutive windows gathered into LPs of about ``size`` nodes: HiGHS' dual
    simplex costs more per node on a larger LP, a call costs ~ms of overhead."""
    out: list[list[tuple[int, int]]] = []
    total = size
    for w in windows:
        if total + (w[1] - w[0]) > size:
            out.append([])
            total = 0
        out[-1].append(w)
        total += w[1] - w[0]
    return out


def _mask(n: int, windows, free: np.ndarray, open_right: bool) -> tuple[np.ndarray, np.ndarray]:
    """Free and involved masks of a batch of windows; with open_right a window that
    does not end its run leaves its right neighbour out (first sweep: not yet planned)."""
    fm = np.zeros(n, dtype=bool)
    inv = np.zeros(n, dtype=bool)
    for lo, hi in windows:
        fm[lo:hi] = free[lo:hi]
        inv[max(lo - 1, 0) : min(hi + 1, n)] = True
        if open_right and hi < n and free[hi]:
            inv[hi] = False
    return fm, inv


def _line_search(prob, kind, x, a, xn, an, t_old, steps):
    """The largest step 2^-k towards (xn, an) that lowers the traversal time;
    returns (x, a, time, theta), theta = 0 when none does."""
    theta = 1.0
    for _ in range(steps + 1):
        xt = x + theta * (xn - x)
        t_new = float(np.sum(interval_time(prob.s, xt, kind)))
        if t_new < t_old:
            return xt, a + theta * (an - a), t_new, theta
        theta *= 0.5
    return x, a, t_old, 0.0


def _slp(prob, st: StepState, settings: PlannerSettings, open_first: bool):
    """Sequential LP from an iterate that need not be feasible.

    The first sweep takes the windows of each stretch in order, each open to
    the right (its right neighbour not yet planned), so that every later
    window starts from a planned, consistent state; a window that finds no
    solution (its predecessor left it too fast to meet what follows) is
    solved again over its whole stretch. Later sweeps alternate even and
    odd windows (non-overlapping within a batch) with both borders held, a
    line search on the time after each, until the time stops improving.
    Returns x, a, the LP solves and the free nodes summed over them.
    """
    x, a = st.x.copy(), st.a.copy()
    n = len(x)
    js = settings.jerk
    per_k = _windows(st.free, js.window, js.overlap)
    counts = [0, 0]

    trust = js.trust

    def solve(windows, open_right):
        fm, inv = _mask(n, windows, st.free, open_right)
        step = StepState(
            x=x, a=a, free=fm, x_cap=st.x_cap, kind=st.kind, rest_cap=st.rest_cap, trust=trust
        )
        counts[0] += 1
        counts[1] += int(fm.sum())
        return solve_step(prob, step, settings, involved=inv)

    for k, windows in enumerate(per_k):
        for group in _groups(windows, js.window):
            sol = solve(group, open_right=open_first)
            if sol is None:  # one window at a time, a failing one over its stretch
                if not open_first:
                    raise RuntimeError("no jerk-limited plan within the window")
                for w in group:
                    sol = solve([w], open_right=True) if len(group) > 1 else None
                    if sol is None and k > 0:
                        sol = solve([_stretch(st.free, w)], open_right=False)
                    if sol is None:
                        raise RuntimeError(f"no jerk-limited plan from node {w[0]} to {w[1]}")
                    x, a = sol
            else:
                x, a = sol
    t_old = float(np.sum(interval_time(prob.s, x, st.kind)))
    even = [w for k, ws in enumerate(per_k) if k % 2 == 0 for w in ws]
    odd = [w for k, ws in enumerate(per_k) if k % 2 == 1 for w in ws]
    for _ in range(js.max_iter):
        t_start = t_old
        thetas = []
        for windows in (even, odd):
            for group in _groups(windows, js.window):
                sol = solve(group, open_right=False)
                if sol is None:  # LP round-off: keep the feasible iterate
                    continue
                x, a, t_old, theta = _line_search(prob, st.kind, x, a, *sol, t_old, js.line_search)
                thetas.append(theta)
        # trust region: grow after full steps, shrink after cut or failed ones
        worst = min(thetas, default=1.0)
        trust = min(trust * 1.5, js.trust) if worst == 1.0 else trust * 0.25
        if t_start - t_old <= js.converged * t_old and (worst == 1.0 or trust < 1e-6):
            break
    return x, a, counts[0], counts[1]


def _stretch(free: np.ndarray, window: tuple[int, int]) -> tuple[int, int]:
    """The whole free run [lo, hi) that contains a window."""
    d = np.diff(np.concatenate([[0], free.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    k = int(np.searchsorted(starts, window[0], side="right") - 1)
    return int(starts[k]), int(stops[k])


def plan_jerk(prob: JerkProblem, settings: PlannerSettings = DEFAULT_PLANNER) -> JerkPlan:
    """The jerk-limited plan of a problem on the planning grid.

    Parameters
    ----------
    prob : JerkProblem
        Limits on the planning grid; prob.amax and prob.jmax (or prob.joint)
        are required.
    settings : PlannerSettings (its ``jerk`` field; the scans' settings)

    Returns
    -------
    JerkPlan
        At rest with zero acceleration at both ends (and at interior rest
        nodes), every node row honoured (the jerk rows with the exact
        x^(-1/2)), as a closed-form time profile.
    """
    margin = settings.jerk.cruise_margin
    # widen the windows while a cruise border pins the plan (or leaves a window
    # no way to meet it); the last try holds no cruise at all, and from rest
    # to rest x = 0 is feasible, so it always has a plan
    for attempt in range(5):
        lay = layout(prob, settings, margin if attempt < 4 else np.inf)
        lp, kind, rest_cap, x_cap = limits_on_grid(prob, lay)
        x0, a0 = first_iterate(lp, lay, x_cap, settings)
        free = ~(lay.fixed | lay.rest)
        st = StepState(x=x0, a=a0, free=free, x_cap=x_cap, kind=kind, rest_cap=rest_cap)
        try:
            x, a, steps, nodes = _slp(lp, st, settings, open_first=True)
        except RuntimeError:
            if attempt == 4:
                raise
            margin *= 2.0
            continue
        if not _pinned(x, free, lay.fixed):
            break
        margin *= 2.0
    return _plan(lp, lay, x, a, kind, x0, free, steps, nodes)


def _plan(lp, lay, x, a, kind, x0, free, steps, nodes) -> JerkPlan:
    profile = JerkProfile.from_nodes(lp.s, x, a, kind)
    return JerkPlan(
        problem=lp,
        layout=lay,
        x=x,
        a=a,
        kind=kind,
        x_acc=x0,
        free=free,
        profile=profile,
        iterations=steps,
        lp_nodes=nodes,
    )


def replan(
    prev: JerkPlan, prob: JerkProblem, settings: PlannerSettings = DEFAULT_PLANNER
) -> JerkPlan:
    """The plan again after some limits came down (a repair): x only decreases.

    The LP grid and its layout are kept; the nodes whose bound on x fell,
    and every node within ``repair_reach`` seconds of motion of them, are
    solved again from the previous plan (which holds the borders, feasible
    and consistent), with x <= the previous x; a window too short to meet
    the new bound is doubled.
    """
    lay = prev.layout
    lp, kind, rest_cap, x_cap = limits_on_grid(prob, lay)
    x_cap = np.minimum(x_cap, prev.x)
    changed = np.flatnonzero(x_cap < prev.x * (1.0 - 1e-12))
    if changed.size == 0:
        return _plan(lp, lay, prev.x, prev.a, kind, prev.x_acc, prev.free, 0, 0)
    vtop = float(np.sqrt(np.max(prev.x)))
    reach = vtop * settings.jerk.repair_reach
    steps = nodes = 0
    for _ in range(4):
        near = np.zeros(len(lay.s))
        near[changed] = 1.0
        near = -variable_min_filter(-near, lay.s, np.full(len(lay.s), reach)) > 0.5
        free = near & ~lay.rest
        x0 = np.minimum(prev.x, x_cap)
        st = StepState(x=x0, a=prev.a, free=free, x_cap=x_cap, kind=kind, rest_cap=rest_cap)
        try:
            x, a, s_, n_ = _slp(lp, st, settings, open_first=False)
        except RuntimeError:
            reach *= 2.0
            continue
        steps, nodes = steps + s_, nodes + n_
        return _plan(lp, lay, x, a, kind, prev.x_acc, prev.free | free, steps, nodes)
    raise RuntimeError("no jerk-limited repair within four widenings")


def _pinned(x: np.ndarray, free: np.ndarray, fixed: np.ndarray) -> bool:
    """Whether a free node next to a fixed cruise node came out below the cruise:
    the jerk-limited plan then wants to leave the cruise earlier than the window lets it."""
    left = fixed[:-1] & free[1:]
    right = free[:-1] & fixed[1:]
    jl = np.flatnonzero(left)
    jr = np.flatnonzero(right)
    low_l = x[jl + 1] < x[jl] * (1.0 - _PINNED)
    low_r = x[jr] < x[jr + 1] * (1.0 - _PINNED)
    return bool(low_l.any() or low_r.any())
