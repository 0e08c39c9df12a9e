"""Tool orientation along the path (issue 14): modes, R(s), angular limits, pose IK.

Every check of the joint columns goes through a textbook forward kinematics
written here from the D-H table, not the package's.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, RotationSpline

from nurbscli.curve import (
    FitOptions,
    SplineOrientation,
    TaughtProgram,
    continuous_signs,
    fit_program,
    rotation_minimizing,
    unit_derivatives,
)
from nurbscli.io import load_job, load_robot
from nurbscli.job import SchedulerOptions, interpolate, orientation_job, run_job
from nurbscli.modes import Orientation
from nurbscli.plan import AngularLimits, Limits, fd_rates
from nurbscli.robot import Joint, Robot, transform_from_xyz_rpy
from nurbscli.robot.ik import PathPointError

REPO = Path(__file__).resolve().parents[1]
JOBS = REPO / "configs" / "jobs"
TOL = 1e-9
_RUNS: dict = {}


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(np.shape(t) + (4, 4))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    return out


def _tr(x, y, z):
    out = np.eye(4)
    out[:3, 3] = x, y, z
    return out


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def textbook_fk(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4): base A_1 ... A_n tool, A = Rz(theta) Tz(d) Tx(a) Rx(alpha)
    (standard D-H) or Rx(alpha) Tx(a) Rz(theta) Tz(d) (modified); revolute only."""
    q = np.atleast_2d(q)
    t = np.broadcast_to(robot.base, (len(q), 4, 4)).copy()
    for j, jt in enumerate(robot.joints):
        rz = _rz(q[:, j] + jt.offset)
        tz, tx, rx = _tr(0, 0, jt.d), _tr(jt.a, 0, 0), _rx(jt.alpha)
        t = t @ (rx @ tx @ rz @ tz if robot.convention == "modified" else rz @ tz @ tx @ rx)
    return t @ robot.tool


def quat_matrices(quat: np.ndarray) -> np.ndarray:
    """[w, x, y, z] rows to (N, 3, 3), by the textbook formula."""
    w, x, y, z = (quat / np.linalg.norm(quat, axis=1)[:, None]).T
    return np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)


def angle_between(ra: np.ndarray, rb: np.ndarray) -> np.ndarray:
    """(N,) [rad] the angle of ra^T rb."""
    return Rotation.from_matrix(np.transpose(ra, (0, 2, 1)) @ rb).magnitude()


def check_pose(robot: Robot, sp) -> None:
    """FK of the joint columns is the setpoint's position and orientation."""
    t = textbook_fk(robot, sp.q)
    assert np.max(np.linalg.norm(t[:, :3, 3] - sp.xyz, axis=1)) <= TOL
    assert np.max(angle_between(quat_matrices(sp.quat), t[:, :3, :3])) <= TOL


def run(job: str, **overrides):
    key = (job, tuple(sorted(overrides.items())))
    if key not in _RUNS:
        _RUNS[key] = run_job(load_job(str(JOBS / job)).with_overrides(**overrides))
    return _RUNS[key]


# ---------------------------------------------------------------------------
# The shipped jobs


@pytest.mark.parametrize("job", ["ur5_pick_place_oriented.yaml", "ur5_weld_seam.yaml"])
def test_fk_of_the_joint_columns_is_the_commanded_pose(job):
    result = run(job)
    sp = result.interpolation.setpoints
    robot = load_robot(str(REPO / "configs" / "robots" / "ur5.yaml"))
    check_pose(robot, sp)
    summary = result.summary.to_dict()
    assert 0 <= summary["max_orientation_residual"] <= TOL
    assert summary["max_omega"] >= summary["fd_omega_max"] > 0
    # sign continuity: no consecutive pair on opposite hemispheres
    assert np.min(np.einsum("ij,ij->i", sp.quat[1:], sp.quat[:-1])) > 0.99


