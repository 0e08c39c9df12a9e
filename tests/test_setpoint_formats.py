"""Setpoint formats (formats-2 section 5): npz and the ROS 2 JointTrajectory in
YAML and JSON, chosen by --setpoint-format, the job key or -o's extension."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from nurbscli.curve import fit_waypoints
from nurbscli.io import (
    load_curve,
    load_robot,
    load_setpoints,
    npz_bytes,
    parse_npz,
    read_setpoints,
    time_from_start,
    write_curve,
)
from nurbscli.job import interpolate, parse_limits
from nurbscli.robot import tool_positions

REPO = Path(__file__).resolve().parent.parent
UR5 = REPO / "configs/robots/ur5.yaml"
UR_NAMES = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
]
LIMITS = ("--amax", "2m/s^2", "--vmax", "100mm/s")
T_NS = 2_000_000

# trajectory_msgs/msg/JointTrajectory as ROS 2 defines it (std_msgs/Header
# with builtin_interfaces/Time; JointTrajectoryPoint with a Duration), in the
# types yaml.safe_load and json.load give: float64[] as floats, int32 sec and
# uint32 nanosec as ints.
POINT = {
    "positions": [float],
    "velocities": [float],
    "accelerations": [float],
    "effort": [float],
    "time_from_start": {"sec": int, "nanosec": int},
}
MESSAGE = {
    "header": {"stamp": {"sec": int, "nanosec": int}, "frame_id": str},
    "joint_names": [str],
    "points": [POINT],
}


def conforms(value, spec, where="msg") -> None:
    """value has exactly the fields of spec, nested, with its types."""
    if isinstance(spec, dict):
        assert isinstance(value, dict) and set(value) == set(spec), (where, value)
        for key, sub in spec.items():
            conforms(value[key], sub, f"{where}.{key}")
    elif isinstance(spec, list):
        assert isinstance(value, list), where
        for i, item in enumerate(value):
            conforms(item, spec[0], f"{where}[{i}]")
    else:
        assert type(value) is spec, (where, value, spec)  # bool is not an int here


@pytest.fixture(scope="module")
def ur5_curve(tmp_path_factory) -> Path:
    """A short curve near the UR5's home pose."""
    robot = load_robot(UR5)
    home = tool_positions(robot, robot.home)
    offsets = np.array([[0, 0, 0], [40, 50, -10], [90, 10, -30], [120, -40, 0]]) * 1e-3
    path = tmp_path_factory.mktemp("ur5") / "curve.yaml"
    write_curve(fit_waypoints(home + offsets), str(path))
    return path


@pytest.fixture(scope="module")
def ur5_run(ur5_curve):
    """The same run in-process: the unrounded setpoints and their metadata."""
    fit = load_curve(str(ur5_curve))
    limits = parse_limits(period="2ms", tol="2um", vmax="100mm/s", amax="2m/s^2", label=str)
    return interpolate(fit, limits, robot=load_robot(UR5), source=str(ur5_curve), name="curve")


@pytest.mark.parametrize("ext", ["yaml", "yml", "json"])
def test_ros_trajectory_is_a_joint_trajectory_message(run_nurbs, ur5_curve, tmp_path, ext):
    out = tmp_path / f"traj.{ext}"
    code, _, err = run_nurbs(["interpolate", ur5_curve, "--robot", UR5, *LIMITS, "-o", out, "-q"])
    assert code == 0, err
    with open(out) as fh:
        msg = json.load(fh) if ext == "json" else yaml.safe_load(fh)
    conforms(msg, MESSAGE)
    assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert msg["joint_names"] == UR_NAMES
    points = msg["points"]
    for k, p in enumerate(points):
        assert len(p["positions"]) == len(p["velocities"]) == len(p["accelerations"]) == 6
        assert p["effort"] == []
        sec, nsec = p["time_from_start"]["sec"], p["time_from_start"]["nanosec"]
        assert 0 <= nsec < 1_000_000_000 and sec * 1_000_000_000 + nsec == k * T_NS
    assert points[-1]["time_from_start"]["sec"] >= 1  # long enough to carry into sec


