"""Start state and approach move (formats-2 sections 4, 6, 10): --start-q,
--start-from, --approach, the summary's end state, and chained jobs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from approach_helpers import synchronized_optimum
from scipy.spatial.transform import Rotation

from nurbscli.io import load_robot, read_setpoints
from nurbscli.robot import fk, tool_positions

REPO = Path(__file__).resolve().parent.parent
FFSR4 = REPO / "configs/robots/ffsr4.yaml"
DEMO = REPO / "samples/ffsr_demo.yaml"
T = 0.002
START = "0,0.5,-1.0,0.2"  # rad: bare numbers, so the file's values are exactly these
START_Q = np.array([0.0, 0.5, -1.0, 0.2])


@pytest.fixture(scope="module")
def robot():
    return load_robot(FFSR4)


@pytest.fixture(scope="module")
def curve(tmp_path_factory):
    from nurbscli.curve import fit_waypoints
    from nurbscli.io import load_waypoints, write_curve

    path = tmp_path_factory.mktemp("curve") / "demo.yaml"
    write_curve(fit_waypoints(load_waypoints(str(DEMO))[0]), str(path))
    return path


def interp(run_nurbs, curve, out, *args):
    summary = Path(str(out) + ".json")
    argv = ["interpolate", curve, "--robot", FFSR4, "--amax", "5m/s^2", "-o", out]
    code, _, err = run_nurbs([*argv, "--summary", summary, *args])
    assert code == 0, err
    with np.load(out, allow_pickle=False) as z:
        cols = {k: z[k] for k in z.files}
    cols["meta"] = json.loads(str(cols.pop("metadata")[()]))
    q = np.column_stack([cols[f"q{j}"] for j in range(1, 5)])
    return cols, q, json.loads(summary.read_text()), err


def test_start_q_chooses_the_ik_branch(run_nurbs, curve, tmp_path, robot):
    _, q_home, s_home, _ = interp(run_nurbs, curve, tmp_path / "home.npz")
    _, q, summary, err = interp(
        run_nurbs, curve, tmp_path / "s.npz", "--start-q", "0,-30deg,90deg,0"
    )
    assert np.all(q_home[:, 2] < 0) and np.all(q[:, 2] > 0)  # elbow up from home, down from there
    start = tool_positions(robot, np.radians([0.0, -30.0, 90.0, 0.0]))
    first = load_waypoint_positions()[0]
    assert summary["start_distance"] == pytest.approx(np.linalg.norm(start - first), rel=1e-9)
    assert "the robot at the start is" in err and s_home["approach_duration"] == 0.0


def load_waypoint_positions():
    from nurbscli.io import load_waypoints

    return load_waypoints(str(DEMO))[0]


@pytest.fixture(scope="module")
def approach_runs(run_nurbs_module, curve, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("approach")
    plain = interp(run_nurbs_module, curve, tmp / "plain.npz", "--start-q", START)
    with_approach = interp(run_nurbs_module, curve, tmp / "a.npz", "--start-q", START, "--approach")
    return plain, with_approach, tmp


@pytest.fixture(scope="module")
def run_nurbs_module():
    """``nurbs ARGV`` in-process for module fixtures (output to files only)."""
    from nurbscli.cli import main

    def run(argv):
        try:
            main([str(a) for a in argv])
        except SystemExit as exc:
            return (0 if exc.code is None else int(exc.code)), "", ""
        return 0, "", ""

    return run


def test_the_approach_starts_at_the_start_at_rest_and_lands_on_the_path(approach_runs, robot):
    (pcols, qp, _, _), (cols, q, summary, _), _ = approach_runs
    n = cols["meta"]["approach_rows"]
    assert n > 10 and len(q) == len(qp) + n
    assert np.array_equal(q[0], START_Q)  # exactly the start
    dq = np.column_stack([cols[f"dq{j}"] for j in range(1, 5)])
    ddq = np.column_stack([cols[f"ddq{j}"] for j in range(1, 5)])
    assert not dq[0].any() and not ddq[0].any()  # at rest
    # then the path, exactly as without the approach (from the same start), t = k T
    assert np.array_equal(q[n:], qp)
    for name in ("u", "s", "x", "y", "z", "feed", "accel", "jerk", "chord_error", "dq1", "ddq4"):
        assert np.array_equal(cols[name][n:], pcols[name]), name
    assert np.array_equal(cols["t"], np.arange(len(q)) * T)
    # the approach rows (formats-2 section 4)
    assert not cols["u"][:n].any() and not cols["s"][:n].any()
    for name in ("feed", "accel", "accel_normal", "jerk", "chord_error"):
        assert not cols[name][:n].any(), name
    xyz = np.column_stack([cols["x"], cols["y"], cols["z"]])[:n]
    np.testing.assert_array_equal(xyz, tool_positions(robot, q[:n]))
    assert summary["approach_duration"] == pytest.approx(n * T, abs=1e-12)
    assert cols["meta"]["format"] == "nurbs-setpoints/2"


def test_the_approach_is_within_every_joint_limit_and_time_optimal(approach_runs, robot):
    _, (cols, q, _, _), _ = approach_runs
    n = cols["meta"]["approach_rows"]
    move = np.concatenate([q[:1]] * 3 + [q[: n + 1]] + [q[n : n + 1]] * 3)  # at rest around it
    jmax = 10.0 * robot.amax  # the robot file gives no jerk: 10 x amax per second
    for order, lim in ((1, robot.vmax), (2, robot.amax), (3, jmax)):
        fd = np.abs(np.diff(move, order, axis=0)) / T**order
        assert np.all(fd <= lim * (1 + 1e-9)), order
    best = synchronized_optimum(START_Q, q[n], robot.vmax, robot.amax, jmax)
    assert 1.2 * best < n * T  # slowed down for the tool (the joints alone: 1.1 m/s there)
    # the tool's vmax (0.5 m/s) and amax (5 m/s^2) hold on the approach too, and
    # nearly bind (the bound is a sufficient one: the largest |dp/dsigma| and the
    # top speed need not coincide)
    xyz = np.column_stack([cols["x"], cols["y"], cols["z"]])[: n + 1]
    speed = np.linalg.norm(np.diff(xyz, axis=0), axis=1) / T
    accel = np.linalg.norm(np.diff(xyz, 2, axis=0), axis=1) / T**2
    assert speed.max() <= 0.5 * (1 + 1e-9) and accel.max() <= 5.0 * (1 + 1e-9)
    assert max(speed.max() / 0.5, accel.max() / 5.0) > 0.9


def test_the_approach_is_time_optimal_when_the_tool_limits_do_not_bind(
    run_nurbs, curve, tmp_path, robot
):
    fast = ("--vmax", "5m/s", "--amax", "200m/s^2", "--start-q", START, "--approach")
    cols, q, _, _ = interp(run_nurbs, curve, tmp_path / "fast.npz", *fast)
    n = cols["meta"]["approach_rows"]
    jmax = 10.0 * robot.amax
    move = np.concatenate([q[:1]] * 3 + [q[: n + 1]] + [q[n : n + 1]] * 3)
    fd = np.abs(np.diff(move, 3, axis=0)) / T**3
    assert (fd.max(axis=0) / jmax).max() > 0.9  # the binding joint's jerk limit binds
    best = synchronized_optimum(START_Q, q[n], robot.vmax, robot.amax, jmax)
    assert best * (1 - 1e-6) <= n * T <= max(1.01 * best, best + T)


def test_the_summary_records_the_end_state(approach_runs, robot):
    _, (cols, q, summary, _), _ = approach_runs
    assert summary["end_q"] == q[-1].tolist()
    pose = fk(robot, q[-1])
    assert summary["end_pose"]["xyz"] == pytest.approx(pose[:3, 3].tolist(), abs=1e-15)
    w, x, y, z = summary["end_pose"]["quat"]
    assert w >= 0 and w * w + x * x + y * y + z * z == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(
        Rotation.from_quat([x, y, z, w]).as_matrix(), pose[:3, :3], atol=1e-14
    )
    np.testing.assert_allclose(pose[:3, 3], load_waypoint_positions()[-1], atol=1e-11)


def test_the_csv_with_an_approach_is_format_2_with_its_rows(run_nurbs, curve, tmp_path):
    out = tmp_path / "a.csv"
    code, _, err = run_nurbs(
        ["interpolate", curve, "--robot", FFSR4, "--amax", "5m/s^2", "--start-q", START]
        + ["--approach", "-o", out]
    )
    assert code == 0 and err.strip().endswith("s") and "; approach " in err
    text = out.read_text()
    assert text.startswith("# format: nurbs-setpoints/2\n") and "\n# approach_rows: " in text
    cols, meta = read_setpoints(str(out))
    assert meta["approach_rows"] > 0 and cols["t"][0] == 0.0
    # without anything new the CSV stays format 1
    code, _, _ = run_nurbs(["interpolate", curve, "--robot", FFSR4, "-o", tmp_path / "b.csv"])
    assert (tmp_path / "b.csv").read_text().startswith("# format: nurbs-setpoints/1\n")


@pytest.mark.parametrize(
    "args, message",
    [
        (["--start-q", "0,0.5,-1"], "--start-q has 3 values for the 4 joints of ffsr4"),
        (["--start-q", "0,0.5,-1,3"], "--start-q joint 4 (q4) = '3' is outside its limits"),
        (
            ["--start-q", "0,0.5,-1,2mm"],
            "--start-q joint 4 (q4) '2mm' has a unit of the wrong kind",
        ),
        (["--approach"], "--approach without a start"),
        (["--start-q", START, "--start-from", "x.json"], "--start-q and --start-from both given"),
        (["--start-from", "{tmp}/none.json"], "--start-from {tmp}/none.json: no such file"),
        (["--start-from", "{tmp}/bad.json"], "--start-from {tmp}/bad.json: not JSON"),
        (["--start-from", "{tmp}/old.json"], "--start-from {tmp}/old.json has no end_q"),
        (
            ["--start-from", "{tmp}/short.json"],
            "--start-from {tmp}/short.json: end_q has 2 values for the 4 joints of ffsr4",
        ),
        (
            ["--start-from", "{tmp}/far.json"],
            "--start-from {tmp}/far.json: end_q joint 2 (q2) = 171.887 deg is outside its limits",
        ),
    ],
)
def test_bad_starts_are_exit_2_naming_the_option(run_nurbs, curve, tmp_path, args, message):
    (tmp_path / "bad.json").write_text("{not json")
    (tmp_path / "old.json").write_text('{"duration": 1.0}')
    (tmp_path / "short.json").write_text('{"end_q": [0.1, 0.2]}')
    (tmp_path / "far.json").write_text('{"end_q": [0.1, 3.0, 0.0, 0.0]}')
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, out, err = run_nurbs(["interpolate", curve, "--robot", FFSR4, *args, "-o", "-"])
    assert code == 2 and out == "" and err.count("\n") == 1
    assert message.replace("{tmp}", str(tmp_path)) in err


def test_a_start_needs_a_robot_and_the_approach_every_joint_limit(run_nurbs, curve, tmp_path):
    code, _, err = run_nurbs(["interpolate", curve, "--start-q", START])
    assert code == 2 and "--start-q without --robot" in err
    bare = tmp_path / "bare.yaml"
    text = FFSR4.read_text().replace("vmax: 90deg/s, amax: 720deg/s^2}", "vmax: 90deg/s}", 1)
    bare.write_text(text)
    args = ["interpolate", curve, "--robot", bare, "--start-q", START]
    code, _, err = run_nurbs([*args, "-o", tmp_path / "ok.csv"])
    assert code == 0, err  # the path itself needs no amax
    code, _, err = run_nurbs([*args, "--approach", "-o", tmp_path / "no.csv"])
    assert code == 2 and "--approach: joint 1 (q1) of ffsr4 has no amax" in err
    assert not (tmp_path / "no.csv").exists()


def test_job_keys_start_q_approach_and_their_errors(run_nurbs, tmp_path):
    job = tmp_path / "job.yaml"
    head = f"waypoints: {DEMO}\nrobot: {FFSR4}\namax: 5m/s^2\n"
    job.write_text(head + "start_q: [0, 30deg, -60deg, 10deg]\napproach: true\n")
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "out", "--no-plots"])
    assert code == 0, err
    cols, meta = read_setpoints(str(tmp_path / "out/setpoints.csv"))
    np.testing.assert_allclose(
        [cols[f"q{j}"][0] for j in range(1, 5)], np.radians([0, 30, -60, 10]), atol=1e-11
    )
    assert meta["approach_rows"] > 0
    job.write_text(head + "start_q: [0, 30deg, -60deg]\n")
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "o2", "--no-plots"])
    assert code == 2 and f"{job}:4: key 'start_q' has 3 values" in err
    job.write_text(head + "approach: yes please\n")
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "o3", "--no-plots"])
    assert code == 2 and f"{job}:4: key 'approach' is 'yes please'" in err
    job.write_text(head + "start_from: nowhere/summary.json\n")
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "o4", "--no-plots"])
    assert code == 2 and "key 'start_from'" in err and "is not a file" in err


def reversed_waypoints(tmp_path) -> Path:
    """The demo's waypoints backwards: a second job that starts where the demo ends."""
    lines = DEMO.read_text().splitlines()
    points = [line for line in lines if line.startswith("  - ")]
    path = tmp_path / "back.yaml"
    path.write_text("units: mm\npoints:\n" + "\n".join(reversed(points)) + "\n")
    return path


