"""Numeric tolerances and constants, each with the reason for its value."""

# Interpolation of waypoints must hold to round-off of the path's size.
FIT_RESIDUAL_REL = 1e-9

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

# Planning grid: nodes per radius of curvature, so a quintic Hermite map
# s -> u between nodes is exact to ~1e-12 of the step (error ~ (h*kappa)^6).
GRID_PER_RADIUS = 4.0

# Gauss nodes per grid interval: intervals are tiny, 5 nodes are exact to
# degree 9, far below round-off there.
GRID_GAUSS_NODES = 5

# Memory guard: the grid and its constraint rows grow linearly with nodes.
GRID_MAX_NODES = 4_000_000

# Grid spacing relative to the servo step vmax*T: finer spacing gains
# nothing for the time-optimal profile and costs time.
GRID_STEPS_PER_NODE = 2.0

# Fixed-point rounds of the vectorized forward/backward scans when the
# acceleration bounds depend on the speed (centripetal, joint terms).
SCAN_ROUNDS = 12

# A limit "binds" at a setpoint when the value is within this fraction of it.
BIND_FRACTION = 0.01

# The lower-bound planner's grid is this many times finer than the planning
# grid, so its discretization error sits below the 1 % optimality figure.
BOUND_GRID_REFINE = 2.0

# Share of the local node spacing added to the one-step window in which the
# smallest radius of curvature is sought for the chord limit. 0: the window
# is exactly one step; curvature peaks between nodes are caught by the true
# chord check and re-planned, which keeps the feed within ~0.5 % of optimal
# instead of the ~2 % a spacing-wide safety band costs.
WINDOW_SPACING_SHARE = 0.0
