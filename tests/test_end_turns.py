"""A reorientation at the first or the last waypoint (issue 14 item 2).

Two waypoints at the same position with different orientations at either
end of the program: the tool turns in place before it starts moving (the
first) or after it arrives (the last), rest-to-rest about the fixed axis of
the relative rotation, timed by the angular limits (and the joints'), as at
an interior stop; the turn's rows are at rest in position, with the IK along
the turn and the turn counted in the summary's duration and lower bound.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from turn_helpers import job_file, run

from nurbscli.curve import FitOptions
from nurbscli.errors import InfeasibleError
from nurbscli.io import load_robot
from nurbscli.job import fit_file, interpolate
from nurbscli.modes import JointLimitPolicy
from nurbscli.plan import DEFAULT_PLANNER, AngularLimits, Limits, fd_rates, trapezoid_time

REPO = Path(__file__).resolve().parents[1]
UR5 = REPO / "configs" / "robots" / "ur5.yaml"
PERIOD = 0.002
WMAX, ALPHAMAX = math.radians(60.0), math.radians(300.0)
HEADER = "# format: nurbs-waypoints/2\nx,y,z,roll,pitch,yaw{extra}\n"

# The gripper pointing down turns 90 deg about the vertical before it moves.
START = [
    "-450,-300,350,180,0,90",
    "-450,-300,350,180,0,180",
    "-450,-300,250,180,0,180",
    "-450,-200,250,180,0,180",
]
# ... and after it arrives.
END = [
    "-450,-300,350,180,0,90",
    "-450,-300,250,180,0,90",
    "-450,-200,250,180,0,90",
    "-450,-200,250,180,0,180",
]
# ... and, for comparison, at an interior stop.
INTERIOR = [
    "-450,-300,350,180,0,90",
    "-450,-300,250,180,0,90",
    "-450,-300,250,180,0,180",
    "-450,-200,250,180,0,180",
]


def _csv(rows, dwell: float | None = None) -> str:
    if dwell is None:
        return HEADER.format(extra="") + "\n".join(rows) + "\n"
    cells = [r + (f",{dwell}" if k == 0 else ",") for k, r in enumerate(rows)]
    return HEADER.format(extra=",dwell") + "\n".join(cells) + "\n"


def _down(yaw_deg: float) -> np.ndarray:
    return Rotation.from_euler("xyz", np.radians([180.0, 0.0, yaw_deg])).as_matrix()


def _angles(quat: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(N,) [rad] from ``ref`` (3, 3) to each [w, x, y, z] row."""
    return (Rotation.from_matrix(ref).inv() * Rotation.from_quat(quat[:, [1, 2, 3, 0]])).magnitude()


def _textbook_fk(robot, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4) base A_1 ... A_n tool, standard D-H A = Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    out = np.broadcast_to(robot.base, (len(q), 4, 4)).copy()
    for j, jt in enumerate(robot.joints):
        th = q[:, j] + jt.offset
        c, s = np.cos(th), np.sin(th)
        ca, sa = math.cos(jt.alpha), math.sin(jt.alpha)
        a = np.zeros((len(q), 4, 4))
        a[:, 0] = np.stack([c, -s * ca, s * sa, jt.a * c], axis=1)
        a[:, 1] = np.stack([s, c * ca, -c * sa, jt.a * s], axis=1)
        a[:, 2] = [0.0, sa, ca, jt.d]
        a[:, 3] = [0.0, 0.0, 0.0, 1.0]
        out = out @ a
    return out @ robot.tool


def _rest_turn(sp, rows: np.ndarray, ref_xyz: np.ndarray) -> None:
    """The turn's rows hold the position at rest while the tool turns."""
    assert np.max(np.abs(sp.xyz[rows] - ref_xyz)) <= 1e-12
    assert np.all(sp.feed[rows] == 0) and np.all(sp.accel[rows[1:-1]] == 0)
    assert np.all(sp.s[rows] == sp.s[rows[0]])
    assert np.all(sp.omega[rows[1:-1]] > 0)