@pytest.mark.parametrize("approach", [False, True])
def test_chained_jobs_give_a_continuous_joint_path(run_nurbs, tmp_path, robot, approach):
    job_a = tmp_path / "a.yaml"
    job_a.write_text(f"waypoints: {DEMO}\nrobot: {FFSR4}\namax: 5m/s^2\njmax: 200m/s^3\n")
    code, _, err = run_nurbs(["run", job_a, "-o", tmp_path / "a", "--no-plots"])
    assert code == 0, err
    job_b = tmp_path / "b.yaml"
    job_b.write_text(
        f"waypoints: {reversed_waypoints(tmp_path)}\nrobot: {FFSR4}\namax: 5m/s^2\n"
        + ("approach: true\n" if approach else "")
    )
    summary_a = tmp_path / "a/summary.json"
    code, _, err = run_nurbs(
        ["run", job_b, "--start-from", summary_a, "-o", tmp_path / "b", "--no-plots"]
    )
    assert code == 0, err
    a, _ = read_setpoints(str(tmp_path / "a/setpoints.csv"))
    b, _ = read_setpoints(str(tmp_path / "b/setpoints.csv"))
    qa = np.column_stack([a[f"q{j}"] for j in range(1, 5)])
    qb = np.column_stack([b[f"q{j}"] for j in range(1, 5)])
    end_q = np.array(json.loads(summary_a.read_text())["end_q"])
    np.testing.assert_allclose(end_q, qa[-1], atol=6e-12)  # the CSV's 11 decimals
    # b begins where a ended: the joints continue (both at rest there)
    np.testing.assert_allclose(qb[0], qa[-1], atol=1e-9)
    joined = np.concatenate([qa, qb])
    step = np.abs(np.diff(joined, axis=0)) / T
    assert np.all(step <= robot.vmax * (1 + 1e-6))
    assert step[len(qa) - 1].max() < 1e-6  # no jump at the junction


