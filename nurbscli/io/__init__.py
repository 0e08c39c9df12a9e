"""Files and formats: the shell around the core (every read and write goes through here).

The contract of the package:

* waypoints: :func:`load_waypoints`; curves: :func:`load_curve`,
  :func:`write_curve`, :func:`dump_curve`, :func:`curve_document`,
  :func:`curve_from_document`; robots: :func:`load_robot`, :func:`parse_robot`;
  jobs: :func:`load_job`, :class:`Job`;
* setpoints: :func:`write_setpoints`, :func:`read_setpoints`,
  :func:`parse_setpoints`, :func:`format_setpoints`, :func:`format_rows`;
* setpoint files in any format (CSV, npz, ROS 2 JointTrajectory YAML/JSON):
  :func:`write_setpoint_file`, :func:`setpoint_file_pieces`,
  :func:`load_setpoints` (CSV or npz), :func:`format_of_output`,
  :func:`check_format_robot`, :func:`run_setpoints_name`; npz:
  :func:`npz_bytes`, :func:`parse_npz`; ROS 2: :func:`trajectory_yaml`,
  :func:`trajectory_json`, :func:`time_from_start`; the CSV's metadata as
  one mapping: :func:`metadata_document`;
* previous runs: :func:`read_end_q` (a summary's ``end_q``);
* the run folder: :func:`write_run_folder`, :func:`check_run_folder`;
* atomic output: :func:`write_text`, :func:`write_output`, :func:`write_bytes`,
  :func:`read_text`; safe YAML: :func:`load_yaml`, :func:`check_keys`;
  numbers: :func:`format_table`.
"""

from nurbscli.io.atomic import read_text, write_bytes, write_output, write_text
from nurbscli.io.curve_file import (
    curve_document,
    curve_from_document,
    dump_curve,
    load_curve,
    write_curve,
)
from nurbscli.io.job_file import Job, load_job
from nurbscli.io.numformat import format_table
from nurbscli.io.robot_file import load_robot, parse_robot
from nurbscli.io.ros_trajectory import time_from_start, trajectory_json, trajectory_yaml
from nurbscli.io.run_folder import check_run_folder, write_run_folder
from nurbscli.io.setpoint_csv import (
    PARALLEL_FORMAT_ROWS,
    format_rows,
    format_setpoints,
    metadata_document,
    parse_setpoints,
    read_setpoints,
    write_setpoints,
)
from nurbscli.io.setpoint_npz import npz_bytes, parse_npz
from nurbscli.io.setpoint_output import (
    check_format_robot,
    format_of_output,
    load_setpoints,
    run_setpoints_name,
    setpoint_file_pieces,
    write_setpoint_file,
)
from nurbscli.io.summary_file import read_end_q
from nurbscli.io.waypoint_file import load_waypoints
from nurbscli.io.yamlsafe import check_keys, load_yaml

__all__ = [
    "PARALLEL_FORMAT_ROWS",
    "Job",
    "check_format_robot",
    "format_of_output",
    "load_setpoints",
    "metadata_document",
    "npz_bytes",
    "parse_npz",
    "read_end_q",
    "run_setpoints_name",
    "setpoint_file_pieces",
    "time_from_start",
    "trajectory_json",
    "trajectory_yaml",
    "write_setpoint_file",
    "format_rows",
    "check_keys",
    "check_run_folder",
    "curve_document",
    "curve_from_document",
    "dump_curve",
    "format_setpoints",
    "format_table",
    "load_curve",
    "load_job",
    "load_robot",
    "load_waypoints",
    "load_yaml",
    "parse_robot",
    "parse_setpoints",
    "read_setpoints",
    "read_text",
    "write_bytes",
    "write_curve",
    "write_output",
    "write_run_folder",
    "write_setpoints",
    "write_text",
]
