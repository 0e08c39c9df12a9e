"""Orientation end to end on the shipped robots (issue 14 items 4 and 5).

A UR5 pose path through a wrist singularity exits 1 naming the taught
waypoint nearest to it; the 7-DOF Panda with ``fixed`` and ``taught``
orientations; the SCARA (``[x, y, z, yaw]``) and ffsr4 (``[x, y, z,
pitch]``) with their task: the controlled component met, the others free.
Waypoints are FK poses of joint configurations, so they are reachable.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from nurbscli.io import load_job, load_robot
from nurbscli.job import run_job
from nurbscli.robot import fk

REPO = Path(__file__).resolve().parents[1]
ROBOTS = REPO / "configs" / "robots"
TOL = 1e-9


def _poses(robot, qs: np.ndarray, tilt=None) -> list[list[float]]:
    """[x, y, z (mm), quat w, x, y, z] of FK(q) per row of qs (tilt: an extra
    rotation in the tool frame, a component the arm may not control)."""
    rows = []
    for q in qs:
        t = fk(robot, q)
        rot = t[:3, :3] if tilt is None else t[:3, :3] @ tilt
        x, y, z, w = Rotation.from_matrix(rot).as_quat()
        rows.append([*(1e3 * t[:3, 3]), w, x, y, z])
    return rows


def _job(tmp: Path, robot_file: str, rows, orientation="taught", vmax="100mm/s") -> Path:
    csv = ["# format: nurbs-waypoints/2", "x,y,z,quat_w,quat_x,quat_y,quat_z"]
    csv += [",".join(f"{v:.15g}" for v in r) for r in rows]
    (tmp / "w.csv").write_text("\n".join(csv) + "\n")
    job = [
        "format: nurbs-job/1",
        "name: ori",
        "waypoints: w.csv",
        "units: mm",
        f"robot: {ROBOTS / robot_file}",
        f"orientation: {orientation}",
        "period: 2ms",
        "tol: 5um",
        f"vmax: {vmax}",
        "amax: 2m/s^2",
    ]
    (tmp / "job.yaml").write_text("\n".join(job) + "\n")
    return tmp / "job.yaml"


def _line(robot, q0, dq, n=5) -> np.ndarray:
    return np.asarray(q0)[None, :] + np.linspace(0.0, 1.0, n)[:, None] * np.asarray(dq)[None, :]


def _fk_all(robot, q):
    return np.stack([fk(robot, qi) for qi in q])


def _rot(quat):
    return Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_matrix()


def test_a_wrist_singularity_exits_1_naming_the_nearest_waypoint(tmp_path, run_nurbs):
    robot = load_robot(str(ROBOTS / "ur5.yaml"))
    q0 = np.array([0.3, -1.6, 1.6, -1.6, -0.4, 0.5])
    rows = _poses(robot, _line(robot, q0, [0, 0, 0, 0, 0.8, 0]))  # q5 through 0
    job = _job(tmp_path, "ur5.yaml", rows)
    code, _, err = run_nurbs(["run", job, "-o", tmp_path / "out"])
    assert code == 1
    (line,) = err.strip().splitlines()
    assert f"w.csv:5: waypoint 3 ({tmp_path / 'w.csv'}:5): " in line
    assert "mm along the path" in line and "joints 4 and 6 aligned" in line
    assert not (tmp_path / "out").exists()  # never a jumping joint path


@pytest.mark.parametrize("orientation", ["fixed", "taught"])
@settings(max_examples=3, deadline=None, suppress_health_check=list(HealthCheck))
@given(seed=st.integers(0, 10_000))
def test_property_panda_pose_paths(tmp_path_factory, orientation, seed):
    robot = load_robot(str(ROBOTS / "panda.yaml"))
    rng = np.random.default_rng(seed)
    dq = rng.uniform(-0.25, 0.25, robot.n)
    rows = _poses(robot, _line(robot, robot.home, dq, 4))
    tmp = tmp_path_factory.mktemp("panda")
    result = run_job(load_job(str(_job(tmp, "panda.yaml", rows, orientation))))
    sp = result.interpolation.setpoints
    t = _fk_all(robot, sp.q)
    assert np.max(np.linalg.norm(t[:, :3, 3] - sp.xyz, axis=1)) <= TOL
    angle = Rotation.from_matrix(np.transpose(_rot(sp.quat), (0, 2, 1)) @ t[:, :3, :3])
    assert np.max(angle.magnitude()) <= TOL
    if orientation == "fixed":
        np.testing.assert_allclose(sp.quat, np.broadcast_to(sp.quat[0], sp.quat.shape), atol=1e-12)
    fd = np.abs(np.diff(sp.q, axis=0)) / 0.002
    assert np.all(fd <= 1.01 * robot.vmax)
    assert result.summary.max_orientation_residual <= TOL


def _yaw_error(cmd: np.ndarray, got: np.ndarray) -> np.ndarray:
    """(N,) z . e, e = 1/2 sum_i c_i x f_i: the rotation about the base z between them."""
    e = 0.5 * np.cross(np.transpose(cmd, (0, 2, 1)), np.transpose(got, (0, 2, 1))).sum(axis=1)
    return e[:, 2]


def test_the_scara_meets_its_yaw_and_leaves_the_tilt_free(tmp_path):
    robot = load_robot(str(ROBOTS / "scara.yaml"))
    qs = _line(robot, robot.home, [0.3, -0.4, 0.05, 0.8])
    tilt = Rotation.from_euler("x", 0.1).as_matrix()  # the SCARA cannot tilt
    result = run_job(load_job(str(_job(tmp_path, "scara.yaml", _poses(robot, qs, tilt)))))
    sp = result.interpolation.setpoints
    t = _fk_all(robot, sp.q)
    assert np.max(np.linalg.norm(t[:, :3, 3] - sp.xyz, axis=1)) <= TOL
    assert np.max(np.abs(_yaw_error(_rot(sp.quat), t[:, :3, :3]))) <= TOL
    # the tilt stays uncommanded: the tool is 0.1 rad off the commanded frame
    angle = Rotation.from_matrix(np.transpose(_rot(sp.quat), (0, 2, 1)) @ t[:, :3, :3])
    np.testing.assert_allclose(angle.magnitude(), 0.1, atol=1e-6)
    # and the yaw does turn with the taught orientations
    yaw = np.unwrap(np.arctan2(t[:, 1, 0], t[:, 0, 0]))
    assert abs(yaw[-1] - yaw[0]) > 0.5


def _pitch_axis(robot, q: np.ndarray) -> np.ndarray:
    """(N, 3) the world axis the last joint turns the tool about (the arm's pitch axis)."""
    step = np.zeros(robot.n)
    step[-1] = 1e-6
    rot = _fk_all(robot, q)[:, :3, :3]
    moved = _fk_all(robot, q + step)[:, :3, :3]
    vec = Rotation.from_matrix(moved @ np.transpose(rot, (0, 2, 1))).as_rotvec()
    return vec / np.linalg.norm(vec, axis=1)[:, None]


def test_ffsr4_meets_its_pitch_and_leaves_the_rest_free(tmp_path):
    robot = load_robot(str(ROBOTS / "ffsr4.yaml"))
    qs = _line(robot, robot.home, np.array([0.2, 0.15, -0.2, 0.3])[: robot.n])
    result = run_job(load_job(str(_job(tmp_path, "ffsr4.yaml", _poses(robot, qs)))))
    sp = result.interpolation.setpoints
    t = _fk_all(robot, sp.q)
    assert np.max(np.linalg.norm(t[:, :3, 3] - sp.xyz, axis=1)) <= TOL
    cmd = _rot(sp.quat)
    e = 0.5 * np.cross(np.transpose(cmd, (0, 2, 1)), np.transpose(t[:, :3, :3], (0, 2, 1))).sum(1)
    assert np.max(np.abs(np.einsum("ij,ij->i", e, _pitch_axis(robot, sp.q)))) <= TOL
    # between the taught poses the spline leaves the arm's reach: the rest is free
    angle = Rotation.from_matrix(np.transpose(cmd, (0, 2, 1)) @ t[:, :3, :3]).magnitude()
    assert angle[0] <= TOL and angle[-1] <= TOL and angle.max() > 1e-6
    assert result.summary.max_orientation_residual <= TOL