def test_without_a_robot_the_summary_has_no_end_state(run_nurbs, curve, tmp_path):
    code, _, err = run_nurbs(["interpolate", curve, "--summary", tmp_path / "s.json", "-o", "-"])
    assert code == 0, err
    keys = set(json.loads((tmp_path / "s.json").read_text()))
    assert not keys & {"end_q", "end_pose", "approach_duration"}


def test_a_start_on_the_command_line_replaces_the_job_files_other_start(run_nurbs, tmp_path):
    summary = tmp_path / "prev.json"
    summary.write_text(json.dumps({"end_q": [0.0, 0.7, -1.5, 0.1]}))
    job = tmp_path / "job.yaml"
    job.write_text(f"waypoints: {DEMO}\nrobot: {FFSR4}\namax: 5m/s^2\nstart_q: [0, 1, 2]\n")
    code, _, err = run_nurbs(
        ["run", job, "--start-from", summary, "-o", tmp_path / "o", "--no-plots"]
    )
    assert code == 0, err
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "o2", "--no-plots"])
    assert code == 2 and "key 'start_q' has 3 values" in err


def test_the_approach_rows_carry_the_tool_orientation_of_their_joints():
    """With an orientation the approach rows' quaternions are FK of their own
    joints (row 0 the start pose, not the path's first), signs continuous
    into the path, and omega the tool's angular speed there."""
    from nurbscli.curve import FitOptions
    from nurbscli.job import fit_file, interpolate, resolve_start
    from nurbscli.plan import AngularLimits, Limits

    robot = load_robot(REPO / "configs/robots/ur5.yaml")
    fit = fit_file(
        str(REPO / "samples" / "ur5_pick_place_oriented.csv"),
        FitOptions(),
        units="mm",
        angle_units="deg",
    )
    start = resolve_start(robot, start_q=[0.2, -1.7, 1.6, -1.4, -1.6, 0.4], approach=True)
    limits = Limits(period=0.002, tol=2e-6, vmax=0.25, amax=2.0)
    angular = AngularLimits(wmax=np.radians(60.0), alphamax=np.radians(300.0))
    res = interpolate(fit, limits, robot=robot, start=start, orientation="taught", angular=angular)
    sp, n = res.setpoints, res.meta.approach_rows
    assert n > 10
    want = Rotation.from_matrix(fk(robot, sp.q[: n + 1])[..., :3, :3])
    w, x, y, z = sp.quat[: n + 1].T
    got = Rotation.from_quat(np.column_stack([x, y, z, w]))
    assert (got.inv() * want).magnitude().max() < 1e-9
    assert np.all(np.einsum("ij,ij->i", sp.quat[1 : n + 2], sp.quat[: n + 1]) > 0)
    # omega against the quaternions' finite differences (the midpoint rate)
    fd = (got[:-1].inv() * got[1:]).magnitude() / limits.period
    mid = 0.5 * (sp.omega[:n] + sp.omega[1 : n + 1])
    assert fd.max() > 0.1
    np.testing.assert_allclose(mid, fd, atol=0.01 * fd.max())
