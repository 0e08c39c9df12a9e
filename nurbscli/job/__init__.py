"""The job layer: stages composed into typed results (computing only; ``io`` writes).

* :func:`interpolate` (a curve, optionally a robot -> :class:`Interpolation`),
  :class:`SchedulerOptions`, :func:`check_scheduler_options`;
* :func:`fit_file` (a waypoint file to a Fit, its warnings printed at their
  lines), :func:`parse_fit_options`, :func:`warning_text`, :func:`warning_lines`,
  :func:`fit_progress` (a bar on a terminal for long fits);
* :func:`run_job` (a job file's whole run -> :class:`RunResult`);
* :func:`stop_turn`, :class:`Turn`, :func:`turn_limits` (the rest-to-rest
  reorientation at a stop, its joints and limits);
* :class:`Summary`, :class:`JointSummary`, :class:`ConstantFeedSummary`,
  :func:`human_line`, :func:`run_line` (the figures of merit and their lines);
* :func:`parse_limits`, :func:`parse_value` (option values through the unit parser,
  inside the limits' physical :data:`RANGES`), :func:`parse_count`,
  :func:`planner_settings` (``max_setpoints``).
"""

from nurbscli.job.fit_stage import fit_file, parse_fit_options, warning_lines, warning_text
from nurbscli.job.interpolation import (
    Interpolation,
    SchedulerOptions,
    check_scheduler_options,
    interpolate,
    setpoint_meta,
)
from nurbscli.job.options import (
    RANGES,
    parse_angular,
    parse_count,
    parse_limits,
    parse_value,
    planner_settings,
)
from nurbscli.job.orientation_stage import OrientationJob, PieceFrames, orientation_job
from nurbscli.job.progress_bar import fit_progress
from nurbscli.job.runner import RunResult, constant_feed_run, run_job
from nurbscli.job.summary import (
    ConstantFeedSummary,
    JointExtreme,
    JointSummary,
    Summary,
    binding_masks,
    binding_shares,
    binding_spans,
    feed_fluctuation,
    human_line,
    run_line,
    servo_differences,
    summarize,
)
from nurbscli.job.turn_stage import Turn, stop_turn, turn_limits

__all__ = [
    "Turn",
    "stop_turn",
    "turn_limits",
    "OrientationJob",
    "PieceFrames",
    "orientation_job",
    "RANGES",
    "ConstantFeedSummary",
    "Interpolation",
    "JointExtreme",
    "JointSummary",
    "RunResult",
    "SchedulerOptions",
    "Summary",
    "binding_masks",
    "binding_shares",
    "binding_spans",
    "check_scheduler_options",
    "constant_feed_run",
    "feed_fluctuation",
    "fit_file",
    "fit_progress",
    "human_line",
    "interpolate",
    "parse_fit_options",
    "parse_count",
    "parse_angular",
    "parse_limits",
    "parse_value",
    "planner_settings",
    "run_job",
    "run_line",
    "servo_differences",
    "setpoint_meta",
    "summarize",
    "warning_lines",
    "warning_text",
]
