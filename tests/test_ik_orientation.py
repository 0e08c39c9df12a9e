"""White-box checks of the task rows the IK's Newton uses: residuals, Jacobians
and exact second derivatives of the position and orientation rows against
central differences, for every task kind, both D-H conventions."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nurbscli.io import load_robot
from nurbscli.robot import TASKS
from nurbscli.robot.ik import Problem, pack, rotation_rates, task_hessian, task_terms
from nurbscli.robot.kinematics import fk

ROBOTS = Path(__file__).resolve().parents[1] / "configs" / "robots"
CASES = [(name, task) for name in ("ur5", "panda") for task in TASKS] + [
    ("scara", TASKS[1]),
    ("ffsr4", TASKS[2]),
]


def _setup(name, task, seed):
    robot = replace(load_robot(ROBOTS / f"{name}.yaml"), task=task)
    rng = np.random.default_rng(seed)
    q = np.clip(robot.home + rng.uniform(-0.3, 0.3, (4, robot.n)), robot.lower, robot.upper)
    pose = fk(robot, q)
    # a commanded frame near (not at) the reached one, and a nearby position
    tweak = Rotation.from_rotvec(rng.uniform(-0.2, 0.2, (4, 3))).as_matrix()
    pb = Problem.of(robot, None, task)
    xt = pack(
        pose[:, :3, 3] + rng.uniform(-0.01, 0.01, (4, 3)), tweak @ pose[:, :3, :3], pb.task.tool_rot
    )
    if pb.m == 3:
        xt = xt[:3]
    return robot, pb, q.T.copy(), xt, rng


@pytest.mark.parametrize("name, task", CASES)
def test_task_jacobian_matches_central_differences(name, task):
    robot, pb, q, xt, _ = _setup(name, task, 401)
    res, jac = task_terms(pb, q, xt)  # (m, N), (n, m, N)
    eps = 1e-6
    for a in range(robot.n):
        dq = np.zeros_like(q)
        dq[a] = eps
        fd = (task_terms(pb, q + dq, xt)[0] - task_terms(pb, q - dq, xt)[0]) / (2 * eps)
        np.testing.assert_allclose(jac[a], fd, atol=1e-8, err_msg=f"{name} {task} joint {a + 1}")


@pytest.mark.parametrize("name, task", CASES)
def test_task_curvature_is_the_exact_second_derivative(name, task):
    robot, pb, q, xt, rng = _setup(name, task, 402)
    lam = rng.standard_normal((pb.m, q.shape[1]))
    h = task_hessian(pb, q, xt, lam)  # (n, n, N)
    eps = 1e-6
    for a in range(robot.n):
        dq = np.zeros_like(q)
        dq[a] = eps
        jp, jm = task_terms(pb, q + dq, xt)[1], task_terms(pb, q - dq, xt)[1]
        fd = np.einsum("kn,bkn->bn", lam, (jp - jm) / (2 * eps))  # d/dq_a of lam . J_b
        np.testing.assert_allclose(h[a], fd, atol=1e-7, err_msg=f"{name} {task} joint {a + 1}")
    np.testing.assert_allclose(h, np.transpose(h, (1, 0, 2)), atol=1e-12)


def test_pose_rows_are_the_rotation_vector_to_first_order():
    """e = L vee(skew(R_fk R_cmd^T)): |e| = L sin(angle), along its axis."""
    robot, pb, q, _, rng = _setup("ur5", TASKS[4], 403)
    pose = fk(robot, q.T)
    rotvec = rng.uniform(-0.5, 0.5, (q.shape[1], 3))
    cmd = Rotation.from_rotvec(-rotvec).as_matrix() @ pose[:, :3, :3]  # R_fk R_cmd^T = exp(rotvec)
    res = task_terms(pb, q, pack(pose[:, :3, 3], cmd, pb.task.tool_rot))[0]
    angle = np.linalg.norm(rotvec, axis=1)
    expect = pb.task.scale * np.sin(angle)[:, None] * rotvec / angle[:, None]
    np.testing.assert_allclose(res[3:].T, expect, atol=1e-12)
    np.testing.assert_allclose(res[:3], 0.0, atol=1e-15)


def test_rotation_rates_are_the_angular_velocity_per_arc_length():
    s = np.linspace(0.0, 1.0, 1001)
    omega = np.stack([0.3 * np.ones_like(s), 0.2 * np.cos(s), 0.5 * s], axis=1)
    # integrate R' = [omega] R finely (RK4 on rotation vectors is overkill:
    # a product of exact small rotations over 100 sub-steps is O(h^2) ~ 1e-9)
    rot = [np.eye(3)]
    sub = 100
    for k in range(s.size - 1):
        r = rot[-1]
        for j in range(sub):
            t = s[k] + (j + 0.5) * (s[1] - s[0]) / sub
            w = np.array([0.3, 0.2 * np.cos(t), 0.5 * t])
            r = Rotation.from_rotvec(w * (s[1] - s[0]) / sub).as_matrix() @ r
        rot.append(r)
    got = rotation_rates(s, np.array(rot)).T
    np.testing.assert_allclose(got, omega, atol=1e-6)
