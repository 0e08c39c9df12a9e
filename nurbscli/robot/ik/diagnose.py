"""Error messages of the IK: which point fails, by how far, and why.

Every failure at a point of the path is a :class:`PathPointError` (exit 1)
carrying the point's index, arc length s [m] and position [m], the kind of
failure and the joints it concerns, so a caller can map it to the nearest
taught waypoint; its one-line message names the point by its index, s and
position in mm.
"""

from __future__ import annotations

import numpy as np

from nurbscli.errors import InfeasibleError
from nurbscli.robot.ik.continuation import track_path
from nurbscli.robot.ik.evaluation import task_terms
from nurbscli.robot.ik.jacobian import jacobian_array, sigma_min
from nurbscli.robot.ik.jointpath import PathPoints
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.singularity import describe_singularity
from nurbscli.robot.kinematics import chain

# A joint is at its limit, for the messages, within this share of its range.
_AT_LIMIT = 1e-6


class PathPointError(InfeasibleError):
    """An IK failure at one point of the path (exit 1).

    Attributes
    ----------
    index : int, the grid point (or setpoint) index
    s : float [m], its arc length
    position : (3,) [m], its tool-point position
    kind : str, 'out_of_reach', 'singular', 'branch' (not reachable
        continuously), 'jump', 'limit' or 'setpoint'
    joints : tuple of int, the joints concerned (1-based): those at their
        limits, or those of the singularity
    """

    def __init__(
        self,
        what: str,
        *,
        expected: str | None = None,
        index: int,
        s: float,
        position,
        kind: str,
        joints: tuple[int, ...] = (),
    ) -> None:
        super().__init__(what, expected=expected)
        self.index, self.s, self.kind, self.joints = int(index), float(s), kind, tuple(joints)
        self.position = np.array(position, dtype=float)


def fmt_mm(x) -> str:
    """A position [m] as '(x, y, z) mm' with three decimals."""
    return "(" + ", ".join(f"{1e3 * v:.3f}" for v in x) + ") mm"


def where(pts: PathPoints, i: int) -> str:
    """'the path point (s = .. m, at (..) mm)' (never the grid's index: the
    caller names the taught waypoint nearest to it)."""
    return f"the path point (s = {pts.s[i]:.6g} m, at {fmt_mm(pts.x[i])})"


def point_error(pts: PathPoints, i: int, what: str, expected: str, kind: str, joints=()):
    """A :class:`PathPointError` at grid point i."""
    return PathPointError(
        what, expected=expected, index=i, s=pts.s[i], position=pts.x[i], kind=kind, joints=joints
    )


def _closest_reach(
    pb: Problem, q0: np.ndarray, xt: np.ndarray, position_only: bool = False
) -> tuple[float, float, np.ndarray]:
    """Least task distance from the target xt (k,) reachable from q0 within
    the limits: projected Levenberg-Marquardt with adaptive damping (a local
    minimum; used only to diagnose a failure). Returns the position miss [m],
    the orientation miss [rad] (0 without orientation rows, or with
    ``position_only``: the tool point alone) and the joints."""
    robot, crit = pb.robot, pb.crit
    lo = crit.lo + 1e-9 * crit.r
    hi = crit.hi - 1e-9 * crit.r
    q = np.clip(np.array(q0, dtype=float), lo, hi)
    position_only = position_only or pb.m == 3

    def err(qv):
        if position_only:
            ch = chain(robot, qv[:, None], full=False)
            tip = np.array([float(np.asarray(c).reshape(-1)[0]) for c in ch.tip])
            return xt[:3] - tip, jacobian_array(robot, ch, 1)[:, :, 0].T  # (3,), (3, n)
        res, jac = task_terms(pb, qv[:, None], xt[:, None])
        return -res[:, 0], jac[:, :, 0].T  # (m,), (m, n)

    e, jac = err(q)
    d = float(np.linalg.norm(e))
    # a floor: a Jacobian that is 0 (a 1-joint arm with its tool on the axis)
    nu = max(1e-3 * float(np.max(np.sum(jac * jac, axis=0))), 1e-30)
    for _ in range(pb.settings.lm_iterations):
        a = jac.T @ jac + nu * np.eye(robot.n)
        q_try = np.clip(q + np.linalg.solve(a, jac.T @ e), lo, hi)
        e_try, jac_try = err(q_try)
        d_try = float(np.linalg.norm(e_try))
        if d_try < d:
            moved = np.max(np.abs(q_try - q) / crit.r)
            q, e, jac, d = q_try, e_try, jac_try, d_try
            nu = max(nu / 3.0, 1e-30)
            if d < 1e-13 or moved < 1e-15:
                break
        else:
            nu *= 4.0
            if nu > 1e30:
                break
    rot = float(np.linalg.norm(e[3:])) / pb.task.scale if not position_only else 0.0
    return float(np.linalg.norm(e[:3])), rot, q


