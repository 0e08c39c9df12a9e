"""Files and formats: the shell around the core (every read and write goes through here).

The contract of the package:

* waypoints: :func:`load_program` (a :class:`WaypointFile`: the taught program,
  formats 1 and 2, and each waypoint's line), :func:`load_waypoints`; curves: :func:`load_curve`,
  :func:`write_curve`, :func:`dump_curve`, :func:`curve_document`,
  :func:`curve_from_document`; robots: :func:`load_robot`, :func:`parse_robot`;
  jobs: :func:`load_job`, :class:`Job`;
* setpoints: :func:`write_setpoints`, :func:`read_setpoints`,
  :func:`parse_setpoints`, :func:`format_setpoints`, :func:`format_rows`;
* setpoint files in any format (CSV, npz, ROS 2 JointTrajectory YAML/JSON):
  :func:`write_setpoint_file`, :func:`setpoint_file_pieces`,
  :func:`load_setpoints` (CSV or npz), :func:`format_of_output`,
  :func:`check_format_robot`, :func:`run_setpoints_name`; npz:
  :func:`npz_bytes`, :func:`npz_pieces`, :func:`parse_npz`; ROS 2: :func:`trajectory_yaml`,
  :func:`trajectory_json`, :func:`time_from_start`; the CSV's metadata as
  one mapping: :func:`metadata_document`;
* previous runs: :func:`read_end_q` (a summary's ``end_q``);
* the run folder: :func:`write_run_folder`, :func:`check_run_folder`;
* atomic output: :func:`write_text`, :func:`write_output`, :func:`write_bytes`,
  :func:`read_text`, :func:`display_path`; safe YAML: :func:`load_yaml`, :func:`check_keys`;
  numbers: :func:`format_table`, :func:`format_columns`; the curve file's bulk text:
  :func:`curve_text_yaml`, :func:`curve_text_json` (what ``safe_dump`` and
  ``json.dumps(indent=1)`` write, byte for byte).
"""

from nurbscli.io.atomic import display_path, read_text, write_bytes, write_output, write_text
from nurbscli.io.curve_file import (
    curve_document,
    curve_from_document,
    dump_curve,
    load_curve,
    write_curve,
)
from nurbscli.io.curve_text import json_text as curve_text_json
from nurbscli.io.curve_text import yaml_text as curve_text_yaml
from nurbscli.io.job_file import Job, load_job
from nurbscli.io.numformat import format_columns, format_table
from nurbscli.io.robot_file import load_robot, parse_robot
from nurbscli.io.ros_trajectory import time_from_start, trajectory_json, trajectory_yaml
from nurbscli.io.run_folder import check_run_folder, write_run_folder
from nurbscli.io.setpoint_csv import (
    format_rows,
    format_setpoints,
    metadata_document,
    parse_setpoints,
    read_setpoints,
    write_setpoints,
)
from nurbscli.io.setpoint_npz import npz_bytes, npz_pieces, parse_npz
from nurbscli.io.setpoint_output import (
    check_format_robot,
    format_of_output,
    load_setpoints,
    run_setpoints_name,
    setpoint_file_pieces,
    write_setpoint_file,
)
from nurbscli.io.summary_file import read_end_q
from nurbscli.io.waypoint_file import WaypointFile, load_program, load_waypoints
from nurbscli.io.yamlsafe import check_keys, load_yaml, safe_dump

__all__ = [
    "Job",
    "WaypointFile",
    "check_format_robot",
    "format_of_output",
    "load_setpoints",
    "metadata_document",
    "npz_bytes",
    "npz_pieces",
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
    "curve_text_json",
    "curve_text_yaml",
    "display_path",
    "dump_curve",
    "format_columns",
    "format_setpoints",
    "format_table",
    "load_curve",
    "load_job",
    "load_program",
    "load_robot",
    "load_waypoints",
    "load_yaml",
    "parse_robot",
    "parse_setpoints",
    "read_setpoints",
    "read_text",
    "safe_dump",
    "write_bytes",
    "write_curve",
    "write_output",
    "write_run_folder",
    "write_setpoints",
    "write_text",
]