def _check_turn(result, rows: np.ndarray, wmax: float | None) -> None:
    sp = result.interpolation.setpoints
    span = np.arange(max(rows[0] - 1, 0), min(rows[-1] + 2, sp.count))
    # signs continuous, at rest at both ends, within the angular limits
    assert np.all(np.einsum("ij,ij->i", sp.quat[1:], sp.quat[:-1]) > 0)
    speed, accel = fd_rates(sp.quat[span], PERIOD)
    if wmax is not None:
        assert 0.99 * wmax <= speed.max() <= 1.01 * wmax
        assert accel.max() <= 1.01 * ALPHAMAX
        assert speed[0] <= 1.01 * ALPHAMAX * PERIOD and speed[-1] <= 1.01 * ALPHAMAX * PERIOD
    # about one fixed axis
    rot = Rotation.from_quat(sp.quat[span][:, [1, 2, 3, 0]])
    vec = (rot[1:] * rot[:-1].inv()).as_rotvec()
    axis = vec.sum(axis=0) / np.linalg.norm(vec.sum(axis=0))
    assert np.max(np.linalg.norm(np.cross(vec, axis), axis=1)) <= 1e-9
    # FK of the joint columns is the commanded pose; joints within their limits
    robot = load_robot(str(UR5))
    t = _textbook_fk(robot, sp.q)
    assert np.max(np.linalg.norm(t[:, :3, 3] - sp.xyz, axis=1)) <= 1e-9
    fk_rot = Rotation.from_matrix(t[:, :3, :3])
    assert np.max((fk_rot.inv() * Rotation.from_quat(sp.quat[:, [1, 2, 3, 0]])).magnitude()) <= 1e-9
    assert np.all(np.abs(np.diff(sp.q, axis=0)) / PERIOD <= 1.01 * robot.vmax)
    assert np.all(np.abs(np.diff(sp.q, 2, axis=0)) / PERIOD**2 <= 1.01 * robot.amax)
    assert np.all(np.abs(sp.dq[span]) <= 1.01 * robot.vmax)
    assert np.all(np.abs(np.diff(sp.q[span], axis=0)).max(axis=0)[5] > 0)  # the wrist turns
    summary = result.summary
    assert summary.duration == pytest.approx((sp.count - 1) * PERIOD, abs=1e-9)
    assert summary.max_omega >= summary.fd_omega_max > 0
    assert summary.max_orientation_residual <= 1e-9


@pytest.mark.parametrize("keys", [{"wmax": "60deg/s", "alphamax": "300deg/s^2"}, {}])
def test_a_turn_at_the_first_waypoint_comes_before_the_motion(tmp_path_factory, keys):
    result = run(tmp_path_factory, "start", _csv(START), robot=str(UR5), **keys)
    sp, run_plan = result.interpolation.setpoints, result.interpolation.plan
    (rows,) = run_plan.turn_rows
    assert rows[0] == 0  # the run starts with the turn
    end = rows[-1] + 1  # the first piece's first row: the turn's last
    assert _angles(sp.quat[:1], _down(90))[0] <= 1e-9
    assert _angles(sp.quat[end : end + 1], _down(180))[0] <= 1e-9
    _rest_turn(sp, np.arange(0, end + 1), sp.xyz[0])
    assert sp.feed[end + 1] > 0  # then it moves
    np.testing.assert_allclose(sp.xyz[0], [-0.45, -0.3, 0.35], atol=1e-12)
    wmax = WMAX if keys else None
    if wmax is not None:
        tmin = trapezoid_time(math.pi / 2, WMAX, ALPHAMAX)
        assert tmin <= end * PERIOD < tmin + PERIOD + 1e-9
        assert result.summary.time_optimal_bound >= tmin
    _check_turn(result, rows, wmax)
    assert result.summary.joints.start_distance > 0.1  # home is far from the first waypoint


