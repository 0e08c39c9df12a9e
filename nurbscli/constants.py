"""The constants that are truly global, each with the reason for its value.

The planner's tunables are :class:`nurbscli.plan.PlannerSettings`; numerical
constants of one method live beside it (e.g. ``nurbscli.curve.chord``).
"""

# Verification slack on limits measured by finite differences of samples.
LIMIT_CHECK_SLACK = 0.01

# The feed below which a joint-limited path counts as singular.
SINGULAR_FEED_FRACTION = 1e-3

# A limit "binds" at a setpoint when the value is within this fraction of it.
BIND_FRACTION = 0.01

# Orthonormality of a base/tool rotation given as a matrix: rpy input is exact
# to round-off; 1e-9 still admits a matrix typed with ten significant digits.
RIGID_TRANSFORM_TOL = 1e-9

# IK acceptance: tool-point position residual [m] and optimality residual (the
# criterion's Lagrangian gradient in range-normalized joint units) that every
# grid point and setpoint must meet. 1e-9 m is 1000x below the 2 um chord
# tolerance of the paper and keeps 2nd differences at 2 ms far below 1 rad/s^2.
IK_POSITION_TOL = 1e-9
IK_OPTIMALITY_TOL = 1e-9

# Newton stops when both residuals are below these targets: quadratic
# convergence gets there in one step from 1e-7, and 1000x margin under the
# acceptance tolerance keeps the joint path free of iteration noise.
IK_NEWTON_POSITION_TARGET = 1e-12
IK_NEWTON_OPTIMALITY_TARGET = 1e-12

# Newton iterations per solve; a continuation step from a secant predictor
# needs 2-4, anything that has not converged after 10 is a failed step that
# is retried with sub-steps.
IK_NEWTON_MAX_ITER = 10

# Joint-limit barrier of the IK criterion: zero (with three zero derivatives)
# farther than this fraction of the joint range from a limit, so the optimum
# at the home pose is home itself ...
IK_BARRIER_MARGIN = 0.05
# ... and its weight against 1/2 ((q - home)/range)^2: strong enough to hold a
# joint off its limit against the position constraint, weak enough to bend
# the optimum only inside the margin.
IK_BARRIER_WEIGHT = 1e-2

# Largest joint move per continuation step or Newton iteration, as a fraction
# of the joint range; a bigger one is a branch jump and is retried with
# sub-steps (a 16 mm skeleton step normally moves a joint < 1 % of its range).
IK_MAX_STEP_FRACTION = 0.05

# Skeleton spacing [m] of the continuation along the path: the skeleton is
# tracked step by step, the grid points between are interpolated from it
# (error ~ 5 h^4 q'''' / 384 ~ 1e-10 rad) and polished by one Newton step.
IK_SKELETON_STEP = 8e-3

# Skeleton steps per lane of the vectorized sweep (lanes are swept together
# and chained by a consistency check); a single lane up to IK_SINGLE_LANE_STEPS.
IK_LANE_STEPS = 16
IK_SINGLE_LANE_STEPS = 64

# Step [m] of the straight-line continuations from the home pose (to the
# path start, and to each lane start); failed steps are halved up to 6 times.
IK_HOMOTOPY_STEP = 5e-2

# Two optima at the same point are the same branch when they agree to this
# fraction of each joint range (distinct branches differ by O(0.1)).
IK_CONSISTENCY_TOL = 1e-6

# A polished grid point or setpoint may move at most this fraction of the
# joint range away from its interpolated guess (guesses are ~1e-10 off).
IK_POLISH_JUMP_TOL = 1e-3

# Position Jacobian smallest singular value, relative to the robot's reach,
# below which a point is singular: joint speeds of 1e6 x the path speed per
# reach, and a KKT condition number ~1e12 that leaves no digits for 1e-9.
IK_SINGULAR_SIGMA_REL = 1e-6

# joints_at accepts an interpolated setpoint without a Newton step when both
# residuals are below these (100x under IK_POSITION_TOL/IK_OPTIMALITY_TOL):
# the cubic Hermite error on a 1 mm grid is a smooth ~1e-12..1e-10 bump per
# interval, 1e-11 rad of it is 2.5e-6 rad/s^2 at a 2 ms period.
IK_POLISH_POSITION_TARGET = 1e-11
IK_POLISH_OPTIMALITY_TARGET = 1e-11

# The summary line says how far the robot at home is from the first waypoint
# when it is more than this: the robot must be brought there first.
START_DISTANCE_NOTE = 1e-3