def test_taught_orientation_is_met_at_its_waypoints():
    result = run("ur5_pick_place_oriented.yaml")
    fit, sp = result.fit, result.interpolation.setpoints
    ori = orientation_job(fit, None, AngularLimits())
    s_way = fit.curve.arc_length(fit.params)
    for seg in ori.segments:
        f = seg.at(seg.times)
        want = Rotation.from_quat(seg.quat).as_matrix()
        assert np.max(angle_between(f.rot, want)) <= 1e-12
    # every waypoint of the taught file: the fit's orientation at its arc length
    seg = ori.segments[0]
    got = seg.at(s_way).rot
    want = quat_matrices(fit.orientations)
    assert np.max(angle_between(got, want)) <= 1e-12
    # at the pick and place stops a setpoint lands exactly: the taught rpy
    down = {90.0: None, 180.0: None}
    for yaw in down:
        down[yaw] = Rotation.from_euler("xyz", [math.pi, 0, math.radians(yaw)]).as_matrix()
    stops = [u for _, u in result.interpolation.meta.stops]
    for u, yaw in zip(stops, (90.0, 180.0), strict=True):
        k = int(np.flatnonzero(sp.u == u)[0])
        assert angle_between(quat_matrices(sp.quat[k : k + 1]), down[yaw][None])[0] <= TOL


def test_taught_orientations_that_repeat_are_held_exactly_and_joined_in_c2():
    """Yaw 90 deg taught on three waypoints, 0 deg on the next three (a gripper
    over the pick, then over the place): held exactly on both (a C2 spline
    through them overshot to 91.7 deg), the turn on the segment between,
    whose rate and acceleration vanish where it meets the holds."""
    quat = Rotation.from_euler("xyz", [[math.pi, 0, math.pi / 2]] * 3 + [[math.pi, 0, 0]] * 3)
    times = np.array([0.0, 0.1, 0.2, 0.5, 0.6, 0.7])
    ori = SplineOrientation(times=times, quat=quat.as_quat())
    s = np.linspace(0.0, 0.7, 7001)
    f = ori.at(s)
    rot = Rotation.from_matrix(f.rot)
    yaw = rot.as_euler("xyz")[:, 2]
    held = (s <= 0.2) | (s >= 0.5)
    np.testing.assert_allclose(np.abs(yaw[held & (s <= 0.2)]), math.pi / 2, atol=1e-12)
    np.testing.assert_allclose(np.abs(yaw[held & (s >= 0.5)]), 0.0, atol=1e-12)
    assert np.all((yaw >= -1e-12) & (yaw <= math.pi / 2 + 1e-12))
    assert np.all(f.omega_s[held] == 0.0) and np.all(f.omega_ss[held] == 0.0)
    at = ori.at(times).rot
    assert np.max(angle_between(at, quat.as_matrix())) <= 1e-12
    # omega_s and omega_ss against finite differences of R (world frame): C2
    h = s[1] - s[0]
    fd = (rot[1:] * rot[:-1].inv()).as_rotvec() / h
    np.testing.assert_allclose(fd, 0.5 * (f.omega_s[1:] + f.omega_s[:-1]), atol=1e-5)
    fdd = np.diff(f.omega_s, axis=0) / h
    np.testing.assert_allclose(fdd, 0.5 * (f.omega_ss[1:] + f.omega_ss[:-1]), atol=1e-3 * 100)


def test_orientations_without_repeats_keep_the_rotation_spline():
    rng = np.random.default_rng(14)
    quat = Rotation.from_rotvec(rng.normal(0.0, 0.5, (5, 3))).as_quat()
    times = np.array([0.0, 0.1, 0.25, 0.3, 0.5])
    s = np.linspace(0.0, 0.5, 301)
    got = SplineOrientation(times=times, quat=quat).at(s).rot
    want = RotationSpline(times, Rotation.from_quat(quat))(s).as_matrix()
    assert np.max(angle_between(got, want)) <= 1e-12


def test_tangent_keeps_the_tool_at_a_constant_angle_to_the_seam():
    result = run("ur5_weld_seam.yaml")
    fit, sp = result.fit, result.interpolation.setpoints
    t = unit_derivatives(fit.curve, sp.u, (0.0, 1.0))[0]
    rot = quat_matrices(sp.quat)
    local = np.einsum("nji,nj->ni", rot, t)  # the tangent in the tool frame
    assert np.max(np.linalg.norm(local - local[0], axis=1)) <= TOL
    # the first waypoint's rpy [160deg, 0, 90deg] against the seam's start tangent
    r0 = Rotation.from_euler("xyz", np.radians([160.0, 0.0, 90.0])).as_matrix()
    np.testing.assert_allclose(local[0], r0.T @ t[0], atol=TOL)
    # the seam swings, so the torch does
    assert angle_between(np.broadcast_to(rot[0], rot.shape), rot).max() > math.radians(20)