@pytest.mark.parametrize("keys", [{"wmax": "60deg/s", "alphamax": "300deg/s^2"}, {}])
def test_a_turn_at_the_last_waypoint_comes_after_the_arrival(tmp_path_factory, keys):
    result = run(tmp_path_factory, "end", _csv(END), robot=str(UR5), **keys)
    sp, run_plan = result.interpolation.setpoints, result.interpolation.plan
    (rows,) = run_plan.turn_rows
    assert rows[-1] == sp.count - 1  # the run ends with the turn
    arrive = rows[0] - 1  # the last piece's last row
    assert sp.feed[arrive - 1] > 0 and abs(sp.feed[arrive]) <= 1e-12
    assert _angles(sp.quat[arrive : arrive + 1], _down(90))[0] <= 1e-9
    assert _angles(sp.quat[-1:], _down(180))[0] <= 1e-9
    _rest_turn(sp, np.arange(arrive + 1, sp.count), sp.xyz[arrive])
    np.testing.assert_allclose(sp.xyz[-1], [-0.45, -0.2, 0.25], atol=1e-12)
    wmax = WMAX if keys else None
    if wmax is not None:
        tmin = trapezoid_time(math.pi / 2, WMAX, ALPHAMAX)
        assert tmin <= (sp.count - 1 - arrive) * PERIOD < tmin + PERIOD + 1e-9
    _check_turn(result, rows, wmax)
    # the end state is the turned pose
    end = result.summary
    np.testing.assert_allclose(end.end_q, sp.q[-1], rtol=0, atol=0)
    assert _angles(np.array([end.end_pose.quat]), _down(180))[0] <= 1e-9


def test_the_start_dwell_is_spent_at_the_arriving_orientation(tmp_path_factory):
    keys = {"robot": str(UR5), "wmax": "60deg/s", "alphamax": "300deg/s^2"}
    plain = run(tmp_path_factory, "start", _csv(START), **keys)
    dwelt = run(tmp_path_factory, "start", _csv(START, dwell=0.1), **keys)
    a, b = plain.interpolation.setpoints, dwelt.interpolation.setpoints
    (rows,) = dwelt.interpolation.plan.turn_rows
    assert rows[0] == 50  # 0.1 s of rest rows first
    np.testing.assert_array_equal(b.q[:50], np.repeat(a.q[:1], 50, axis=0))
    np.testing.assert_array_equal(b.quat[:50], np.repeat(a.quat[:1], 50, axis=0))
    np.testing.assert_array_equal(b.quat[49:], a.quat)  # then the same turn and path
    np.testing.assert_array_equal(b.q[49:], a.q)


def test_without_a_robot_both_ends_turn_at_the_defaults(tmp_path_factory):
    both = START[:2] + ["-450,-200,350,180,0,180", "-450,-200,350,180,0,90"]
    result = run(tmp_path_factory, "both", _csv(both), orientation="taught")
    sp = result.interpolation.setpoints
    first, last = result.interpolation.plan.turn_rows
    assert first[0] == 0 and last[-1] == sp.count - 1
    _rest_turn(sp, np.arange(0, first[-1] + 2), sp.xyz[0])
    _rest_turn(sp, np.arange(last[0], sp.count), sp.xyz[last[0] - 1])
    assert _angles(sp.quat[[0, -1]], _down(90)).max() <= 1e-9
    from nurbscli.plan import DEFAULT_WMAX

    speed, _ = fd_rates(sp.quat, PERIOD)
    assert 0.99 * DEFAULT_WMAX <= speed.max() <= 1.01 * DEFAULT_WMAX
    assert sp.q is None


def _turning_job(tmp: Path, chunk: int, policy=JointLimitPolicy.SLOW, **angular):
    both = START[:2] + ["-450,-200,350,180,0,180", "-450,-200,350,180,0,90"]
    path = tmp / "both.csv"
    path.write_text(_csv(both))
    fit = fit_file(str(path), FitOptions(), units="mm", angle_units="deg")
    robot = load_robot(str(UR5))
    limits = Limits(period=PERIOD, tol=2e-6, vmax=0.25, amax=2.0)
    return interpolate(
        fit,
        limits,
        robot=robot,
        settings=replace(DEFAULT_PLANNER, chunk_rows=chunk),
        angular=AngularLimits(**angular),
        joint_limits=policy,
    )