def _miss_text(miss: float, rot: float, orientation: bool) -> str:
    text = f"missed by {1e3 * miss:.3f} mm"
    return text + f" and {np.degrees(rot):.3g} deg" if orientation else text


def unreachable_error(pb: Problem, pts: PathPoints, i: int, q_good: np.ndarray) -> PathPointError:
    """The error for grid point i, diagnosed from the last good joints: the
    closest reach from them (out of reach, or at a joint limit), a
    singularity (with orientation rows first at the last good joints, where
    the tracked branch ran into it), or a needed jump to another branch."""
    crit, st, xt = pb.crit, pb.settings, pts.xt[:, i]
    miss, rot, qm = _closest_reach(pb, q_good, xt)
    at_limit = np.nonzero(
        (qm - crit.lo < _AT_LIMIT * crit.r) | (crit.hi - qm < _AT_LIMIT * crit.r)
    )[0]
    missed = _miss_text(miss, rot, pb.m > 3)
    note = ""
    if at_limit.size:
        note = " (joint " + ", ".join(str(j + 1) for j in at_limit) + " at its limit)"
    if _immobile(pb, qm, xt):
        kind, joints = describe_singularity(pb, qm, xt)
        return point_error(
            pts,
            i,
            f"{where(pts, i)} is singular ({kind}): no joint moves the tool there ({missed})",
            "a robot whose joints move the tool point (a tool off the joint axes)",
            "singular",
            joints,
        )
    beyond = miss > 1e3 * st.position_tol or rot > 1e3 * st.orientation_tol
    if pb.task.rows and _sigma_at(pb, q_good, xt) < pb.sigma_diagnose:
        # the arm stretched towards a point beyond its reach is singular too: the
        # tool point alone tells them apart (a pose miss alone does not: the
        # closest reach from a wrist singularity misses its pose as well)
        far, _, q_far = _closest_reach(pb, q_good, xt, position_only=True) if beyond else (0, 0, 0)
        if far > 1e3 * st.position_tol:
            return _out_of_reach(pb, pts, i, q_far, _miss_text(far, 0.0, False), "")
        limited = f"; {note[2:-1]}" if note else ""
        return _singular_error(pb, pts, i, q_good, f"{missed} on the tracked branch{limited}")
    if beyond or at_limit.size:
        return _out_of_reach(pb, pts, i, qm, missed, note, tuple(int(j) + 1 for j in at_limit))
    if _sigma_at(pb, qm, xt) < pb.sigma_diagnose:
        return _singular_error(pb, pts, i, qm, f"{missed} on the tracked branch")
    return point_error(
        pts,
        i,
        f"{where(pts, i)} is not reachable continuously from home within the joint limits "
        f"({missed} on the tracked branch: reaching it needs a jump to another branch)",
        "a path reachable continuously from home within the joint limits",
        "branch",
    )


def _out_of_reach(pb: Problem, pts: PathPoints, i: int, q, missed: str, note: str, joints=()):
    """Point i is out of reach: by how far (``missed``), and how far it and the
    closest point the tool reaches (at joints q) are from the robot's base."""
    base = pb.robot.base[:3, 3]
    tip = np.array([float(np.asarray(c).reshape(-1)[0]) for c in chain(pb.robot, q[:, None]).tip])
    target = 1e3 * float(np.linalg.norm(pts.x[i] - base))
    reach = 1e3 * float(np.linalg.norm(tip - base))
    return point_error(
        pts,
        i,
        f"{where(pts, i)} is out of reach: {missed} within the joint limits{note} "
        f"(it is {target:.3f} mm from the robot's base, the closest the tool gets "
        f"is {reach:.3f} mm from it)",
        "a path inside the workspace, reachable continuously from home within the joint limits",
        "out_of_reach",
        joints,
    )


def _singular_error(pb: Problem, pts: PathPoints, i: int, q: np.ndarray, tail: str):
    """Point i is singular, as the joints q show: the kind and the joints."""
    xt = pts.xt[:, i]
    kind, joints = describe_singularity(pb, q, xt)
    return point_error(
        pts,
        i,
        f"{where(pts, i)} is singular ({kind}): the task Jacobian's smallest singular value there "
        f"is {_sigma_at(pb, q, xt):.3g} m/rad, the joint path cannot follow it ({tail})",
        "a path that keeps away from singular configurations",
        "singular",
        joints,
    )