def test_angular_limits_hold_on_finite_differences_of_the_quaternions():
    wmax, alphamax = math.radians(20), math.radians(40)
    result = run("ur5_pick_place_oriented.yaml", wmax="20deg/s", alphamax="40deg/s^2")
    sp = result.interpolation.setpoints
    speed, accel = fd_rates(sp.quat, 0.002)
    assert speed.max() <= 1.01 * wmax and accel.max() <= 1.01 * alphamax
    shares = result.summary.binding_share
    assert shares["wmax"] > 0.2 and "alphamax" in shares
    assert result.summary.fd_omega_max <= 1.01 * wmax
    free = run("ur5_pick_place_oriented.yaml")
    assert result.summary.duration > free.summary.duration


# ---------------------------------------------------------------------------
# The pieces


def test_double_reflection_scan_is_the_sequential_method():
    rng = np.random.default_rng(1401)
    s = np.sort(rng.uniform(0, 3, 500))
    x = np.c_[np.cos(s), np.sin(2 * s), 0.3 * s]
    t = np.c_[-np.sin(s), 2 * np.cos(2 * s), 0.3 * np.ones_like(s)]
    t /= np.linalg.norm(t, axis=1)[:, None]
    r0 = np.cross(t[0], [0.0, 0.0, 1.0])
    r0 /= np.linalg.norm(r0)
    r = [r0]
    for i in range(len(s) - 1):  # Wang et al. 2008, Algorithm 1
        v1 = x[i + 1] - x[i]
        c1 = v1 @ v1
        r_l = r[-1] - 2 / c1 * (v1 @ r[-1]) * v1
        t_l = t[i] - 2 / c1 * (v1 @ t[i]) * v1
        v2 = t[i + 1] - t_l
        r.append(r_l - 2 / (v2 @ v2) * (v2 @ r_l) * v2)
    got = rotation_minimizing(x, t, r0)
    np.testing.assert_allclose(got, np.array(r), atol=1e-12)
    assert np.max(np.abs(np.einsum("ij,ij->i", got, t))) <= 1e-15


def test_signs_are_made_continuous():
    rng = np.random.default_rng(1402)
    q = Rotation.from_rotvec(np.cumsum(rng.normal(0, 0.05, (200, 3)), axis=0)).as_quat()
    q = q[:, [3, 0, 1, 2]] * rng.choice([-1.0, 1.0], 200)[:, None]
    c = continuous_signs(q)
    assert np.min(np.einsum("ij,ij->i", c[1:], c[:-1])) > 0
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", c, q)), 1.0, atol=1e-15)


# ---------------------------------------------------------------------------
# The CLI


def test_curve_file_carries_the_mode_and_interpolate_writes_the_columns(tmp_path, run_nurbs):
    curve = tmp_path / "c.yaml"
    code, _, err = run_nurbs(
        ["fit", REPO / "samples" / "ur5_pick_place_oriented.csv", "--units", "mm",
         "--angle-units", "deg", "-o", curve]
    )  # fmt: skip
    assert code == 0, err
    text = curve.read_text()
    assert "orientation: taught" in text and "orientations:" in text
    out = tmp_path / "sp.csv"
    robot = REPO / "configs" / "robots" / "ur5.yaml"
    code, _, err = run_nurbs(
        ["interpolate", curve, "--robot", robot, "--orientation", "fixed", "--vmax", "400mm/s",
         "--amax", "3m/s^2", "-o", out, "--quiet"]
    )  # fmt: skip
    assert code == 0, err
    lines = out.read_text().splitlines()
    assert lines[0] == "# format: nurbs-setpoints/2"
    assert '# orientation: "fixed"' in lines
    header = next(h for h in lines if not h.startswith("#"))
    assert ",chord_error,quat_w,quat_x,quat_y,quat_z,omega,q1," in header
    rows = np.loadtxt(lines[lines.index(header) + 1 :], delimiter=",")
    quat = rows[:, 11:15]
    np.testing.assert_allclose(quat, np.broadcast_to(quat[0], quat.shape), atol=1e-15)
    assert np.all(rows[:, 15] == 0.0)


