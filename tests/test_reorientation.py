"""Rest-to-rest reorientation at a stop (issue 14 item 2; formats-2 section 1 merging).

Where merged waypoints carry different orientations, or the tangent frame
jumps at a corner stop, the tool holds its position and turns about the
fixed axis of the relative rotation, at rest at both ends, within wmax and
alphamax (or the joints' limits, or the documented defaults), the joints
following continuously.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from turn_helpers import run

from nurbscli.io import load_robot, load_setpoints, write_setpoint_file
from nurbscli.plan import DEFAULT_WMAX, fd_rates, rest_to_rest, trapezoid_time
from nurbscli.robot import fk

REPO = Path(__file__).resolve().parents[1]
UR5 = REPO / "configs" / "robots" / "ur5.yaml"
PERIOD = 0.002

# A pick with the gripper down, two waypoints 0.1 um apart at y = -200 mm
# taught 90 deg apart about the vertical: merged into one stop with a turn.
MERGED = """# format: nurbs-waypoints/2
x,y,z,roll,pitch,yaw
-450,-300,350,180,0,90
-450,-300,250,180,0,90
-450,-200,250,180,0,90
-450,-199.9999999,250,180,0,180
-450,-100,250,180,0,180
-450,-100,350,180,0,180
"""

# A seam with a 90 deg corner made a stop: the tangent frame turns there.
CORNER = """# format: nurbs-waypoints/2
x,y,z,roll,pitch,yaw
-450,-300,250,160,0,90
-450,-200,250,,,
-350,-200,250,,,
-250,-200,250,,,
"""


def _turn_span(result) -> tuple[int, int]:
    """(first, last) row of the one turn: the stop's row and the next piece's first."""
    plan = result.interpolation.plan
    (rows,) = plan.turn_rows
    return int(rows[0]) - 1, int(rows[-1]) + 1


def _angles(quat: np.ndarray, ref: np.ndarray) -> np.ndarray:
    rot = Rotation.from_quat(quat[:, [1, 2, 3, 0]])
    return (Rotation.from_matrix(ref).inv() * rot).magnitude()


def test_the_profile_is_the_period_locked_trapezoid():
    for angle in (math.pi / 2, 1e-4, 3.0):
        p = rest_to_rest(angle, 1.0, 5.0, PERIOD)
        assert p.theta[0] == 0.0 and p.theta[-1] == angle
        assert p.rate[0] == 0.0 and p.rate[-1] == 0.0
        assert np.all(np.diff(p.theta) >= 0)
        tmin = trapezoid_time(angle, 1.0, 5.0)
        assert tmin <= p.duration < tmin + PERIOD + 1e-12
        assert p.rate.max() <= 1.0 + 1e-12 and np.abs(p.accel).max() <= 5.0 + 1e-12
        speed = np.diff(p.theta) / PERIOD
        assert speed.max() <= 1.0 + 1e-9
        assert np.abs(np.diff(speed)).max() / PERIOD <= 5.0 * (1 + 1e-9)


@pytest.mark.parametrize("keys", [{"wmax": "60deg/s", "alphamax": "300deg/s^2"}, {}])
def test_merged_waypoints_turn_rest_to_rest_at_the_stop(tmp_path_factory, keys):
    result = run(tmp_path_factory, "merged", MERGED, robot=str(UR5), **keys)
    sp = result.interpolation.setpoints
    a, b = _turn_span(result)
    down = [Rotation.from_euler("xyz", np.radians([180, 0, y])).as_matrix() for y in (90, 180)]
    # it starts on the arriving and lands exactly on the departing orientation
    assert _angles(sp.quat[a : a + 1], down[0])[0] <= 1e-9
    assert _angles(sp.quat[b : b + 1], down[1])[0] <= 1e-9
    # the position holds, the feed is 0, s constant, t goes on by periods
    turn = slice(a, b + 1)
    assert np.max(np.abs(sp.xyz[turn] - sp.xyz[a])) <= 1e-12
    assert np.all(sp.feed[turn] == 0) and np.all(sp.s[turn] == sp.s[a])
    np.testing.assert_allclose(np.diff(sp.t), PERIOD, rtol=0, atol=1e-12)
    # about one fixed axis, monotonically
    steps = (
        Rotation.from_quat(sp.quat[a + 1 : b + 1, [1, 2, 3, 0]])
        * Rotation.from_quat(sp.quat[a:b, [1, 2, 3, 0]]).inv()
    )
    vec = steps.as_rotvec()
    axis = vec.sum(axis=0) / np.linalg.norm(vec.sum(axis=0))
    assert np.max(np.linalg.norm(np.cross(vec, axis), axis=1)) <= 1e-9
    speed, accel = fd_rates(sp.quat[turn], PERIOD)
    wmax = math.radians(60) if keys else None
    if wmax is not None:
        assert speed.max() <= 1.01 * wmax and accel.max() <= 1.01 * math.radians(300)
        assert speed.max() >= 0.99 * wmax  # it is timed by them
        tmin = trapezoid_time(math.pi / 2, wmax, math.radians(300))
        assert tmin <= (b - a) * PERIOD < tmin + PERIOD + 1e-9
    # at rest at both ends: the first and last steps are those of the acceleration
    alpha = math.radians(300) if keys else accel.max()
    assert speed[0] <= 1.01 * alpha * PERIOD and speed[-1] <= 1.01 * alpha * PERIOD
    _check_joints(result, turn)


def _check_joints(result, turn) -> None:
    """FK of the joints is the commanded pose; the joints within their limits, continuous."""
    sp = result.interpolation.setpoints
    robot = load_robot(str(UR5))
    t = np.stack([fk(robot, q) for q in sp.q[turn]])
    assert np.max(np.linalg.norm(t[:, :3, 3] - sp.xyz[turn], axis=1)) <= 1e-9
    assert np.max(_angles_m(sp.quat[turn], t[:, :3, :3])) <= 1e-9
    fd_dq = np.abs(np.diff(sp.q, axis=0)) / PERIOD
    fd_ddq = np.abs(np.diff(sp.q, 2, axis=0)) / PERIOD**2
    assert np.all(fd_dq <= 1.01 * robot.vmax) and np.all(fd_ddq <= 1.01 * robot.amax)
    assert np.all(np.abs(sp.dq[turn]) <= 1.01 * robot.vmax)
    summary = result.summary
    assert summary.max_omega >= summary.fd_omega_max > 0
    assert summary.max_orientation_residual <= 1e-9


def _angles_m(quat, mats) -> np.ndarray:
    rot = Rotation.from_quat(quat[:, [1, 2, 3, 0]])
    return (Rotation.from_matrix(mats).inv() * rot).magnitude()


def test_without_limits_the_turn_is_timed_by_the_joints(tmp_path_factory):
    result = run(tmp_path_factory, "merged", MERGED, robot=str(UR5))
    sp = result.interpolation.setpoints
    a, b = _turn_span(result)
    robot = load_robot(str(UR5))
    fd_dq = np.abs(np.diff(sp.q[a : b + 1], axis=0)) / PERIOD
    fd_ddq = np.abs(np.diff(sp.q[a : b + 1], 2, axis=0)) / PERIOD**2
    share = max((fd_dq / robot.vmax).max(), (fd_ddq / robot.amax).max())
    assert 0.9 <= share <= 1.01


def test_without_a_robot_or_limits_the_defaults_time_the_turn(tmp_path_factory):
    result = run(tmp_path_factory, "merged", MERGED, orientation="taught")
    sp = result.interpolation.setpoints
    a, b = _turn_span(result)
    speed, _ = fd_rates(sp.quat[a : b + 1], PERIOD)
    assert 0.99 * DEFAULT_WMAX <= speed.max() <= 1.01 * DEFAULT_WMAX
    assert sp.q is None


def test_a_tangent_corner_stop_turns_the_torch_with_the_seam(tmp_path_factory):
    keys = {"robot": str(UR5), "orientation": "tangent", "corners": "stop"}
    result = run(tmp_path_factory, "corner", CORNER, wmax="90deg/s", alphamax="360deg/s^2", **keys)
    sp = result.interpolation.setpoints
    a, b = _turn_span(result)
    assert _angles(sp.quat[b : b + 1], Rotation.from_quat(sp.quat[a, [1, 2, 3, 0]]).as_matrix())[
        0
    ] == pytest.approx(math.pi / 2, abs=1e-6)
    # the tangent in the tool frame: the same before and after the corner
    from nurbscli.curve import unit_derivatives

    fit = result.fit
    moving = sp.feed > 0
    t = unit_derivatives(fit.curve, sp.u[moving], (0.0, 1.0))[0]
    rot = Rotation.from_quat(sp.quat[moving][:, [1, 2, 3, 0]]).as_matrix()
    local = np.einsum("nji,nj->ni", rot, t)
    assert np.max(np.linalg.norm(local - local[0], axis=1)) <= 1e-9
    speed, accel = fd_rates(sp.quat, PERIOD)
    assert speed.max() <= 1.01 * math.radians(90) and accel.max() <= 1.01 * math.radians(360)
    _check_joints(result, slice(a, b + 1))
    stops = result.interpolation.meta.stops
    assert len(stops) == 1 and stops[0][0] == pytest.approx(sp.t[a], abs=1e-12)


@pytest.mark.parametrize("fmt", ["npz", "ros2-json"])
def test_every_format_carries_the_turn(tmp_path_factory, tmp_path, fmt):
    result = run(tmp_path_factory, "merged", MERGED, robot=str(UR5))
    sp, meta = result.interpolation.setpoints, result.interpolation.meta
    a, b = _turn_span(result)
    out = tmp_path / ("sp.npz" if fmt == "npz" else "sp.json")
    write_setpoint_file(str(out), fmt, sp, meta)
    if fmt == "npz":
        cols, _ = load_setpoints(str(out))
        np.testing.assert_array_equal(cols["quat_z"], sp.quat[:, 3])
        np.testing.assert_array_equal(cols["q6"], sp.q[:, 5])
        assert np.all(cols["omega"][a + 1 : b] > 0) and np.all(cols["feed"][a : b + 1] == 0)
    else:
        points = json.loads(out.read_text())["points"]
        assert len(points) == len(sp.t)
        np.testing.assert_allclose([p["positions"] for p in points[a : b + 1]], sp.q[a : b + 1])
        assert max(abs(p["velocities"][5]) for p in points[a + 1 : b]) > 0.1
