"""What kind of singularity a configuration is: for the error messages.

At a singular configuration the task Jacobian J (m x n) loses a direction:
its smallest of m singular values is ~0, and the matching right singular
vector v is the joint motion that (to first order) moves the task least.
The joints with a large share of v are the ones involved; the geometry of
their axes names the kind, checked in this order:

* **wrist**: two revolute axes among them are parallel now although they
  are not at home (a configuration-dependent alignment: the Puma's or the
  UR5's joints 4 and 6 at q5 = 0);
* **shoulder**: joint 1 is involved and the tool point (or the origin of one
  of the last three joints) lies on joint 1's axis ("the tool over the base
  axis");
* **elbow**: two structurally parallel revolute axes a < b are involved and
  the projections of the points on axis a, axis b and the next axis (or the
  tool point) onto their common normal plane are collinear: the arm is
  stretched or folded at joint b;
* otherwise the involved joints are listed.
"""

from __future__ import annotations

import math

import numpy as np

from nurbscli.robot.ik.evaluation import task_terms
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.kinematics import chain

# A joint is involved when its share of the weakest joint motion is at least
# this fraction of the largest share.
_INVOLVED = 0.25

# Axes within this angle [rad] count as aligned (parallel); near, not at, a
# singularity (the feed collapse) they are a few degrees apart.
_ALIGNED = math.radians(5.0)

# A point within this share of the reach of an axis, or three points within
# this share of their distances of a line, count as on it.
_ON_LINE = 0.02


def describe_singularity(pb: Problem, q: np.ndarray, xt: np.ndarray) -> tuple[str, tuple[int, ...]]:
    """The kind of singularity at joints q (n,) for the target xt (k,).

    Returns
    -------
    text : str, e.g. 'wrist singularity: joints 4 and 6 aligned'
    joints : tuple of int (1-based), the joints named
    """
    robot = pb.robot
    _, jac = task_terms(pb, q[:, None], xt[:, None])
    jm = jac[:, :, 0].T  # (m, n)
    v = _weakest_motion(jm)
    share = np.abs(v) / max(float(np.max(np.abs(v))), 1e-300)
    involved = [j for j in range(robot.n) if share[j] >= _INVOLVED]
    geo = _Geometry(robot, q)
    home = _Geometry(robot, np.asarray(robot.home, dtype=float))
    for check in (_wrist, _shoulder, _elbow):
        found = check(geo, home, involved, pb.crit.reach)
        if found is not None:
            return found
    joints = tuple(j + 1 for j in involved)
    names = ", ".join(str(j) for j in joints)
    return f"joints {names} lose a direction of the task", joints


def _weakest_motion(jm: np.ndarray) -> np.ndarray:
    """(n,) the right singular vector of the smallest of the m singular values."""
    m, n = jm.shape
    _, _, vt = np.linalg.svd(jm)
    return vt[min(m, n) - 1]


class _Geometry:
    """Joint axes (n, 3), points on them (n, 3) and the tool point (3,) at q."""

    def __init__(self, robot, q: np.ndarray):
        ch = chain(robot, q[:, None])

        def vec(v):
            return np.array([float(np.asarray(c).reshape(-1)[0]) for c in v])

        self.revolute = [jt.revolute for jt in robot.joints]
        self.z = np.array([vec(a) for a in ch.axes])
        self.o = np.array([vec(o) for o in ch.origins])
        self.tip = vec(ch.tip)

    def angle(self, i: int, j: int) -> float:
        """Angle [rad] between the lines of axes i and j (0 to pi/2)."""
        c = abs(float(np.dot(self.z[i], self.z[j])))
        return math.acos(min(1.0, c))


def _wrist(geo: _Geometry, home: _Geometry, involved, reach) -> tuple | None:
    """Two involved revolute axes aligned now but not at home; of several
    (the UR5's joint 6 meets 2, 3 and 4 at once), the closest pair: the one
    the joint between them (joint 5) aligns."""
    pairs = [
        (j - i, -i, i, j)
        for a, i in enumerate(involved)
        for j in involved[a + 1 :]
        if geo.revolute[i]
        and geo.revolute[j]
        and home.angle(i, j) >= _ALIGNED
        and geo.angle(i, j) < _ALIGNED
    ]
    if not pairs:
        return None
    _, _, i, j = min(pairs)
    return f"wrist singularity: joints {i + 1} and {j + 1} aligned", (i + 1, j + 1)


def _shoulder(geo: _Geometry, home: _Geometry, involved, reach) -> tuple | None:
    if 0 not in involved or not geo.revolute[0]:
        return None
    n = geo.z.shape[0]
    points = [geo.tip] + [geo.o[j] for j in range(max(1, n - 3), n)]
    for p in points:
        d = p - geo.o[0]
        off = float(np.linalg.norm(d - np.dot(d, geo.z[0]) * geo.z[0]))
        if off < _ON_LINE * reach:
            return "shoulder singularity: the tool is over the base axis of joint 1", (1,)
    return None


def _elbow(geo: _Geometry, home: _Geometry, involved, reach) -> tuple | None:
    n = geo.z.shape[0]
    for b in involved:
        if b == 0 or not geo.revolute[b]:
            continue
        for a in range(b - 1, -1, -1):
            if geo.revolute[a] and home.angle(a, b) < 1e-9 and geo.angle(a, b) < 1e-9:
                break
        else:
            continue
        nxt = next((c for c in range(b + 1, n) if geo.revolute[c]), None)
        p_next = geo.tip if nxt is None else geo.o[nxt]
        u, w = geo.o[b] - geo.o[a], p_next - geo.o[b]
        u = u - np.dot(u, geo.z[b]) * geo.z[b]  # in the plane normal to the axes
        w = w - np.dot(w, geo.z[b]) * geo.z[b]
        lu, lw = float(np.linalg.norm(u)), float(np.linalg.norm(w))
        if lu < _ON_LINE * reach or lw < _ON_LINE * reach:
            continue
        if abs(float(np.dot(geo.z[b], np.cross(u, w)))) < _ON_LINE * lu * lw:
            return f"elbow singularity: the arm is stretched or folded at joint {b + 1}", (b + 1,)
    return None
