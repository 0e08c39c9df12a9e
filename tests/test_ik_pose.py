"""Pose IK (issue 14): the tool frame along the path, per the robot's task.

Every check of the solved joints goes through a textbook forward kinematics
written here from the D-H table (standard and modified), not the package's.
Paths are the image of smooth joint-space curves inside the limits, so they
are reachable continuously from home.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from nurbscli.errors import InfeasibleError, InputError
from nurbscli.io import load_robot
from nurbscli.robot import Joint, Robot, transform_from_xyz_rpy
from nurbscli.robot.ik import (
    IKSettings,
    PathPointError,
    joints_at,
    singular_check,
    solve_path,
)
from nurbscli.robot.kinematics import jacobian

ROBOTS = Path(__file__).resolve().parents[1] / "configs" / "robots"
TOL = IKSettings().position_tol  # 1e-9 m and 1e-9 rad
_CACHE: dict = {}


def shipped(name: str) -> Robot:
    if name not in _CACHE:
        _CACHE[name] = load_robot(ROBOTS / f"{name}.yaml")
    return _CACHE[name]


# ---------------------------------------------------------------------------
# The test's own forward kinematics, from the D-H table


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(np.shape(t) + (4, 4))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    return out


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _trans(x, y, z):
    out = np.zeros(np.shape(z) + (4, 4))
    out[..., :, :] = np.eye(4)
    out[..., 0, 3], out[..., 1, 3], out[..., 2, 3] = x, y, z
    return out


def textbook_fk(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4) T = base A_1 ... A_n tool with standard D-H
    A = Rz(theta) Tz(d) Tx(a) Rx(alpha) or modified (Craig) D-H
    A = Rx(alpha) Tx(a) Rz(theta) Tz(d); theta = q + offset (revolute),
    d = q + offset (prismatic)."""
    q = np.atleast_2d(q)
    t = np.broadcast_to(robot.base, (q.shape[0], 4, 4)).copy()
    for j, jt in enumerate(robot.joints):
        var = q[:, j] + jt.offset
        theta = var if jt.revolute else np.full(q.shape[0], jt.theta)
        d = np.full(q.shape[0], jt.d) if jt.revolute else var
        rot_z, tz = _rz(theta), _trans(0.0, 0.0, d)
        tx, rx = _trans(jt.a, 0.0, 0.0), _rx(jt.alpha)
        a = rx @ tx @ rot_z @ tz if robot.convention == "modified" else rot_z @ tz @ tx @ rx
        t = t @ a
    return t @ robot.tool


def rotation_error(r_cmd: np.ndarray, r_fk: np.ndarray) -> np.ndarray:
    """(N,) [rad] the angle of R_cmd^T R_fk."""
    return Rotation.from_matrix(np.transpose(r_cmd, (0, 2, 1)) @ r_fk).magnitude()


def axis_error(z_cmd: np.ndarray, z_fk: np.ndarray) -> np.ndarray:
    """(N,) [rad] the angle between two unit vectors (accurate near 0)."""
    return np.arctan2(np.linalg.norm(np.cross(z_cmd, z_fk), axis=1), np.sum(z_cmd * z_fk, axis=1))


