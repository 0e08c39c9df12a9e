"""Error messages of the IK: which point fails, by how far, and why."""

from __future__ import annotations

import numpy as np

from nurbscli.errors import InfeasibleError
from nurbscli.robot.ik.continuation import track_path
from nurbscli.robot.ik.kkt import jacobian_array, sigma_min
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.kinematics import chain


def fmt_mm(x) -> str:
    """A position [m] as '(x, y, z) mm' with three decimals."""
    return "(" + ", ".join(f"{1e3 * v:.3f}" for v in x) + ") mm"


def _closest_reach(pb: Problem, q0: np.ndarray, x: np.ndarray) -> tuple[float, np.ndarray]:
    """Least distance [m] from x to the tool point reachable from q0 within the
    limits, and its joints: projected Levenberg-Marquardt with adaptive
    damping (a local minimum; used only to diagnose a failure)."""
    robot, crit = pb.robot, pb.crit
    lo = crit.lo + 1e-9 * crit.r
    hi = crit.hi - 1e-9 * crit.r
    q = np.clip(np.array(q0, dtype=float), lo, hi)

    def err(qv):
        ch = chain(robot, qv[:, None], full=False)
        tip = np.array([float(np.asarray(c).reshape(-1)[0]) for c in ch.tip])
        return x - tip, jacobian_array(robot, ch, 1)[:, :, 0].T  # (3,), (3, n)

    e, jac = err(q)
    d = float(np.linalg.norm(e))
    nu = 1e-3 * float(np.max(np.sum(jac * jac, axis=0)))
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
    return d, q


def unreachable_error(pb: Problem, s, x, i: int, q_good: np.ndarray) -> InfeasibleError:
    """The error for grid point i, diagnosed from the last good joints."""
    robot, crit, sigma_tol = pb.robot, pb.crit, pb.sigma_tol
    miss, qm = _closest_reach(pb, q_good, x[i])
    where = f"path point {i} (s = {s[i]:.6g} m, at {fmt_mm(x[i])})"
    at_limit = np.nonzero((qm - crit.lo < 1e-6 * crit.r) | (crit.hi - qm < 1e-6 * crit.r))[0]
    limit_note = ""
    if at_limit.size:
        limit_note = " (joint " + ", ".join(str(j + 1) for j in at_limit) + " at its limit)"
    if miss > 1e3 * pb.settings.position_tol or at_limit.size:
        return InfeasibleError(
            f"{where} is out of reach: missed by {1e3 * miss:.3f} mm within the joint limits{limit_note}",
            expected="a path inside the workspace, reachable continuously from home within the joint limits",
        )
    ch = chain(robot, qm[:, None])
    sig = float(sigma_min(jacobian_array(robot, ch, 1))[0])
    if sig < 1e3 * sigma_tol:
        return InfeasibleError(
            f"{where} is singular: the position Jacobian's smallest singular value there is {sig:.3g} m/rad, "
            f"the joint path cannot follow it (missed by {1e3 * miss:.3f} mm on the tracked branch)",
            expected="a path that keeps away from singular configurations",
        )
    return InfeasibleError(
        f"{where} is not reachable continuously from home within the joint limits "
        f"(missed by {1e3 * miss:.3f} mm on the tracked branch: reaching it needs a jump to another branch)",
        expected="a path reachable continuously from home within the joint limits",
    )


def approach_error(pb: Problem, s, x, qh, xh, qs, targets, step: int) -> InfeasibleError:
    """The error when the straight approach from the home pose to point 0 fails
    at ``step`` (qs (T, n), targets (T, 3) of that approach)."""
    q_good = qh if step == 0 else qs[step - 1]
    err = unreachable_error(pb, s, x, 0, q_good)
    along = float(np.linalg.norm(targets[step] - xh))
    return InfeasibleError(
        f"{err.what}; the straight approach from the home pose at {fmt_mm(xh)} to it fails "
        f"{1e3 * along:.3f} mm along its {1e3 * float(np.linalg.norm(x[0] - xh)):.3f} mm",
        expected=err.expected,
    )


def first_failure(pb: Problem, s, x, i_good: int, i_fail: int, q_good, l_good) -> InfeasibleError:
    """Track the grid points from i_good to i_fail one by one to name the
    first failing point, and diagnose it."""
    idx = np.arange(i_good + 1, i_fail + 1)
    tg = x[idx][:, :, None]  # (T, 3, 1)
    qs, _, fail, _ = track_path(pb, q_good[:, None], l_good[:, None], x[i_good][:, None], tg)
    t = int(fail[0])
    if t >= idx.size:  # fine steps succeeded where the skeleton step failed: step further
        t = idx.size - 1
    q_last = q_good if t == 0 else qs[t - 1, :, 0]
    return unreachable_error(pb, s, x, int(idx[t]), q_last)


def final_checks(pb: Problem, s, x, q, sig) -> None:
    """Singularity, continuity and limits of the assembled joint path, q (n, M)."""
    crit, sigma_tol = pb.crit, pb.sigma_tol
    low = np.nonzero(sig < sigma_tol)[0]
    if low.size:
        i = int(low[0])
        raise InfeasibleError(
            f"path point {i} (s = {s[i]:.6g} m, at {fmt_mm(x[i])}) is singular: the position Jacobian's "
            f"smallest singular value is {sig[i]:.3g} m/rad (below {sigma_tol:.3g})",
            expected="a path that keeps away from singular configurations",
        )
    if q.shape[1] > 1:
        dq = np.diff(q, axis=1)
        np.abs(dq, out=dq)
        dq /= crit.r[:, None]
        jump = dq.max(axis=0)
        k = np.nonzero(jump > pb.settings.max_step_fraction)[0]
        if k.size:
            i = int(k[0]) + 1
            raise InfeasibleError(
                f"path point {i} (s = {s[i]:.6g} m, at {fmt_mm(x[i])}): the joint path jumps by "
                f"{100 * jump[i - 1]:.2f} % of a joint range between neighbouring grid points",
                expected="a path the joints can follow continuously (away from singularities)",
            )
    if np.any(q.min(axis=1) <= crit.lo) or np.any(q.max(axis=1) >= crit.hi):
        # pragma: no cover - the barrier and step control prevent it
        outside = (q <= crit.lo[:, None]) | (q >= crit.hi[:, None])
        i, j = np.argwhere(outside.T)[0]
        raise InfeasibleError(
            f"path point {i} (s = {s[i]:.6g} m): joint {j + 1} = {q[j, i]:.6g} is at or outside its limits",
            expected="joints strictly inside their limits",
        )