def test_orientation_errors_exit_2_naming_the_option_or_key(tmp_path, run_nurbs):
    code, _, err = run_nurbs(
        ["run", JOBS / "ur5_pick_place.yaml", "--wmax", "30deg/s", "-o", tmp_path / "a"]
    )
    last = err.splitlines()[-1]
    assert code == 2 and last.startswith("error: --wmax given, but the orientation is free"), err
    job = tmp_path / "j.yaml"
    job.write_text(
        f"waypoints: {REPO / 'samples' / 'ur5_pick_place.csv'}\nunits: mm\n"
        f"robot: {REPO / 'configs' / 'robots' / 'ur5.yaml'}\norientation: taught\n"
    )
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "b"])
    last = err.splitlines()[-1]
    assert code == 2 and "orientation' taught" in last or "orientation taught" in last, err
    job.write_text(job.read_text().replace("taught", "fixed") + "wmax: 5mm/s\n")
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "c"])
    assert code == 2 and f"{job}:5: key 'wmax'" in err and err.count("\n") == 1, err


# ---------------------------------------------------------------------------
# Random reachable pose paths, through the whole interpolation


def _robot(kind: str, rng) -> Robot:
    if kind != "random6r":
        return load_robot(str(REPO / "configs" / "robots" / f"{kind}.yaml"))
    joints = tuple(
        Joint(
            type="revolute",
            a=float(rng.uniform(-0.3, 0.3)),
            alpha=float(rng.choice([math.pi / 2, -math.pi / 2])),
            d=float(rng.uniform(-0.2, 0.2)),
            offset=0.0,
            limits=(-3.0, 3.0),
        )
        for _ in range(6)
    )
    return Robot(
        name="random6r",
        convention="standard",
        joints=joints,
        base=transform_from_xyz_rpy(rng.uniform(-0.2, 0.2, 3), rng.uniform(-1, 1, 3)),
        tool=transform_from_xyz_rpy(rng.uniform(-0.05, 0.05, 3), rng.uniform(-1, 1, 3)),
        home=rng.uniform(-1.2, 1.2, 6),
    )


@settings(max_examples=9, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    kind=st.sampled_from(["ur5", "puma560", "random6r"]),
    seed=st.integers(0, 2**31 - 1),
    amp=st.floats(0.05, 0.25),
)
def test_property_random_reachable_pose_paths(kind, seed, amp):
    rng = np.random.default_rng(seed)
    robot = _robot(kind, rng)
    room = np.minimum(robot.home - robot.lower, robot.upper - robot.home)
    steps = np.linspace(0.0, 1.0, 7)[:, None]
    q_way = robot.home + np.minimum(amp, 0.4 * room) * np.sin(
        np.outer(steps, rng.uniform(2, 4, robot.n)) + rng.uniform(0, 6, robot.n)
    ) * steps  # fmt: skip
    t = textbook_fk(robot, q_way)
    seg = np.linalg.norm(np.diff(t[:, :3, 3], axis=0), axis=1)
    assume(seg.min() > 0.01)
    quat = Rotation.from_matrix(t[:, :3, :3]).as_quat()[:, [3, 0, 1, 2]]
    fit = fit_program(TaughtProgram(points=t[:, :3, 3], orientation=quat), FitOptions())
    assert fit.orientation is Orientation.TAUGHT
    limits = Limits(period=0.002, tol=2e-6, vmax=0.2, amax=2.0)
    try:
        result = interpolate(fit, limits, options=SchedulerOptions(), robot=robot, bound=False)
    except PathPointError as exc:  # a singular or unreachable stretch is named, never a jump
        assume(exc.kind is None)
        raise
    sp = result.setpoints
    check_pose(robot, sp)
    dq = np.abs(np.diff(sp.q, axis=0))
    assert dq.max() < 0.05  # continuous: no branch flip or 2 pi jump between servo steps
    assert result.summary.max_orientation_residual <= TOL
    _ = replace  # (kept for symmetry with the other IK tests)
