"""The constants that are truly global, each with the reason for its value.

The planner's tunables are :class:`nurbscli.plan.PlannerSettings`; numerical
constants of one method live beside it (e.g. ``nurbscli.curve.chord``).
"""

# Verification slack on limits measured by finite differences of samples.
LIMIT_CHECK_SLACK = 0.01

# A limit "binds" at a setpoint when the value is within this fraction of it.
BIND_FRACTION = 0.01

# Orthonormality of a base/tool rotation given as a matrix: rpy input is exact
# to round-off; 1e-9 still admits a matrix typed with ten significant digits.
RIGID_TRANSFORM_TOL = 1e-9

# The summary line says how far the robot at home is from the first waypoint
# when it is more than this: the robot must be brought there first.
START_DISTANCE_NOTE = 1e-3

# The largest coordinate a waypoint, a control point or a setpoint may have [m]:
# a thousand kilometres is past any workspace, and keeps the coordinates' spread
# within double precision of the 1 nm the fit merges at (1e6 / 1e-9 = 1e15).
MAX_COORDINATE = 1e6

# A curve file's weights may span at most this ratio (largest / smallest):
# rational curves of practice stay within 1e3; past 1e5 the curve bends into
# near-cusps that take the planner seconds and gigabytes (a weight of 1e-6 at
# an end of the demo curve: 21 s; one of 1e12 took 7 s and 1.5 GB to fail).
MAX_WEIGHT_RATIO = 1e4

# A knot span shorter than this share of the domain (and not zero) is round-off
# of a repeated knot: the parameter's derivatives would overflow across it.
MIN_KNOT_SPAN = 1e-12

# A path shorter than this [m] has no length to plan: the fit merges points closer.
MIN_PATH_LENGTH = 1e-9
