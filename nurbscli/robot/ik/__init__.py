"""Inverse kinematics of the tool-point position along a path.

The task is the tool point's position x (3 constraints); an arm with n > 3
joints is redundant for it, so each point's joints are defined as the optimum
of one criterion, solved tightly:

    minimise  f(q) = 1/2 sum_j ((q_j - home_j) / r_j)^2
                     + mu sum_j [ beta((q_j - lo_j) / r_j) + beta((hi_j - q_j) / r_j) ]
    subject to p(q) = x,

with r_j = hi_j - lo_j the joint range, mu = barrier_weight, m =
barrier_margin (fields of :class:`IKSettings`) and the barrier beta(d) = (m - d)^4 / (m^3 d) for d < m,
0 otherwise: C3, convex, zero with three zero derivatives at d = m (so the
optimum at the home pose is home itself) and infinite at a limit (so every
joint stays strictly inside its limits).

Each point is solved by Newton's method on the KKT system

    [ H_f + sum_k lam_k d2p_k/dq2   J^T ] [ dq      ]     [ grad f ]
    [ J                             0   ] [ lam_new ] = - [ p - x  ]

to position residual <= newton_position_target and optimality residual
(max_j r_j |grad f + J^T lam|_j) <= newton_optimality_target, with the
exact second derivatives of the chain (d2p/dq_a dq_b = z_a x J_b for a <= b,
a revolute), so the joint path is the optimum itself and not iteration noise.

The solution is followed along the path by continuation from home: a
straight approach from the home pose to the first point, then a skeleton of
the path (every skeleton_step) tracked step by step with a secant
predictor. To vectorize the sweep the skeleton is cut into lanes swept side
by side; every lane starts from a continuation from home, and lanes are
chained by a consistency check (a lane whose start disagrees with its
predecessor's end is re-swept from that end), so the result is the
continuation from home along the path itself. The grid points between
skeleton points are interpolated (quintic Hermite in q, q_s and the C2
spline's q_ss) and polished by at least one Newton step. dq/ds is the exact
sensitivity of the optimum, [H J^T; J 0] [q_s; lam_s] = [0; dx/ds] (dx/ds
from a C2 spline of the positions), solved with the Newton step's factors;
d2q/ds2 is the slope of the C2 spline through q_s. Joints at setpoints are
interpolated on the grid the same way and confirmed by one evaluation;
Newton polishes the few the interpolation does not satisfy.

A last revolute joint whose axis the tool point lies on (a 6-axis arm with
the tool point on the flange axis) cannot move the tool point: it decouples
from the KKT system, its step is -grad f / H_f and its q_s is 0.

Everything is SI (m, rad, s) with the sample axis first in the public API;
internally arrays are component-major, (n, N), so each joint or vector
component is one contiguous (N,) row.

Modules: :mod:`~nurbscli.robot.ik.criterion` (the criterion), :mod:`~nurbscli.robot.ik.kkt`
(the KKT step's linear algebra), :mod:`~nurbscli.robot.ik.newton` (Newton over
points), :mod:`~nurbscli.robot.ik.continuation` (from home, along lanes),
:mod:`~nurbscli.robot.ik.path` (:func:`solve_path`: skeleton and lanes),
:mod:`~nurbscli.robot.ik.polish` (the grid between skeleton points),
:mod:`~nurbscli.robot.ik.splines`, :mod:`~nurbscli.robot.ik.setpoint_joints`
(:func:`joints_at`), :mod:`~nurbscli.robot.ik.feed` (joint-limited feed),
:mod:`~nurbscli.robot.ik.jointpath` (:class:`JointPath`) and
:mod:`~nurbscli.robot.ik.diagnose` (error messages).
"""

from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.diagnose import PathPointError
from nurbscli.robot.ik.feed import feed_limit_from_joints, singular_check
from nurbscli.robot.ik.jointpath import JointPath
from nurbscli.robot.ik.kkt import chain_hessian, jacobian_array, sigma_min
from nurbscli.robot.ik.path import solve_path
from nurbscli.robot.ik.setpoint_joints import joints_at
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.ik.splines import hermite, spline_second, spline_slopes

__all__ = [
    "Criterion",
    "IKSettings",
    "JointPath",
    "PathPointError",
    "chain_hessian",
    "feed_limit_from_joints",
    "hermite",
    "jacobian_array",
    "joints_at",
    "sigma_min",
    "singular_check",
    "solve_path",
    "spline_second",
    "spline_slopes",
]
