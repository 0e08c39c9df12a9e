"""The golden corpus: commands whose exit codes, stdout/stderr and output files are recorded.

Each case runs ``nurbs ARGV`` in-process from the repository root, with its
outputs under a scratch folder written ``{tmp}`` in the arguments. What is
recorded (tests/golden/record.py) and checked (tests/test_golden.py):

* the exit code, and stdout and stderr with the scratch folder written ``{tmp}``;
* every text output file by its SHA-256 and a fingerprint (its ``#`` and
  header lines, its row count, 24 evenly spaced rows, and per-column sums),
  so that a difference in the last bit of a float on another CPU is told
  apart from a change of behaviour (the fingerprint is compared to 1e-9);
* every PNG by its size in pixels and the share of non-white pixels;
* every npz by its SHA-256 and its arrays' fingerprint (names, metadata,
  rows, per-array sums and 24 evenly spaced rows, compared to 1e-9).

A change that alters an output on purpose re-records its golden in the same
commit and says why (``python tests/golden/record.py``).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Case:
    name: str
    argv: tuple[str, ...]
    stdin: str | None = None  # a repository file fed to stdin


C = Case
DEMO_CURVE = "{tmp}/demo_curve.yaml"

CASES: tuple[Case, ...] = (
    # every shipped job, whole folder
    C("run_ffsr_demo", ("run", "configs/jobs/ffsr_demo.yaml", "-o", "{tmp}/ffsr_demo")),
    C(
        "run_figure_eight",
        ("run", "configs/jobs/figure_eight.yaml", "-o", "{tmp}/fig8", "--no-plots"),
    ),
    C(
        "run_sharp_corner",
        ("run", "configs/jobs/sharp_corner.yaml", "-o", "{tmp}/corner", "--no-plots"),
    ),
    C("run_spiral", ("run", "configs/jobs/spiral.yaml", "-o", "{tmp}/spiral", "--no-plots")),
    C(
        "run_taught_path",
        ("run", "configs/jobs/taught_path.yaml", "-o", "{tmp}/taught", "--no-plots"),
    ),
    C("run_weld_seam", ("run", "configs/jobs/weld_seam.yaml", "-o", "{tmp}/weld", "--no-plots")),
    C("run_rectangle", ("run", "configs/jobs/rectangle.yaml", "-o", "{tmp}/rect", "--no-plots")),
    C(
        "run_ur5_pick_place",
        ("run", "configs/jobs/ur5_pick_place.yaml", "-o", "{tmp}/ur5pp", "--no-plots"),
    ),
    C(
        "run_ur5_pick_place_oriented",
        ("run", "configs/jobs/ur5_pick_place_oriented.yaml", "-o", "{tmp}/ur5ppo", "--no-plots"),
    ),
    C(
        "run_ur5_weld_seam",
        ("run", "configs/jobs/ur5_weld_seam.yaml", "-o", "{tmp}/ur5weld", "--no-plots"),
    ),
    # fit
    C("fit_stdout", ("fit", "samples/pick_place.yaml")),
    C("fit_demo", ("fit", "samples/ffsr_demo.yaml", "-o", DEMO_CURVE)),
    C(
        "fit_tangent_json",
        (
            "fit",
            "samples/square.csv",
            "--units",
            "mm",
            "--end",
            "tangent",
            "--start-tangent",
            "1,0,0",
            "-o",
            "{tmp}/square.json",
        ),
    ),
    C(
        "fit_stdin_centripetal",
        ("fit", "-", "--units", "mm", "--param", "centripetal"),
        stdin="samples/taught_path.csv",
    ),
    C(
        "fit_uniform",
        ("fit", "samples/figure_eight.yaml", "--param", "uniform", "-o", "{tmp}/fig8_uniform.yaml"),
    ),
    # taught programs: stops, blends, feeds, reversals, an approximating fit
    C(
        "fit_rectangle_stop",
        ("fit", "samples/rectangle.yaml", "--corners", "stop", "-o", "{tmp}/rect_stop.yaml"),
    ),
    C(
        "fit_ur5_reversals",
        ("fit", "samples/ur5_pick_place.csv", "--units", "mm", "-o", "{tmp}/ur5.json"),
    ),
    C("fit_taught_program", ("fit", "samples/taught_program.yaml", "-o", "{tmp}/program.yaml")),
    C(
        "fit_tol_taught_path",
        (
            "fit",
            "samples/taught_path.csv",
            "--units",
            "mm",
            "--fit-tol",
            "0.2mm",
            "--corners",
            "blend",
            "-o",
            "{tmp}/taught_tol.yaml",
        ),
    ),
    C("bad_attribute", ("fit", "tests/data/bad/dwell_unit.yaml")),
    # interpolate (needs fit_demo's curve)
    C(
        "interp_jerk",
        (
            "interpolate",
            DEMO_CURVE,
            "--amax",
            "5m/s^2",
            "--jmax",
            "200m/s^3",
            "-o",
            "{tmp}/sp_jerk.csv",
            "--summary",
            "{tmp}/sp_jerk.json",
        ),
    ),
    C(
        "interp_robot",
        (
            "interpolate",
            DEMO_CURVE,
            "--robot",
            "configs/robots/ffsr4.yaml",
            "--amax",
            "5m/s^2",
            "-o",
            "{tmp}/sp_robot.csv",
            "--summary",
            "{tmp}/sp_robot.json",
        ),
    ),
    C(
        "interp_vmax_only",
        ("interpolate", DEMO_CURVE, "--vmax", "300mm/s", "--tol", "1um", "-o", "{tmp}/sp_v.csv"),
    ),
    C(
        "interp_paper_noadapt",
        (
            "interpolate",
            DEMO_CURVE,
            "--scheduler",
            "paper",
            "--no-adapt",
            "-o",
            "{tmp}/sp_const.csv",
        ),
    ),
    C(
        "interp_paper_vstep",
        (
            "interpolate",
            DEMO_CURVE,
            "--scheduler",
            "paper",
            "--vstep",
            "20mm/s",
            "-o",
            "{tmp}/sp_paper.csv",
            "-q",
        ),
    ),
    C(
        "interp_joint_error",
        (
            "interpolate",
            DEMO_CURVE,
            "--robot",
            "configs/robots/ffsr4.yaml",
            "--joint-limits",
            "error",
            "-o",
            "{tmp}/sp_err.csv",
        ),
    ),
    C(
        "interp_stdout_name",
        ("interpolate", DEMO_CURVE, "--period", "4ms", "--name", "demo4", "--quiet"),
    ),
    # setpoint formats (formats-2 section 5)
    C(
        "interp_npz",
        (
            "interpolate",
            DEMO_CURVE,
            "--robot",
            "configs/robots/ffsr4.yaml",
            "--amax",
            "5m/s^2",
            "-o",
            "{tmp}/sp_robot.npz",
            "-q",
        ),
    ),
    C(
        "interp_ros2_yaml_start_approach",
        (
            "interpolate",
            DEMO_CURVE,
            "--robot",
            "configs/robots/ffsr4.yaml",
            "--amax",
            "5m/s^2",
            "--start-q",
            "0,30deg,-60deg,10deg",
            "--approach",
            "-o",
            "{tmp}/traj.yaml",
            "--summary",
            "{tmp}/traj_summary.json",
        ),
    ),
    C(
        "interp_ros2_json_option",
        (
            "interpolate",
            DEMO_CURVE,
            "--robot",
            "configs/robots/ffsr4.yaml",
            "--setpoint-format",
            "ros2-json",
            "-o",
            "{tmp}/traj.out",
            "-q",
        ),
    ),
    C("interp_unknown_extension", ("interpolate", DEMO_CURVE, "-o", "{tmp}/sp.dat", "-q")),
    # chained: starts where run_ffsr_demo ended, with the approach, as npz
    C(
        "run_chained_approach_npz",
        (
            "run",
            "samples/ffsr_demo.yaml",
            "--robot",
            "configs/robots/ffsr4.yaml",
            "--amax",
            "5m/s^2",
            "--start-from",
            "{tmp}/ffsr_demo/summary.json",
            "--approach",
            "--setpoint-format",
            "npz",
            "-o",
            "{tmp}/chained",
            "--no-plots",
        ),
    ),
    # plot
    C("plot", ("plot", "{tmp}/sp_robot.csv", "-o", "{tmp}/plots_robot")),
    C("plot_npz_approach", ("plot", "{tmp}/chained/setpoints.npz", "-o", "{tmp}/plots_chained")),
    C(
        "plot_compare_dpi",
        (
            "plot",
            "{tmp}/sp_jerk.csv",
            "-o",
            "{tmp}/plots_cmp",
            "--compare",
            "{tmp}/sp_const.csv",
            "--dpi",
            "60",
        ),
    ),
    # robots
    C("robot_show_ffsr4", ("robot", "show", "configs/robots/ffsr4.yaml")),
    C("robot_show_puma", ("robot", "show", "configs/robots/puma560.yaml")),
    C("robot_show_ur5", ("robot", "show", "configs/robots/ur5.yaml")),
    C("robot_show_scara", ("robot", "show", "configs/robots/scara.yaml")),
    C("robot_show_panda", ("robot", "show", "configs/robots/panda.yaml")),
    # bad input and usage
    C("bad_option", ("fit", "samples/pick_place.yaml", "--bogus")),
    C("bad_param", ("fit", "samples/pick_place.yaml", "--param", "spline")),
    C("bad_csv_text", ("fit", "tests/data/bad/text_cell.csv")),
    C("bad_yaml_tag", ("fit", "tests/data/bad/python_tag.yaml")),
    C("fit_doubled_points", ("fit", "tests/data/doubled_points.yaml")),
    C("bad_jmax_without_amax", ("interpolate", DEMO_CURVE, "--jmax", "200m/s^3")),
    C("bad_unit", ("interpolate", DEMO_CURVE, "--vmax", "5mm")),
    C("bad_robot", ("robot", "show", "tests/data/bad_robots/reversed_limits.yaml")),
    C("bad_missing_file", ("interpolate", "{tmp}/no_such_curve.yaml")),
    C("bad_ros_without_robot", ("interpolate", DEMO_CURVE, "-o", "{tmp}/traj.json")),
    C(
        "bad_start_q_count",
        ("interpolate", DEMO_CURVE, "--robot", "configs/robots/ffsr4.yaml", "--start-q", "0,1"),
    ),
    C(
        "bad_approach_without_start",
        ("interpolate", DEMO_CURVE, "--robot", "configs/robots/ffsr4.yaml", "--approach"),
    ),
    C(
        "bad_start_from_missing",
        (
            "run",
            "configs/jobs/ffsr_demo.yaml",
            "--start-from",
            "{tmp}/no_such/summary.json",
            "-o",
            "{tmp}/never",
        ),
    ),
    C(
        "implausible_bare_vmax",
        ("interpolate", DEMO_CURVE, "--vmax", "500", "-o", "{tmp}/sp_500.csv"),
    ),
    C("version", ("--version",)),
)