def _immobile(pb: Problem, q: np.ndarray, xt: np.ndarray) -> bool:
    """No joint moves the task at q (every Jacobian column below sigma_tol):
    e.g. a 1-joint arm with its tool on the joint axis."""
    jac = task_terms(pb, q[:, None], xt[:, None])[1][:, :, 0]  # (n, m)
    return bool(np.all(np.linalg.norm(jac, axis=1) < pb.sigma_tol))


def _sigma_at(pb: Problem, q: np.ndarray, xt: np.ndarray) -> float:
    """The task Jacobian's smallest singular value [m/rad] at joints q (n,)."""
    return float(sigma_min(task_terms(pb, q[:, None], xt[:, None])[1])[0])


def approach_error(pb: Problem, pts: PathPoints, qh, xh, qs, targets, step: int) -> PathPointError:
    """The error when the straight approach from the home pose to point 0 fails
    at ``step`` (qs (T, n), targets (T, k) of that approach; xh (k,))."""
    q_good = qh if step == 0 else qs[step - 1]
    err = unreachable_error(pb, pts, 0, q_good)
    along = float(np.linalg.norm(targets[step][:3] - xh[:3]))
    total = float(np.linalg.norm(pts.x[0] - xh[:3]))
    return point_error(
        pts,
        0,
        f"{err.what}; the straight approach from the home pose at {fmt_mm(xh[:3])} to it fails "
        f"{1e3 * along:.3f} mm along its {1e3 * total:.3f} mm",
        err.expected,
        err.kind,
        err.joints,
    )


def first_failure(pb: Problem, pts: PathPoints, i_good: int, i_fail: int, q_good, l_good):
    """Track the grid points from i_good to i_fail one by one to name the
    first failing point, and diagnose it."""
    idx = np.arange(i_good + 1, i_fail + 1)
    tg = pts.xt[:, idx].T[:, :, None]  # (T, k, 1)
    x0 = pts.xt[:, i_good][:, None]
    qs, _, fail, _ = track_path(pb, q_good[:, None], l_good[:, None], x0, tg)
    t = int(fail[0])
    if t >= idx.size:  # fine steps succeeded where the skeleton step failed: step further
        t = idx.size - 1
    q_last = q_good if t == 0 else qs[t - 1, :, 0]
    return unreachable_error(pb, pts, int(idx[t]), q_last)


def final_checks(pb: Problem, pts: PathPoints, q, sig) -> None:
    """Singularity, continuity and limits of the assembled joint path, q (n, M)."""
    crit, sigma_tol = pb.crit, pb.sigma_tol
    low = np.nonzero(sig < sigma_tol)[0]
    if low.size:
        i = int(low[0])
        kind, joints = describe_singularity(pb, q[:, i], pts.xt[:, i])
        raise point_error(
            pts,
            i,
            f"{where(pts, i)} is singular ({kind}): the task Jacobian's smallest singular value "
            f"is {sig[i]:.3g} m/rad (below {sigma_tol:.3g})",
            "a path that keeps away from singular configurations",
            "singular",
            joints,
        )
    if q.shape[1] > 1:
        dq = np.diff(q, axis=1)
        np.abs(dq, out=dq)
        dq /= crit.r[:, None]
        jump = dq.max(axis=0)
        k = np.nonzero(jump > pb.settings.max_step_fraction)[0]
        if k.size:
            i = int(k[0]) + 1
            raise point_error(
                pts,
                i,
                f"{where(pts, i)}: the joint path jumps by {100 * jump[i - 1]:.2f} % of a joint "
                "range between neighbouring grid points",
                "a path the joints can follow continuously (away from singularities)",
                "jump",
            )
    if np.any(q.min(axis=1) <= crit.lo) or np.any(q.max(axis=1) >= crit.hi):
        # pragma: no cover - the barrier and step control prevent it
        outside = (q <= crit.lo[:, None]) | (q >= crit.hi[:, None])
        i, j = np.argwhere(outside.T)[0]
        raise point_error(
            pts,
            int(i),
            f"path point {i} (s = {pts.s[i]:.6g} m): joint {j + 1} = {q[j, i]:.6g} is at or "
            "outside its limits",
            "joints strictly inside their limits",
            "limit",
            (int(j) + 1,),
        )