def test_end_turns_in_tiny_chunks_give_the_rows_and_summary_of_one_chunk(tmp_path):
    whole = _turning_job(tmp_path, 2**20, wmax=WMAX, alphamax=ALPHAMAX)
    chunked = _turning_job(tmp_path, 7, wmax=WMAX, alphamax=ALPHAMAX)
    assert len(whole.plan.turn_rows) == 2
    assert [r.tolist() for r in chunked.plan.turn_rows] == [
        r.tolist() for r in whole.plan.turn_rows
    ]
    a, b = whole.setpoints, chunked.setpoints
    for name, col in a.columns().items():
        np.testing.assert_array_equal(b.columns()[name], col, err_msg=name)
    assert chunked.summary.to_dict() == whole.summary.to_dict()


def test_joint_limits_error_reports_a_turn_too_fast_for_a_joint(tmp_path):
    fast = {"wmax": math.radians(1000.0), "alphamax": math.radians(20000.0)}
    slowed = _turning_job(tmp_path, 2**20, **fast)  # slow: the joints time the turn
    robot = load_robot(str(UR5))
    q = slowed.setpoints.q
    assert np.all(np.abs(np.diff(q, axis=0)) / PERIOD <= 1.01 * robot.vmax)
    with pytest.raises(InfeasibleError, match=r"^joint wrist_3_joint (speed|acceleration) "):
        _turning_job(tmp_path, 2**20, JointLimitPolicy.ERROR, **fast)
    # at the angular limits the joints keep within theirs: error mode passes
    ok = _turning_job(tmp_path, 2**20, JointLimitPolicy.ERROR, wmax=WMAX, alphamax=ALPHAMAX)
    assert len(ok.plan.turn_rows) == 2


def test_joint_limits_error_on_a_turn_is_the_paths_one_line_exit_1(tmp_path):
    for name, rows in (("start", START), ("interior", INTERIOR)):
        job = job_file(tmp_path, name, _csv(rows), robot=str(UR5), joint_limits="error")
        job.write_text(job.read_text() + "wmax: 1000deg/s\nalphamax: 20000deg/s^2\n")
        done = subprocess.run(
            [sys.executable, "-m", "nurbscli", "run", str(job), "-o", str(tmp_path / name)],
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 1, done.stderr
        (line,) = [x for x in done.stderr.splitlines() if not x.startswith("warning:")]
        assert line.startswith("error: joint wrist_3_joint ")
        assert "exceeds its limit" in line and "(expected a slower job, or " in line
        assert "--joint-limits slow" in line and "Traceback" not in done.stderr
        assert not (tmp_path / name).exists()


# ---------------------------------------------------------------------------
# New-user finding b: a waypoint out of reach is out of reach, not singular


@pytest.mark.parametrize(
    ("robot", "orientation"), [("ffsr4", "free"), ("ur5", "free"), ("puma560", "fixed")]
)
def test_a_waypoint_out_of_reach_says_so_and_names_the_waypoint(tmp_path, robot, orientation):
    # (with the Puma's fixed orientation this was 'singular': the stretched arm is)
    csv = tmp_path / "far.csv"
    csv.write_text("x,y,z\n400,0,300\n600,0,300\n1200,0,300\n600,100,300\n")
    args = ["run", str(csv), "--robot", str(REPO / "configs" / "robots" / f"{robot}.yaml")]
    args += ["--units", "mm", "--orientation", orientation, "-o", str(tmp_path / "out")]
    done = subprocess.run(
        [sys.executable, "-m", "nurbscli", *args], capture_output=True, text=True, check=False
    )
    assert done.returncode == 1, done.stderr
    (line,) = [x for x in done.stderr.splitlines() if not x.startswith("warning:")]
    assert "is out of reach: missed by " in line and "singular" not in line
    assert line.startswith(f"error: {csv}:") and f"({csv}:" in line  # the taught waypoint's line
    assert "mm from the robot's base, the closest the tool gets is " in line
    assert not any(word.isdigit() for word in line.split("path point")[1:2])  # no grid index
    assert "Traceback" not in done.stderr and not (tmp_path / "out").exists()
