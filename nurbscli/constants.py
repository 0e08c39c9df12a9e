"""Numeric tolerances and constants, each with the reason for its value."""

# Gauss-Legendre nodes per knot sub-interval: 8 nodes integrate a degree-15
# polynomial exactly, far beyond what |C'(u)| of a cubic needs at our splits.
GAUSS_NODES = 8

# Sub-intervals per knot span for the arc-length table; the table is refined
# further by the scheduler's grid, this is only the coarse skeleton.
ARC_TABLE_SUBDIV = 16

# Newton iterations for s -> u: quadratic convergence from a Hermite guess
# reaches machine precision in two or three steps.
ARC_NEWTON_ITERS = 3

# Largest number of nodes a YAML document may expand to (alias bombs).
YAML_MAX_NODES = 2_000_000

# Planning margin on the chord tolerance (issue: tol' = tol*(1 - 1e-3)), so
# that round-off and the discrete grid never push the true error over tol.
CHORD_TOL_MARGIN = 1e-3

# Verification slack on limits measured by finite differences of samples.
LIMIT_CHECK_SLACK = 0.01

# Re-planning rounds after a chord-error violation before giving up (exit 1).
REPLAN_ROUNDS = 6

# Edges of the inscribed polygon that turns |a| <= amax (tangential and
# centripetal together) into linear (s'', s'^2) bounds; vertices sit on the
# pure-tangential and pure-centripetal axes, so the loss elsewhere is at most
# 1 - cos(pi / (2*16)) = 0.5 %.
ACCEL_POLYGON_EDGES = 16

# The feed below which a joint-limited path counts as singular.
SINGULAR_FEED_FRACTION = 1e-3

# Planning grid: nodes per radius of curvature, so the quintic Hermite map
# s -> u between nodes keeps the feed fluctuation below 1e-7 even on noisy
# taught paths (4 nodes per radius left 9.5e-7 there, too close to 1e-6).
GRID_PER_RADIUS = 8.0

# Gauss nodes per grid interval: intervals are tiny, 3 nodes are exact to
# degree 5, their error ~h^6 is far below round-off there.
GRID_GAUSS_NODES = 3

# Memory guard: the grid and its constraint rows grow linearly with nodes.
GRID_MAX_NODES = 4_000_000

# Grid spacing relative to the servo step vmax*T, where the curvature lets
# it be that coarse (GRID_PER_RADIUS rules elsewhere): 8 steps a node keep the
# duration of the 400 m benchmark path within 0.005 % of a 2-step grid's
# (vmax, amax and jmax cases alike) at a quarter of the planning cost.
GRID_STEPS_PER_NODE = 8.0

# Fixed-point rounds of the vectorized forward/backward scans when the
# acceleration bounds depend on the speed (centripetal, joint terms).
SCAN_ROUNDS = 12

# A limit "binds" at a setpoint when the value is within this fraction of it.
BIND_FRACTION = 0.01

# The lower-bound planner's grid is this many times finer than the planning
# grid, so its discretization error sits below the 1 % optimality figure.
BOUND_GRID_REFINE = 2.0


# --- robot model and inverse kinematics (nurbscli/robot.py, nurbscli/ik/) ---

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

# True chord error: Newton steps stop on a segment once a step is below this
# share of its parameter span (the distance's error is then ~ its square).
CHORD_NEWTON_CONVERGED = 1e-6
CHORD_NEWTON_STEPS = 8

# Newton steps on the cubic whose root maximizes the offset |t(1-t)(A - t(A+B))|:
# the start is exact on a planar segment and off by the torsion's tiny share
# on a twisted one. Newton squares the error in t, and the offset's value
# errs by the square of that, so after one step of size h the value is
# within ~h^4 (relative); segments with h > HERMITE_CONVERGED (value error
# ~1e-16 at the bound) are redone from probes.
HERMITE_NEWTON_STEPS = 1
HERMITE_CONVERGED = 1e-4

# Joint limits are verified on the polished joint setpoints; a segment is
# re-planned when a finite-difference rate exceeds its limit by more than
# this (below the 1 % acceptance slack, so the output stays inside it).
JOINT_CHECK_MARGIN = 0.005

# With the jerk filter, |a| (centripetal included) is verified on the samples
# and the feed capped where the second differences exceed amax by more than
# this (under the 1 % acceptance slack).
CARTESIAN_CHECK_MARGIN = 0.005

# joints_at accepts an interpolated setpoint without a Newton step when both
# residuals are below these (100x under IK_POSITION_TOL/IK_OPTIMALITY_TOL):
# the cubic Hermite error on a 1 mm grid is a smooth ~1e-12..1e-10 bump per
# interval, 1e-11 rad of it is 2.5e-6 rad/s^2 at a 2 ms period.
IK_POLISH_POSITION_TARGET = 1e-11
IK_POLISH_OPTIMALITY_TARGET = 1e-11

# The TOPP passes stop once no node's squared speed moves by more than this
# share of the largest: 1e-10 in b is 5e-11 in speed, far below any check.
SCAN_CONVERGED = 1e-10

# Steps per block of the two-level affine-min prefix scan: log2 of it
# whole-array steps, plus a short scan over the blocks' totals (32 measured
# ~15 % faster than 256 on 1e5 nodes).
SCAN_BLOCK = 32

# Nodes per knot span at least: the curvature of a taught (noisy) path varies
# on the scale of its waypoint spacing, and a sparser grid misses its peaks.
GRID_PER_SPAN = 8

# Deepest YAML nesting accepted: every project file is a few levels deep;
# libyaml parses any depth, and deeper documents are hostile or broken.
YAML_MAX_DEPTH = 64

# Nodes per e-fold change of |C'(u)| within a knot span: next to a near-cusp
# the parameter speed collapses and u(s) needs nodes where kappa alone
# would not ask for them.
GRID_PER_SPEED_FOLD = 64

# Starting points probed for the cubic offset's maximum on the few segments
# where it may have two local maxima on [0, 1] (S-shaped) or the direct
# Newton did not converge; 7 probes put Newton in the right basin (15 gave
# the same maxima on the test corpus).
HERMITE_PROBES = 7

# Gauss nodes for the arc of one servo step (split at knots, so |C'| is
# smooth on it): exact to degree 7; 1e-15 m on millimetre steps of a
# rational circle, where 3 nodes left 1e-14.
SEGMENT_GAUSS_NODES = 4

# The summary line says how far the robot at home is from the first waypoint
# when it is more than this: the robot must be brought there first.
START_DISTANCE_NOTE = 1e-3

# CSV coordinates are metres unless --units says otherwise; beyond this
# (metres, larger than any arm's workspace) they are probably millimetres.
CSV_METRES_NOTE = 10.0

# Grid intervals by which the raw cruise of a short jerk-limited move must
# outlast the filter length (nurbscli.plan.lookahead._plan_profile): the
# grid's partial intervals at the ends of the acceleration stretch the
# needed filter by up to about one interval.
SHORT_MOVE_CRUISE_INTERVALS = 2.0
