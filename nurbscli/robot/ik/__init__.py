"""Inverse kinematics along a path: the tool point, and the tool frame per the robot's task.

The task is the tool point's position x (3 constraints) and, when the
commanded tool frame R is given (``solve_path(..., orientations)``), the
orientation components of the robot's ``task``: none, the yaw about the base
z (a SCARA), the pitch about the last joint's axis (a planar arm), the tool
z axis with the spin about it free ('axis', 2 constraints) or the full frame
(3); m = 3..6 constraints r(q) = 0 in all. An arm with n > m joints is
redundant for its task, so each point's joints are defined as the optimum of
one criterion, solved tightly:

    minimise  f(q) = 1/2 sum_j ((q_j - home_j) / r_j)^2
                     + mu sum_j [ beta((q_j - lo_j) / r_j) + beta((hi_j - q_j) / r_j) ]
    subject to r(q) = 0,  r = (p(q) - x, L e(q, R)),

with r_j = hi_j - lo_j the joint range, mu = barrier_weight, m =
barrier_margin (fields of :class:`IKSettings`) and the barrier
beta(d) = (m - d)^4 / (m^3 d) for d < m, 0 otherwise: C3, convex, zero with
three zero derivatives at d = m (so the optimum at the home pose is home
itself) and infinite at a limit (so every joint stays strictly inside its
limits). With n = m (a 6-axis arm and the full pose) the constraints alone
fix the joints, and the criterion only picks the branch, the one followed
from the start.

The orientation rows e (:mod:`~nurbscli.robot.ik.orientation`) are
components of the vee of the skew part of R_fk R_cmd^T (the rotation vector
to first order; |e| = sin of the angle, zero exactly when the frames agree),
or of c_3 x f_3 for 'axis', scaled by the robot's reach L so that every row
is a length. Each row is a sum of dot products of commanded vectors with the
chain's last frame axes, which gives its Jacobian and its exact second
derivatives in closed form with the same structure as the position's.

Each point is solved by Newton's method on the KKT system

    [ H_f + sum_k lam_k d2r_k/dq2   J^T ] [ dq      ]     [ grad f ]
    [ J                             0   ] [ lam_new ] = - [ r      ]

to position and orientation residuals <= newton_position_target (m, rad)
and optimality residual (max_j r_j |grad f + J^T lam|_j) <=
newton_optimality_target, with the exact second derivatives of the chain
(d2p/dq_a dq_b = z_a x J_b for a <= b, a revolute; z_b . W z_a for the
orientation rows), so the joint path is the optimum itself and not
iteration noise; the (n, n) block is augmented by rho J^T J and factored by
Cholesky, the m x m Schur complement gives the multipliers.

The solution is followed along the path by continuation from home: a
straight approach from the home pose to the first point (the frame turned
about one axis alongside), then a skeleton of the path (every
skeleton_step) tracked step by step with a secant predictor. To vectorize
the sweep the skeleton is cut into lanes swept side by side; every lane
starts from a continuation from home, and lanes are chained by a
consistency check (a lane whose start disagrees with its predecessor's end
is re-swept from that end), so the result is the continuation from home
along the path itself. The grid points between skeleton points are
interpolated (quintic Hermite in q, q_s and the C2 spline's q_ss) and
polished by at least one Newton step. dq/ds is the exact sensitivity of the
optimum, [H J^T; J 0] [q_s; lam_s] = [0; -dr/ds] (dx/ds from a C2 spline of
the positions, the frame's angular velocity omega_s from one of the
rotation matrices' entries, or given), solved with the Newton step's
factors; d2q/ds2 is the slope of the C2 spline through q_s. Joints at
setpoints are interpolated on the grid the same way and confirmed by one
evaluation; Newton polishes the few the interpolation does not satisfy.

A last revolute joint whose axis the tool point lies on (a 6-axis arm with
the tool point on the flange axis) cannot move the tool point: without
orientation rows, or with 'axis' along that joint's axis, it decouples from
the KKT system, its step is -grad f / H_f and its q_s is 0.

Failures at a point of the path are :class:`PathPointError` (exit 1), with
the point's index, arc length, position, the kind of failure and the joints
concerned; singular points name the kind (wrist: two joint axes aligned,
shoulder: the tool over the base axis, elbow: the arm stretched or folded).

Everything is SI (m, rad, s) with the sample axis first in the public API;
internally arrays are component-major, (n, N), so each joint or vector
component is one contiguous (N,) row.

Modules: :mod:`~nurbscli.robot.ik.settings` (:class:`IKSettings`),
:mod:`~nurbscli.robot.ik.criterion` (the criterion),
:mod:`~nurbscli.robot.ik.problem` (robot, criterion, task and settings as one
value), :mod:`~nurbscli.robot.ik.orientation` (the orientation rows),
:mod:`~nurbscli.robot.ik.targets` (per-point targets: position and
commanded frame), :mod:`~nurbscli.robot.ik.jacobian` (the task Jacobian,
its sigma_min, the least-squares multiplier),
:mod:`~nurbscli.robot.ik.symsolve` (small symmetric solves per point),
:mod:`~nurbscli.robot.ik.kkt` (the KKT step's linear algebra),
:mod:`~nurbscli.robot.ik.evaluation` (the chain and criterion at points),
:mod:`~nurbscli.robot.ik.newton` (Newton over points),
:mod:`~nurbscli.robot.ik.continuation` (from home, along lanes),
:mod:`~nurbscli.robot.ik.path` (:func:`solve_path`: skeleton and lanes),
:mod:`~nurbscli.robot.ik.polish` (the grid between skeleton points),
:mod:`~nurbscli.robot.ik.splines`, :mod:`~nurbscli.robot.ik.setpoint_joints`
(:func:`joints_at`), :mod:`~nurbscli.robot.ik.feed` (joint-limited feed),
:mod:`~nurbscli.robot.ik.jointpath` (:class:`JointPath`),
:mod:`~nurbscli.robot.ik.diagnose` (error messages) and
:mod:`~nurbscli.robot.ik.singularity` (what kind of singularity).
"""

from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.diagnose import PathPointError
from nurbscli.robot.ik.evaluation import task_hessian, task_terms
from nurbscli.robot.ik.feed import feed_limit_from_joints, singular_check
from nurbscli.robot.ik.jacobian import jacobian_array, sigma_min
from nurbscli.robot.ik.jointpath import JointPath
from nurbscli.robot.ik.kkt import chain_hessian
from nurbscli.robot.ik.path import solve_path
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.setpoint_joints import joints_at
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.ik.splines import hermite, spline_second, spline_slopes
from nurbscli.robot.ik.targets import pack, rotation_rates

__all__ = [
    "Criterion",
    "IKSettings",
    "JointPath",
    "PathPointError",
    "Problem",
    "chain_hessian",
    "feed_limit_from_joints",
    "hermite",
    "jacobian_array",
    "joints_at",
    "pack",
    "rotation_rates",
    "sigma_min",
    "singular_check",
    "solve_path",
    "spline_second",
    "spline_slopes",
    "task_hessian",
    "task_terms",
]