def test_ros_yaml_and_json_hold_the_same_values_as_the_csv(run_nurbs, ur5_curve, tmp_path):
    files = {}
    for ext in ("yaml", "json", "csv"):
        files[ext] = tmp_path / f"sp.{ext}"
        code, _, err = run_nurbs(
            ["interpolate", ur5_curve, "--robot", UR5, *LIMITS, "-o", files[ext], "-q"]
        )
        assert code == 0, err
    msg_yaml = yaml.safe_load(files["yaml"].read_text())
    msg_json = json.loads(files["json"].read_text())
    assert msg_yaml == msg_json
    cols, meta = read_setpoints(str(files["csv"]))
    assert meta["joint_names"] == UR_NAMES
    q = np.array([p["positions"] for p in msg_json["points"]])
    dq = np.array([p["velocities"] for p in msg_json["points"]])
    ddq = np.array([p["accelerations"] for p in msg_json["points"]])
    for j in range(6):  # the CSV's digits exactly
        np.testing.assert_array_equal(q[:, j], cols[f"q{j + 1}"])
        np.testing.assert_array_equal(dq[:, j], cols[f"dq{j + 1}"])
        np.testing.assert_array_equal(ddq[:, j], cols[f"ddq{j + 1}"])


def test_npz_holds_the_unrounded_columns_and_the_metadata(run_nurbs, ur5_curve, ur5_run, tmp_path):
    out = tmp_path / "sp.npz"
    code, _, err = run_nurbs(["interpolate", ur5_curve, "--robot", UR5, *LIMITS, "-o", out, "-q"])
    assert code == 0, err
    sp = ur5_run.setpoints
    with np.load(out, allow_pickle=False) as z:
        assert z.files == [*sp.columns(), "metadata"]  # the CSV's columns, in its order
        for name, col in sp.columns().items():
            assert z[name].dtype == np.float64 and z[name].shape == (sp.count,)
            np.testing.assert_array_equal(z[name], col)  # unrounded: bit for bit
        assert z["metadata"].shape == () and z["metadata"].dtype.kind == "U"
        meta = json.loads(z["metadata"][()])
    assert meta["format"] == "nurbs-setpoints/1" and meta["joint_names"] == UR_NAMES
    assert meta["period"] == 0.002 and meta["robot"] == "ur5"
    csv_cols, csv_meta = read_setpoints(str(_csv_of(run_nurbs, ur5_curve, tmp_path)))
    assert csv_meta == meta  # the same # lines, as one JSON object
    for name, col in csv_cols.items():  # the CSV is the same values, rounded
        np.testing.assert_allclose(col, sp.columns()[name], rtol=1e-8, atol=6e-12)


def _csv_of(run_nurbs, curve, tmp_path) -> Path:
    out = tmp_path / "same.csv"
    code, _, err = run_nurbs(["interpolate", curve, "--robot", UR5, *LIMITS, "-o", out, "-q"])
    assert code == 0, err
    return out


def test_npz_reads_back_and_plots(run_nurbs, ur5_run, tmp_path):
    data = npz_bytes(ur5_run.setpoints, ur5_run.meta)
    cols, meta = parse_npz(data, "sp.npz")
    assert meta["joint_units"] == ["rad"] * 6 and set(cols) == set(ur5_run.setpoints.columns())
    (tmp_path / "sp.npz").write_bytes(data)
    assert load_setpoints(str(tmp_path / "sp.npz"))[1] == meta
    code, _, err = run_nurbs(
        ["plot", tmp_path / "sp.npz", "-o", tmp_path / "plots", "--compare", tmp_path / "sp.npz"]
    )
    assert code == 0, err
    names = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert names == sorted(
        f"{n}.png" for n in ("path", "chord_error", "feedrate", "joints", "joint_velocity")
    )
    code, _, err = run_nurbs(["plot", "-", "-o", tmp_path / "piped"], stdin=data)
    assert code == 0, err


