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
