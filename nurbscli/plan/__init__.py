"""Feed planning: from a curve and limits to period-locked servo setpoints.

The contract of the package:

* values: :class:`Limits` (Cartesian limits), :class:`PlannerSettings`
  (tunables), :class:`Setpoints` (the samples), :class:`Plan` (what the
  look-ahead produced), :class:`PathGrid` (the planning grid);
* constraints: :class:`PathLimit` (a source of limits with a check of the
  samples, e.g. the joints), :class:`AccelConstraint` (s'' bounds per node),
  :class:`LinearBounds`, :class:`CirclePolygon`, :class:`SpeedLimit`,
  :class:`JerkBounds` (jerk rows per node, e.g. a joint's jerk),
  :class:`PathConstraints`, :class:`Violations`; the checks of the samples
  :func:`cartesian_violations`, :func:`speed_violations`, :func:`jerk_violations`;
* schedulers: :func:`interpolate_lookahead` (time-optimal, every limit
  verified on the samples) and :func:`interpolate_paper` (the seed paper's
  baseline); :func:`time_optimal_bound` (the summary's lower bound);
* the approach move: :func:`plan_approach` (a synchronized, time-optimal,
  jerk-limited joint-space line, :class:`JointMove`), :func:`double_s`
  (:class:`DoubleS`), :func:`line_limits`.
* the jerk-limited plan (subpackage ``jerk``): :func:`plan_jerk` on a
  :class:`JerkProblem` to a :class:`JerkPlan` (its :class:`JerkProfile`),
  :func:`slp_on_nodes` (:class:`NodePlan`, :func:`interval_time`, interval
  kind :data:`NORMAL`), the line's analytic :class:`DoubleSProfile` and
  :func:`double_s_duration`;
* guards: :func:`check_schedule` (refuse a schedule too large before any
  work: :class:`ScheduleTooLarge`), :func:`setpoint_estimate`,
  :func:`node_estimate`, :func:`shortest_duration`.

Modules: ``limits``, ``settings``, ``constraints``, ``grid`` (the grid and
the s -> u map), ``topp`` (the phase-plane prefix scans), ``profile``
(the acceleration-limited time profile), ``feed_profile`` (the feed:
TOPP, or with jmax the jerk-limited plan of the subpackage ``jerk``),
``chord_limit``, ``sampler``, ``lookahead``, ``bound``, ``paper``,
``setpoints``, ``approach``, ``guards``, ``reorientation`` (a rest-to-rest
turn at a stop: :func:`rest_to_rest`).
"""

from nurbscli.plan.angular_limits import AngularLimits, OrientationLimit, alpha_rows, fd_rates
from nurbscli.plan.approach import DoubleS, JointMove, double_s, line_limits, plan_approach
from nurbscli.plan.bound import time_optimal_bound
from nurbscli.plan.chord_limit import (
    ChordPoints,
    chord_limit,
    chord_points,
    chord_speed_limit,
    chord_speeds,
    peak_curvature,
)
from nurbscli.plan.constraints import (
    AccelConstraint,
    CirclePolygon,
    JerkBounds,
    LinearBounds,
    PathConstraints,
    PathLimit,
    SpeedLimit,
    Violations,
    accel_interval,
    accel_polygon,
)
from nurbscli.plan.grid import PathGrid, build_grid, param_derivatives
from nurbscli.plan.guards import (
    ScheduleTooLarge,
    check_schedule,
    node_estimate,
    setpoint_estimate,
    shortest_duration,
)
from nurbscli.plan.jerk import (
    NORMAL,
    DoubleSProfile,
    JerkPlan,
    JerkProblem,
    JerkProfile,
    NodePlan,
    double_s_duration,
    interval_time,
    plan_jerk,
    slp_on_nodes,
)
from nurbscli.plan.limits import Limits
from nurbscli.plan.lookahead import (
    Plan,
    grid_spacing,
    interpolate_lookahead,
)
from nurbscli.plan.paper import interpolate_paper, paper_chord_estimate
from nurbscli.plan.profile import Profile, profile_from_speed
from nurbscli.plan.reorientation import (
    DEFAULT_ALPHAMAX,
    DEFAULT_WMAX,
    TurnProfile,
    rest_to_rest,
    trapezoid_time,
)
from nurbscli.plan.rows import SetpointRows, take_rows
from nurbscli.plan.setpoints import Setpoints
from nurbscli.plan.settings import DEFAULT_PLANNER, JerkSettings, PlannerSettings
from nurbscli.plan.topp import (
    affine_min_scan,
    max_velocity_curve,
    min_plus_scan,
    plan_speed,
    variable_min_filter,
)
from nurbscli.plan.verify import cartesian_violations, jerk_violations, speed_violations

__all__ = [
    "DEFAULT_PLANNER",
    "AccelConstraint",
    "CirclePolygon",
    "DoubleS",
    "DoubleSProfile",
    "JerkPlan",
    "JerkProblem",
    "JerkProfile",
    "NORMAL",
    "NodePlan",
    "JointMove",
    "AngularLimits",
    "Limits",
    "JerkBounds",
    "JerkSettings",
    "OrientationLimit",
    "alpha_rows",
    "fd_rates",
    "DEFAULT_ALPHAMAX",
    "DEFAULT_WMAX",
    "TurnProfile",
    "rest_to_rest",
    "trapezoid_time",
    "LinearBounds",
    "PathConstraints",
    "PathGrid",
    "PathLimit",
    "Plan",
    "PlannerSettings",
    "Profile",
    "ScheduleTooLarge",
    "SetpointRows",
    "Setpoints",
    "SpeedLimit",
    "Violations",
    "accel_interval",
    "accel_polygon",
    "affine_min_scan",
    "build_grid",
    "cartesian_violations",
    "double_s_duration",
    "interval_time",
    "plan_jerk",
    "slp_on_nodes",
    "check_schedule",
    "ChordPoints",
    "chord_limit",
    "chord_points",
    "chord_speeds",
    "chord_speed_limit",
    "grid_spacing",
    "interpolate_lookahead",
    "interpolate_paper",
    "jerk_violations",
    "speed_violations",
    "max_velocity_curve",
    "min_plus_scan",
    "node_estimate",
    "paper_chord_estimate",
    "param_derivatives",
    "peak_curvature",
    "plan_speed",
    "profile_from_speed",
    "setpoint_estimate",
    "shortest_duration",
    "take_rows",
    "time_optimal_bound",
    "variable_min_filter",
    "double_s",
    "line_limits",
    "plan_approach",
]