@pytest.mark.parametrize(
    "name, head, warned",
    [
        ("sp.csv", b"# format: nurbs-setpoints/1", False),
        ("sp", b"# format: nurbs-setpoints/1", False),
        ("sp.dat", b"# format: nurbs-setpoints/1", True),
        ("sp.npz", b"PK\x03\x04", False),
    ],
)
def test_the_extension_chooses_the_format(run_nurbs, ur5_curve, tmp_path, name, head, warned):
    out = tmp_path / name
    code, _, err = run_nurbs(["interpolate", ur5_curve, "-o", out, "-q"])
    assert code == 0 and out.read_bytes().startswith(head)
    warning = (
        f"warning: -o {out}: unknown extension, writing CSV (choose one with --setpoint-format)\n"
    )
    assert err == (warning if warned else "")


def test_the_option_wins_over_the_extension_and_dev_null_is_quiet(run_nurbs, ur5_curve, tmp_path):
    out = tmp_path / "sp.csv"
    code, _, err = run_nurbs(
        ["interpolate", ur5_curve, "--setpoint-format", "npz", "-o", out, "-q"]
    )
    assert code == 0 and err == "" and out.read_bytes().startswith(b"PK\x03\x04")
    code, out_text, err = run_nurbs(["interpolate", ur5_curve, "-o", "/dev/null", "-q"])
    assert code == 0 and err == "" and out_text == ""


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--setpoint-format", "ros2-yaml"], "--setpoint-format ros2-yaml needs --robot"),
        (["-o", "{tmp}/t.json"], "t.json: a ROS 2 JointTrajectory (ros2-json) needs --robot"),
        (["--setpoint-format", "xml"], "--setpoint-format is 'xml', not a setpoint format"),
    ],
)
def test_ros_without_a_robot_and_a_bad_format_are_exit_2(
    run_nurbs, ur5_curve, tmp_path, args, flag
):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, out, err = run_nurbs(["interpolate", ur5_curve, *args])
    assert code == 2 and out == "" and err.startswith("error: ") and err.count("\n") == 1
    assert flag in err
    assert not (tmp_path / "t.json").exists()


def test_run_writes_the_setpoint_file_in_the_chosen_format(run_nurbs, tmp_path):
    job = tmp_path / "job.yaml"
    job.write_text(
        f"waypoints: {REPO / 'samples/pick_place.yaml'}\nrobot: {REPO / 'configs/robots/puma560.yaml'}\n"
        "vmax: 250mm/s\namax: 2m/s^2\nsetpoint_format: ros2-json\n"
    )
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "out", "--no-plots"])
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "curve.yaml",
        "setpoints.json",
        "summary.json",
    ]
    conforms(json.loads((tmp_path / "out/setpoints.json").read_text()), MESSAGE)
    # the option overrides the key, and the folder is replaced as a whole
    code, _, err = run_nurbs(
        ["run", job, "-o", tmp_path / "out", "--no-plots", "--setpoint-format", "npz"]
    )
    assert code == 0, err
    assert (tmp_path / "out/setpoints.npz").exists()
    assert not (tmp_path / "out/setpoints.json").exists()


def test_run_with_a_ros_format_and_no_robot_is_exit_2_naming_the_key(run_nurbs, tmp_path):
    job = tmp_path / "job.yaml"
    job.write_text(f"waypoints: {REPO / 'samples/pick_place.yaml'}\nsetpoint_format: ros2-yaml\n")
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "out"])
    assert code == 2 and not (tmp_path / "out").exists()
    assert f"{job}:2: key 'setpoint_format' ros2-yaml needs key 'robot'" in err


def test_time_from_start_is_k_t_in_integer_nanoseconds():
    sec, nsec = time_from_start(2_000_001, 0.002)
    k = np.arange(2_000_001, dtype=np.int64)
    assert np.array_equal(sec * 1_000_000_000 + nsec, k * T_NS)
    assert sec.dtype == np.int64 and nsec.max() < 1_000_000_000 and sec[-1] == 4000
    sec, nsec = time_from_start(10, 1e-3 / 3)  # not a whole number of ns: rounded per point
    assert (sec * 1_000_000_000 + nsec).tolist() == [round(k * 1e6 / 3) for k in range(10)]