def task_sigma(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(N,) smallest singular value of [J_p; L J_w] (L the reach bound)."""
    jac = jacobian(robot, np.atleast_2d(q)).copy()
    jac[:, 3:] *= robot.reach_bound
    return np.linalg.svd(jac, compute_uv=False)[:, -1]


# ---------------------------------------------------------------------------
# Paths and robots


def joint_curve(robot: Robot, rng, amp: float = 0.06):
    """q(t) = home + a (sin(w t + ph) - sin ph), 20 % inside the limits
    (amp: metres of tool motion, about amp / 0.6 rad of a revolute joint)."""
    rev = np.array([j.revolute for j in robot.joints])
    a = np.where(rev, amp / 0.6, amp) * rng.uniform(0.5, 1.0, robot.n)
    room = np.minimum(robot.home - robot.lower, robot.upper - robot.home)
    a = np.minimum(a, 0.4 * room)
    w = rng.uniform(8.0, 16.0, robot.n)
    ph = rng.uniform(0, 2 * np.pi, robot.n)

    def q(t):
        t = np.asarray(t, dtype=float)
        return robot.home + a * (np.sin(np.multiply.outer(t, w) + ph) - np.sin(ph))

    return q


def random_6r(rng, convention: str) -> Robot:
    """A random 6R arm (D-H rows, base and tool frames) that is regular at home."""
    for _ in range(200):
        joints = tuple(
            Joint(
                type="revolute",
                a=float(rng.uniform(-0.4, 0.4)),
                alpha=float(rng.choice([math.pi / 2, -math.pi / 2, rng.uniform(-3, 3)])),
                d=float(rng.uniform(-0.3, 0.3)),
                offset=float(rng.uniform(-0.5, 0.5)),
                limits=(-3.0, 3.0),
            )
            for _ in range(6)
        )
        robot = Robot(
            name="random6r",
            convention=convention,
            joints=joints,
            base=transform_from_xyz_rpy(rng.uniform(-0.5, 0.5, 3), rng.uniform(-3, 3, 3)),
            tool=transform_from_xyz_rpy(rng.uniform(-0.1, 0.1, 3), rng.uniform(-3, 3, 3)),
            home=rng.uniform(-1.5, 1.5, 6),
        )
        if task_sigma(robot, robot.home)[0] > 0.05 * robot.reach_bound:
            return robot
    raise AssertionError("no regular random arm")  # pragma: no cover


def pose_path(robot: Robot, q_of, length: float):
    """Grid s (1 mm), the generating joints, positions and tool frames."""
    s = np.linspace(0.0, length, int(round(length * 1000)) + 1)
    q = q_of(s)
    t = textbook_fk(robot, q)
    return s, q, t[:, :3, 3], t[:, :3, :3]


def check_path(robot: Robot, jp, s, x, rot, q_gen=None):
    """Residuals at every grid point by the textbook FK, limits, continuity."""
    t = textbook_fk(robot, jp.q)
    assert np.max(np.linalg.norm(t[:, :3, 3] - x, axis=1)) <= TOL
    assert np.max(rotation_error(rot, t[:, :3, :3])) <= TOL
    assert jp.residual <= TOL and jp.orientation_residual <= TOL and jp.optimality <= TOL
    assert np.all(jp.q > robot.lower) and np.all(jp.q < robot.upper)
    # continuity: every step is what q_s predicts (no branch flip, no 2 pi jump)
    dq = np.diff(jp.q, axis=0)
    pred = 0.5 * (jp.q_s[1:] + jp.q_s[:-1]) * np.diff(s)[:, None]
    assert np.max(np.abs(dq - pred)) < 1e-5
    assert np.max(np.abs(dq)) < 0.05  # rad per 1 mm of path
    if q_gen is not None:  # a square system on the start's branch: the joints themselves
        np.testing.assert_allclose(jp.q, q_gen, atol=1e-8)


# ---------------------------------------------------------------------------
# The test's FK itself


@pytest.mark.parametrize("name", ["ur5", "puma560", "panda"])
def test_textbook_fk_is_the_published_table(name):
    robot = shipped(name)
    if name == "panda":
        # Franka's ready pose: flange 306.9 mm ahead, 590.3 mm up, pointing down
        t = textbook_fk(robot, robot.home)[0]
        np.testing.assert_allclose(t[:3, 3], [0.30689, 0.0, 0.59028], atol=1e-5)
        np.testing.assert_allclose(t[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)
    else:
        from nurbscli.robot.kinematics import fk

        q = np.random.default_rng(301).uniform(robot.lower, robot.upper, (20, robot.n))
        np.testing.assert_allclose(textbook_fk(robot, q), fk(robot, q), atol=1e-12)


# ---------------------------------------------------------------------------
# Full pose on the shipped 6- and 7-axis arms


@pytest.mark.parametrize("name", ["ur5", "puma560", "panda"])
def test_pose_path_and_setpoints_reproduce_the_commanded_frames(name):
    robot = shipped(name)
    rng = np.random.default_rng(302)
    q_of = joint_curve(robot, rng)
    s, q_gen, x, rot = pose_path(robot, q_of, 0.4)
    jp = solve_path(robot, s, x, rot)
    assert jp.task == ("x", "y", "z", "roll", "pitch", "yaw")
    check_path(robot, jp, s, x, rot, q_gen=None if robot.n == 7 else q_gen)
    assert jp.iterations <= 4  # exact second derivatives: quadratic convergence
    sk = np.sort(rng.uniform(0.0, 0.4, 700))
    tk = textbook_fk(robot, q_of(sk))
    qk, res, rres = joints_at(robot, jp, sk, tk[:, :3, 3], tk[:, :3, :3], return_orientation=True)
    reached = textbook_fk(robot, qk)
    assert res <= TOL and rres <= TOL
    assert np.max(np.linalg.norm(reached[:, :3, 3] - tk[:, :3, 3], axis=1)) <= TOL
    assert np.max(rotation_error(tk[:, :3, :3], reached[:, :3, :3])) <= TOL
    assert np.all(qk > robot.lower) and np.all(qk < robot.upper)


def test_ur5_tool_stays_level_when_told_and_q6_moves():
    """The issue's complaint: with the position task the UR5's tool axis tilts
    and q6 never moves; with the pose it holds the commanded frame."""
    robot = shipped("ur5")
    rng = np.random.default_rng(303)
    s = np.linspace(0.0, 0.3, 301)
    x0 = textbook_fk(robot, robot.home)[0]
    x = x0[:3, 3] + np.stack([0.1 * np.sin(5 * s), 0.2 * s, 0.05 * np.sin(9 * s)], axis=1)
    yaw = Rotation.from_rotvec(np.outer(0.8 * s, [0.0, 0.0, 1.0]))
    rot = (yaw * Rotation.from_matrix(x0[:3, :3])).as_matrix()  # tool z down, turning
    free = solve_path(robot, s, x)
    held = solve_path(robot, s, x, rot)
    tilt_free = axis_error(rot[:, :, 2], textbook_fk(robot, free.q)[:, :3, 2])
    assert np.ptp(free.q[:, 5]) == 0.0 and tilt_free.max() > 0.01
    check_path(robot, held, s, x, rot)
    assert np.ptp(held.q[:, 5]) > 0.2
    assert rng is not None


@settings(max_examples=16, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    kind=st.sampled_from(["ur5", "puma560", "random-standard", "random-modified"]),
    seed=st.integers(0, 2**31 - 1),
    amp=st.floats(0.01, 0.08),
    length=st.floats(0.05, 0.3),
)
def test_property_random_reachable_pose_paths_6r(kind, seed, amp, length):
    rng = np.random.default_rng(seed)
    robot = random_6r(rng, kind.split("-")[1]) if kind.startswith("random") else shipped(kind)
    q_of = joint_curve(robot, rng, amp)
    s, q_gen, x, rot = pose_path(robot, q_of, length)
    # keep 3x away from the pose singularity bound (the IK reports those)
    assume(task_sigma(robot, q_gen).min() > 0.03 * robot.reach_bound)
    jp = solve_path(robot, s, x, rot)
    check_path(robot, jp, s, x, rot, q_gen=q_gen)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), amp=st.floats(0.01, 0.1), length=st.floats(0.05, 0.4))
def test_property_random_reachable_pose_paths_panda(seed, amp, length):
    robot = shipped("panda")
    rng = np.random.default_rng(seed)
    s, q_gen, x, rot = pose_path(robot, joint_curve(robot, rng, amp), length)
    assume(task_sigma(robot, q_gen).min() > 0.03 * robot.reach_bound)
    jp = solve_path(robot, s, x, rot)
    check_path(robot, jp, s, x, rot)
    assert jp.iterations <= 4


def test_sensitivity_q_s_is_exact_and_omega_s_may_be_given():
    robot = shipped("panda")
    rng = np.random.default_rng(304)
    h = 1e-3
    s, _, x, rot = pose_path(robot, joint_curve(robot, rng), 0.3)
    jp = solve_path(robot, s, x, rot)
    q = jp.q
    fd1 = (8 * (q[3:-1] - q[1:-3]) - (q[4:] - q[:-4])) / (12 * h)
    assert np.max(np.abs(jp.q_s[2:-2] - fd1)) < 1e-6 * np.abs(fd1).max()
    # omega_s from the rotations' spline, or given: the same q_s to O(h^4)
    omega = Rotation.from_matrix(rot[1:] @ np.transpose(rot[:-1], (0, 2, 1))).as_rotvec() / h
    mid = 0.5 * (omega[1:] + omega[:-1])  # central, O(h^2): 1e-6 of q_s here
    given_omega = np.concatenate([omega[:1], mid, omega[-1:]])
    jp2 = solve_path(robot, s, x, rot, omega_s=given_omega)
    np.testing.assert_allclose(jp2.q, jp.q, atol=1e-14)
    assert np.max(np.abs(jp2.q_s[1:-1] - jp.q_s[1:-1])) < 1e-4 * np.abs(jp.q_s).max()


def test_quaternions_scalar_last_are_the_same_as_matrices():
    robot = shipped("ur5")
    s, _, x, rot = pose_path(robot, joint_curve(robot, np.random.default_rng(305)), 0.1)
    quat = Rotation.from_matrix(rot).as_quat()  # [x, y, z, w]
    a, b = solve_path(robot, s, x, rot), solve_path(robot, s, x, quat)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    qk = joints_at(robot, a, s[:5], x[:5], quat[:5])[0]
    np.testing.assert_allclose(qk, a.q[:5], atol=1e-10)


def test_without_orientations_the_position_ik_is_unchanged():
    robot = shipped("ur5")
    s, _, x, rot = pose_path(robot, joint_curve(robot, np.random.default_rng(306)), 0.2)
    plain = solve_path(robot, s, x)
    position_task = solve_path(robot, s, x, rot, task=("x", "y", "z"))
    assert plain.task == position_task.task == ("x", "y", "z")
    for name in ("q", "q_s", "q_ss"):
        assert np.array_equal(getattr(plain, name), getattr(position_task, name))
    assert plain.orientation_residual == 0.0


# ---------------------------------------------------------------------------
# Reduced orientation tasks


@pytest.mark.parametrize("name", ["ur5", "puma560", "panda"])
def test_axis_task_holds_the_tool_z_and_leaves_the_spin_free(name):
    robot = replace(shipped(name), task=("x", "y", "z", "axis"))
    rng = np.random.default_rng(307)
    s, _, x, rot = pose_path(robot, joint_curve(robot, rng), 0.3)
    jp = solve_path(robot, s, x, rot)
    t = textbook_fk(robot, jp.q)
    assert np.max(np.linalg.norm(t[:, :3, 3] - x, axis=1)) <= TOL
    assert axis_error(rot[:, :, 2], t[:, :3, 2]).max() <= TOL
    assert jp.orientation_residual <= TOL
    # the tool z is the last joint's axis and the tool point on it: that
    # joint moves neither, so it stays at home and the spin is free
    assert np.all(jp.q[:, -1] == robot.home[-1]) and np.all(jp.q_s[:, -1] == 0.0)
    sk = np.sort(rng.uniform(0.0, 0.3, 300))
    tk = textbook_fk(robot, joint_curve(robot, np.random.default_rng(307))(sk))
    qk = joints_at(robot, jp, sk, tk[:, :3, 3], tk[:, :3, :3])[0]
    assert axis_error(tk[:, :3, 2], textbook_fk(robot, qk)[:, :3, 2]).max() <= TOL


def test_yaw_task_on_the_scara_and_pitch_task_on_the_planar_arm():
    for name, task in (("scara", ("x", "y", "z", "yaw")), ("ffsr4", ("x", "y", "z", "pitch"))):
        robot = replace(shipped(name), task=task)
        rng = np.random.default_rng(308)
        s, q_gen, x, rot = pose_path(robot, joint_curve(robot, rng), 0.3)
        jp = solve_path(robot, s, x, rot)
        # 4 joints, 4 constraints, commands from the arm's own FK: the full
        # frame follows, and the joints are the generating ones
        check_path(robot, jp, s, x, rot, q_gen=q_gen)


def test_yaw_component_alone_is_controlled_on_a_tilted_command():
    """A commanded frame the SCARA cannot take (tilted): the yaw (rotation
    about the base z) is held, the tilt is not."""
    robot = replace(shipped("scara"), task=("x", "y", "z", "yaw"))
    s, _, x, rot = pose_path(robot, joint_curve(robot, np.random.default_rng(309)), 0.2)
    tilt = Rotation.from_rotvec([0.1, 0.05, 0.0]).as_matrix()
    jp = solve_path(robot, s, x, tilt @ rot)
    reached = textbook_fk(robot, jp.q)[:, :3, :3]
    # the yaw error: the base-z component of the skew part of R_fk R_cmd^T
    rel = reached @ np.transpose(tilt @ rot, (0, 2, 1))
    assert np.max(np.abs(rel[:, 1, 0] - rel[:, 0, 1])) / 2 <= TOL
    assert rotation_error(tilt @ rot, reached).min() > 0.05


# ---------------------------------------------------------------------------
# Singularities


def _line_and_slerp(robot: Robot, qa: np.ndarray, qb: np.ndarray):
    """A straight line with a uniform rotation between the poses at qa and qb."""
    ta, tb = textbook_fk(robot, qa)[0], textbook_fk(robot, qb)[0]
    length = float(np.linalg.norm(tb[:3, 3] - ta[:3, 3]))
    s = np.linspace(0.0, length, int(length * 1000) + 1)
    f = s / length
    x = ta[:3, 3] + np.outer(f, tb[:3, 3] - ta[:3, 3])
    rel = Rotation.from_matrix(tb[:3, :3] @ ta[:3, :3].T).as_rotvec()
    rot = (Rotation.from_rotvec(np.outer(f, rel)) * Rotation.from_matrix(ta[:3, :3])).as_matrix()
    return s, x, rot


@pytest.mark.parametrize("name, wrist", [("ur5", 4), ("puma560", 4)])
def test_path_through_a_wrist_singularity_names_the_aligned_joints(name, wrist):
    robot = shipped(name)
    home = np.array(robot.home, dtype=float)
    home[wrist] = -0.3  # joint 5 at -0.3 rad, the wrist singularity at 0
    robot = replace(robot, home=home)
    qb = home.copy()
    qb[wrist], qb[0] = 0.3, qb[0] + 0.2
    s, x, rot = _line_and_slerp(robot, home, qb)
    with pytest.raises(PathPointError) as info:
        solve_path(robot, s, x, rot)
    err = info.value
    assert err.exit_code == 1 and isinstance(err, InfeasibleError)
    assert err.kind == "singular" and err.joints == (4, 6)
    assert "wrist singularity: joints 4 and 6 aligned" in str(err)
    i = err.index
    assert err.s == pytest.approx(s[i]) and np.allclose(err.position, x[i])
    assert f"s = {s[i]:.6g} m" in str(err) and "mm)" in str(err)
    assert 0.2 * s[-1] < err.s < 0.8 * s[-1]  # near the middle, where q5 passes 0
    assert "\n" not in str(err)


def test_stretched_elbow_and_the_base_axis_are_named():
    robot = shipped("ffsr4")
    shoulder = np.array([0.0, 0.0, 0.25])
    u = np.array([math.cos(0.3), 0.0, math.sin(0.3)])
    s = np.linspace(0.0, 0.45, 451)
    with pytest.raises(PathPointError, match="elbow singularity: the arm is stretched") as info:
        solve_path(robot, s, shoulder + np.outer(0.6 + s, u))  # to exactly 1.05 m
    assert info.value.index == 450 and info.value.s == pytest.approx(0.45)
    t = np.linspace(0.1, -0.1, 201)
    xs = np.stack([t, np.zeros_like(t), np.full_like(t, 0.6)], axis=1)
    with pytest.raises(
        PathPointError, match="shoulder singularity: the tool is over the base axis of joint 1"
    ) as info:
        solve_path(robot, np.abs(t - t[0]), xs)
    assert info.value.index == 100 and info.value.joints == (1,)


def test_one_joint_arm_with_the_tool_on_its_axis_is_a_singularity_not_a_crash():
    joint = Joint(type="revolute", a=0.0, alpha=0.0, d=0.2, limits=(-3.0, 3.0))
    tool = transform_from_xyz_rpy([0.0, 0.0, 0.1], [0.0, 0.0, 0.0])
    robot = Robot(name="spindle", convention="standard", joints=(joint,), tool=tool, home=[0.0])
    s = np.linspace(0.0, 0.01, 11)
    for xs in (np.tile([0.0, 0.0, 0.3], (11, 1)), [0.0, 0.0, 0.3] + np.outer(s, [1.0, 0.0, 0.0])):
        with pytest.raises(PathPointError, match="singular") as info:
            solve_path(robot, s, xs)
        assert info.value.kind == "singular" and info.value.exit_code == 1


def test_feed_collapse_names_the_singularity_and_its_arc_length():
    robot = shipped("ffsr4")
    shoulder = np.array([0.0, 0.0, 0.25])
    u = np.array([math.cos(0.2), 0.0, math.sin(0.2)])
    s = np.linspace(0.0, 0.3, 301)
    jp = solve_path(robot, s, shoulder + np.outer(1.05 - 1e-7 - 0.3 + s, u))
    with pytest.raises(PathPointError, match=r"is singular \(elbow singularity") as info:
        singular_check(jp, robot, 0.5)
    assert info.value.s == pytest.approx(s[info.value.index]) and info.value.index > 290


# ---------------------------------------------------------------------------
# Input errors and settings


def test_bad_orientations_and_tasks_are_input_errors():
    robot = shipped("ur5")
    s, _, x, rot = pose_path(robot, joint_curve(robot, np.random.default_rng(310)), 0.05)
    with pytest.raises(InputError, match="orientations have shape"):
        solve_path(robot, s, x, rot[:-1])
    bad = rot.copy()
    bad[3] *= 1.01
    with pytest.raises(InputError, match="matrix 3 is not a rotation"):
        solve_path(robot, s, x, bad)
    mirror = rot.copy()
    mirror[2, :, 0] *= -1.0
    with pytest.raises(InputError, match="matrix 2 is not a rotation"):
        solve_path(robot, s, x, mirror)
    with pytest.raises(InputError, match="quaternion 0 is zero"):
        solve_path(robot, s, x, np.zeros((s.size, 4)))
    with pytest.raises(InputError, match="task"):
        solve_path(robot, s, x, rot, task=("x", "y", "z", "spin"))
    with pytest.raises(InputError, match="omega_s"):
        solve_path(robot, s, x, rot, omega_s=np.zeros((3, 3)))
    jp = solve_path(robot, s, x, rot)
    with pytest.raises(InputError, match="setpoint orientations are missing"):
        joints_at(robot, jp, s[:2], x[:2])
    with pytest.raises(InputError, match="setpoint orientations have shape"):
        joints_at(robot, jp, s[:2], x[:2], rot[:3])


def test_settings_are_a_frozen_validated_value():
    default = IKSettings()
    assert default.position_tol == 1e-9 and default.newton_block == 8192
    with pytest.raises(AttributeError):
        default.position_tol = 1.0  # type: ignore[misc]
    with pytest.raises(InputError, match="position_tol"):
        IKSettings(position_tol=-1.0)
    with pytest.raises(InputError, match="lane_steps"):
        IKSettings(lane_steps=2.5)
    with pytest.raises(TypeError):
        IKSettings(1e-9)  # type: ignore[misc]  # keyword-only
    robot = shipped("ur5")
    s, _, x, rot = pose_path(robot, joint_curve(robot, np.random.default_rng(311)), 0.05)
    loose = IKSettings(pose_singular_sigma_rel=0.9)  # everything is 'singular'
    with pytest.raises(PathPointError, match="singular"):
        solve_path(robot, s, x, rot, settings=loose)
    assert solve_path(robot, s, x, rot).settings == default


def test_start_q_follows_the_path_from_its_own_branch():
    """From start_q the path is followed on start_q's branch: on the UR5 (a
    square system) the generating joints; and from start_q - 2 pi on joint 6
    (the same pose, the UR5's joints turn +-360 deg) the same path 2 pi apart."""
    robot = shipped("ur5")
    start = np.array(robot.home, dtype=float) + np.array([0.3, -0.2, 0.3, 0.2, 0.4, 1.0])
    wiggle = joint_curve(robot, np.random.default_rng(312))

    def q_of(t):
        return wiggle(t) - robot.home + start

    s, q_gen, x, rot = pose_path(robot, q_of, 0.2)
    jp = solve_path(robot, s, x, rot, start_q=start)
    check_path(robot, jp, s, x, rot, q_gen=q_gen)
    assert jp.start_distance == 0.0 and jp.start_angle < 1e-7
    turned = start - np.array([0, 0, 0, 0, 0, 2 * np.pi])
    jp2 = solve_path(robot, s, x, rot, start_q=turned)
    np.testing.assert_allclose(jp2.q - jp.q, np.tile(turned - start, (s.size, 1)), atol=1e-9)
    with pytest.raises(InputError, match="start_q joint 1"):
        solve_path(robot, s, x, rot, start_q=np.full(6, 7.0))
    with pytest.raises(InputError, match="start_q has 2 values"):
        solve_path(robot, s, x, rot, start_q=[0.0, 0.0])


def test_feed_collapse_near_a_wrist_singularity_names_it():
    """Passing 3.5 deg from the UR5's wrist singularity is solvable, with
    joints 4 and 6 fast there; a feed floor above what they allow names it."""
    robot = shipped("ur5")
    home = np.array(robot.home, dtype=float)
    home[4] = -0.3
    robot = replace(robot, home=home)
    qb = home.copy()
    qb[4], qb[0] = 0.3, qb[0] + 1.0
    s, x, rot = _line_and_slerp(robot, home, qb)
    jp = solve_path(robot, s, x, rot)
    check_path(robot, jp, s, x, rot)
    assert singular_check(jp, robot, 0.5).min() > 0.1  # the default floor: 0.5 mm/s
    with pytest.raises(PathPointError, match="wrist singularity: joints 4 and 6 aligned") as info:
        singular_check(jp, robot, 0.5, settings=IKSettings(singular_feed_fraction=0.5))
    assert info.value.joints == (4, 6) and info.value.s == pytest.approx(s[info.value.index])
