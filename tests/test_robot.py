"""Robot model, D-H kinematics and robot files."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from nurbscli.errors import InputError
from nurbscli.io import load_robot, parse_robot
from nurbscli.robot import (
    TASK_ROWS,
    Joint,
    Robot,
    fk,
    jacobian,
    position_jacobian,
    rot_x,
    rot_y,
    rot_z,
    rpy_from_rotation,
    tool_positions,
    transform_from_xyz_rpy,
)

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ROOT / "configs" / "robots"
BAD = Path(__file__).resolve().parent / "data" / "bad_robots"
SHIPPED = ["ffsr4", "puma560", "ur5", "scara"]  # standard D-H
ALL_SHIPPED = SHIPPED + ["panda"]  # and the modified-D-H Panda
DEG = math.pi / 180.0


def shipped(name: str) -> Robot:
    return load_robot(ROBOTS / f"{name}.yaml")


# ---------------------------------------------------------------------------
# An independent textbook implementation: one 4x4 matrix per joint, multiplied
# in a Python loop (Spong for standard D-H, Craig for modified).


def _rz(t):
    m = np.eye(4)
    m[:3, :3] = rot_z(t)
    return m


def _rx(t):
    m = np.eye(4)
    m[:3, :3] = rot_x(t)
    return m


def _tz(d):
    m = np.eye(4)
    m[2, 3] = d
    return m


def _tx(a):
    m = np.eye(4)
    m[0, 3] = a
    return m


def textbook_fk(robot: Robot, q: np.ndarray) -> np.ndarray:
    t = robot.base.copy()
    for j, qi in zip(robot.joints, q, strict=True):
        theta = qi + j.offset if j.revolute else j.theta
        d = j.d if j.revolute else qi + j.offset
        if robot.convention == "standard":
            a_i = _rz(theta) @ _tz(d) @ _tx(j.a) @ _rx(j.alpha)
        else:
            a_i = _rx(j.alpha) @ _tx(j.a) @ _rz(theta) @ _tz(d)
        t = t @ a_i
    return t @ robot.tool


def random_q(robot: Robot, rng, count: int) -> np.ndarray:
    return rng.uniform(robot.lower, robot.upper, size=(count, robot.n))


# ---------------------------------------------------------------------------
# Published reference poses


def test_puma560_zero_pose_matches_corke():
    robot = shipped("puma560")
    t = fk(robot, np.zeros(6))
    # Corke's standard D-H Puma 560 at q = 0: x = a2 + a3, y = -d3, z = d4.
    np.testing.assert_allclose(t[:3, 3], [0.4521, -0.15005, 0.4318], atol=1e-12)
    np.testing.assert_allclose(t[:3, :3], np.eye(3), atol=1e-12)


def test_puma560_ready_pose_arm_straight_up():
    robot = shipped("puma560")
    # qr = [0, 90, -90, 0, 0, 0] deg: upper arm and forearm vertical.
    p = tool_positions(robot, np.array([0, 90, -90, 0, 0, 0]) * DEG)
    np.testing.assert_allclose(p, [0.0203, -0.15005, 0.4318 + 0.4318], atol=1e-12)


def test_ur5_zero_pose_matches_published_table():
    robot = shipped("ur5")
    t = fk(robot, np.zeros(6))
    # UR5 at q = 0 (arm stretched along -x): x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
    np.testing.assert_allclose(t[:3, 3], [-0.81725, -0.19145, 0.089159 - 0.09465], atol=1e-12)
    # all theta = 0: R = Rx(90) Rx(90) Rx(-90) = Rx(90 deg)
    np.testing.assert_allclose(t[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


# ---------------------------------------------------------------------------
# FK against the textbook implementation, both conventions, prismatic joints


@pytest.mark.parametrize("name", ALL_SHIPPED)
def test_fk_matches_textbook(name):
    robot = shipped(name)
    rng = np.random.default_rng(11)
    q = random_q(robot, rng, 50)
    got = fk(robot, q)
    want = np.stack([textbook_fk(robot, qi) for qi in q])
    np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_allclose(tool_positions(robot, q), want[:, :3, 3], atol=1e-12)


def _random_robot(rng, convention: str) -> Robot:
    joints = []
    for i in range(6):
        prismatic = i == 2
        lim = (0.0, 0.4) if prismatic else (-3.0, 3.0)
        joints.append(
            Joint(
                type="prismatic" if prismatic else "revolute",
                a=float(rng.uniform(-0.4, 0.4)),
                alpha=float(rng.uniform(-3, 3)),
                d=0.0 if prismatic else float(rng.uniform(-0.2, 0.2)),
                theta=float(rng.uniform(-3, 3)) if prismatic else 0.0,
                offset=float(rng.uniform(-0.5, 0.5)) * (0.1 if prismatic else 1.0),
                limits=lim,
            )
        )
    base = transform_from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
    tool = transform_from_xyz_rpy(rng.uniform(-0.1, 0.1, 3), rng.uniform(-3, 3, 3))
    home = np.array([0.1, 0.2, 0.2, 0.3, 0.4, 0.5])
    return Robot(
        name="random", convention=convention, joints=tuple(joints), base=base, tool=tool, home=home
    )


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_fk_random_tables_with_base_tool_offsets(convention):
    rng = np.random.default_rng(12)
    robot = _random_robot(rng, convention)
    q = random_q(robot, rng, 40)
    want = np.stack([textbook_fk(robot, qi) for qi in q])
    np.testing.assert_allclose(fk(robot, q), want, atol=1e-12)
    assert fk(robot, q[0]).shape == (4, 4)


def to_modified(robot: Robot) -> Robot:
    """The same robot in modified D-H: row i takes a_{i-1}, alpha_{i-1}; the
    last row's a, alpha move into the tool."""
    rows = list(robot.joints)
    new = []
    prev_a, prev_alpha = 0.0, 0.0
    for j in rows:
        new.append(replace(j, a=prev_a, alpha=prev_alpha))
        prev_a, prev_alpha = j.a, j.alpha
    tool = _tx(prev_a) @ _rx(prev_alpha) @ robot.tool
    return Robot(
        name=robot.name,
        convention="modified",
        joints=tuple(new),
        base=robot.base,
        tool=tool,
        home=robot.home,
    )


@pytest.mark.parametrize("name", SHIPPED)
def test_standard_and_modified_give_the_same_poses(name):
    robot = shipped(name)
    mdh = to_modified(robot)
    rng = np.random.default_rng(13)
    q = random_q(robot, rng, 30)
    np.testing.assert_allclose(fk(mdh, q), fk(robot, q), atol=1e-12)
    # and the modified table matches its own textbook product
    np.testing.assert_allclose(
        fk(mdh, q[:5]), np.stack([textbook_fk(mdh, qi) for qi in q[:5]]), atol=1e-12
    )
    # the IK sees the same tool point and Jacobian
    np.testing.assert_allclose(position_jacobian(mdh, q), position_jacobian(robot, q), atol=1e-12)


def test_modified_row_uses_previous_axis_parameters():
    # A one-link modified-DH arm: Rx(alpha0) Tx(a0) Rz(q) Tz(d).
    j = Joint(type="revolute", a=0.5, alpha=math.pi / 2, d=0.2, limits=(-3, 3))
    robot = Robot(name="m1", convention="modified", joints=(j,), home=[0.0])
    t = fk(robot, np.array([0.3]))
    np.testing.assert_allclose(t, _rx(math.pi / 2) @ _tx(0.5) @ _rz(0.3) @ _tz(0.2), atol=1e-15)


def test_prismatic_joint_variable_is_d():
    j = Joint(type="prismatic", a=0.1, alpha=0.0, theta=0.5, offset=0.05, limits=(0.0, 0.3))
    robot = Robot(name="p", convention="standard", joints=(j,), home=[0.1])
    p = tool_positions(robot, np.array([[0.0], [0.2]]))
    np.testing.assert_allclose(p[:, 2], [0.05, 0.25], atol=1e-15)
    np.testing.assert_allclose(
        p[:, :2], [[0.1 * math.cos(0.5), 0.1 * math.sin(0.5)]] * 2, atol=1e-15
    )


# ---------------------------------------------------------------------------
# Jacobians


def _vee(w):
    return np.array([w[2, 1] - w[1, 2], w[0, 2] - w[2, 0], w[1, 0] - w[0, 1]]) / 2


@pytest.mark.parametrize("name", ALL_SHIPPED)
def test_jacobian_matches_finite_differences(name):
    robot = shipped(name)
    rng = np.random.default_rng(14)
    q = random_q(robot, rng, 6)
    jac = jacobian(robot, q)
    assert jac.shape == (6, 6, robot.n)
    h = 1e-6
    for k in range(q.shape[0]):
        for j in range(robot.n):
            dq = np.zeros(robot.n)
            dq[j] = h
            tp, tm = fk(robot, q[k] + dq), fk(robot, q[k] - dq)
            lin = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
            rdot = (tp[:3, :3] - tm[:3, :3]) / (2 * h)
            ang = _vee(rdot @ fk(robot, q[k])[:3, :3].T)
            np.testing.assert_allclose(jac[k, :3, j], lin, atol=1e-8)
            np.testing.assert_allclose(jac[k, 3:, j], ang, atol=1e-8)
    np.testing.assert_allclose(position_jacobian(robot, q), jac[:, :3], atol=0)


def test_chain_hessian_matches_finite_differences():
    """The exact curvature the IK's Newton uses: d2p/dqa dqb = z_a x J_b (a <= b)."""
    from nurbscli.robot.ik import Criterion, chain_hessian, jacobian_array
    from nurbscli.robot.kinematics import chain

    for name in ALL_SHIPPED:
        robot = shipped(name)
        rng = np.random.default_rng(15)
        q = random_q(robot, rng, 3)
        lam = rng.standard_normal((3, 3))
        qc = q.T.copy()
        ch = chain(robot, qc, full=False)
        jac = jacobian_array(robot, ch, 3)
        zero = np.zeros((robot.n, 3))
        h = chain_hessian(robot, ch.axes, jac, zero, lam)
        eps = 1e-6
        for a in range(robot.n):
            dq = np.zeros(robot.n)
            dq[a] = eps
            jp, jm = position_jacobian(robot, q + dq), position_jacobian(robot, q - dq)
            # d/dq_a of lam . J_b, for every b
            fd = np.einsum("kc,kcb->kb", lam.T, (jp - jm) / (2 * eps))
            np.testing.assert_allclose(h[a].T, fd, atol=1e-7, err_msg=f"{name} joint {a + 1}")
        assert Criterion.of(robot).r.shape == (robot.n,)


# ---------------------------------------------------------------------------
# Transforms


def test_rpy_is_urdf_zyx():
    rng = np.random.default_rng(16)
    for _ in range(20):
        rpy = rng.uniform([-3, -1.5, -3], [3, 1.5, 3])
        t = transform_from_xyz_rpy([1, 2, 3], rpy)
        np.testing.assert_allclose(
            t[:3, :3], rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0]), atol=1e-15
        )
        np.testing.assert_allclose(rpy_from_rotation(t[:3, :3]), rpy, atol=1e-12)
        np.testing.assert_allclose(t[:3, 3], [1, 2, 3])


def test_base_and_tool_from_file_apply(tmp_path):
    f = tmp_path / "r.yaml"
    f.write_text(
        "convention: standard\n"
        "joints:\n  - {type: revolute, a: 1, alpha: 0, d: 0, limits: [-3, 3]}\n"
        "base: {xyz: [0, 0, 500mm], rpy: [0, 0, 90deg]}\n"
        "tool: {xyz: [100mm, 0, 0]}\n"
        "home: [0]\n"
    )
    robot = load_robot(f)
    assert robot.name == "r"
    # base yaw 90 deg turns the link from +x to +y; tool adds 0.1 m along it
    np.testing.assert_allclose(tool_positions(robot, np.zeros(1)), [0, 1.1, 0.5], atol=1e-15)


# ---------------------------------------------------------------------------
# The dataclasses


def test_robot_is_frozen_and_validated():
    robot = shipped("ffsr4")
    with pytest.raises(AttributeError):
        robot.name = "x"  # type: ignore[misc]
    with pytest.raises(ValueError):
        robot.home[0] = 1.0  # read-only array
    j = robot.joints[0]
    with pytest.raises(InputError, match="reversed"):
        replace(j, limits=(1.0, -1.0))
    with pytest.raises(InputError, match="type"):
        replace(j, type="ball")
    with pytest.raises(InputError, match="vmax"):
        replace(j, vmax=-1.0)
    with pytest.raises(InputError, match="home of joint 2"):
        Robot(name="r", convention="standard", joints=robot.joints, home=[0.0, 10.0, 0.0, 0.0])
    with pytest.raises(InputError, match="home has 2 values"):
        Robot(name="r", convention="standard", joints=robot.joints, home=[0.0, 0.0])
    with pytest.raises(InputError, match="convention"):
        Robot(name="r", convention="dh", joints=robot.joints, home=robot.home)
    with pytest.raises(InputError, match="no joints"):
        Robot(name="r", convention="standard", joints=(), home=[])
    skew = np.eye(4)
    skew[0, 1] = 0.1
    with pytest.raises(InputError, match="rigid"):
        Robot(name="r", convention="standard", joints=robot.joints, home=robot.home, tool=skew)
    with pytest.raises(InputError, match="columns"):
        fk(robot, np.zeros((3, 5)))


def test_vectors_of_limits():
    robot = shipped("scara")
    assert robot.revolute.tolist() == [True, True, False, True]
    np.testing.assert_allclose(robot.lower, [-150 * DEG, -145 * DEG, 0.0, -360 * DEG])
    np.testing.assert_allclose(robot.vmax, [300 * DEG, 400 * DEG, 1.0, 600 * DEG])
    no_v = Robot(
        name="v",
        convention="standard",
        joints=(Joint(type="revolute", a=1, alpha=0, limits=(-1, 1)),),
        home=[0.0],
    )
    assert no_v.vmax.tolist() == [math.inf] and no_v.amax.tolist() == [math.inf]


# ---------------------------------------------------------------------------
# Robot files


@pytest.mark.parametrize("name", ALL_SHIPPED)
def test_shipped_robots_load_with_limits_and_regular_home(name):
    robot = shipped(name)
    assert robot.name == name
    assert np.all(np.isfinite(robot.vmax)) and np.all(np.isfinite(robot.amax))
    assert np.all(robot.lower < robot.home) and np.all(robot.home < robot.upper)
    sv = np.linalg.svd(position_jacobian(robot, robot.home), compute_uv=False)
    assert sv[-1] > 0.05 * robot.reach_bound  # home is far from singular


def test_scara_has_a_prismatic_joint():
    assert "prismatic" in [j.type for j in shipped("scara").joints]


BAD_FILES = sorted(BAD.glob("*.yaml"))


def test_bad_robot_corpus_is_large_enough():
    assert len(BAD_FILES) >= 9


@pytest.mark.parametrize("path", BAD_FILES, ids=lambda p: p.stem)
def test_bad_robot_files_are_input_errors_naming_file_joint_field(path):
    expect = path.read_text().splitlines()[0].removeprefix("# expect:").strip()
    with pytest.raises(InputError) as info:
        load_robot(path)
    msg = str(info.value)
    assert str(path) in msg
    assert expect in msg
    assert info.value.exit_code == 2
    assert "\n" not in msg


def test_missing_file_and_directory_name_the_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(InputError, match="nope.yaml"):
        load_robot(missing)
    with pytest.raises(InputError, match="directory"):
        load_robot(tmp_path)


def test_unknown_keys_warn_and_go_on(tmp_path, capsys):
    f = tmp_path / "w.yaml"
    f.write_text(
        "convention: standard\ncolour: red\n"
        "joints:\n  - {type: revolute, a: 1, alpha: 0, d: 0, limits: [-3, 3], stiffness: 9}\n"
        "tool: {xyz: [0, 0, 0], scale: 2}\n"
        "home: [0]\n"
    )
    robot = load_robot(f)
    text = capsys.readouterr().err
    assert all(line.startswith("warning: ") for line in text.strip().splitlines())
    assert robot.n == 1
    for key in ("colour", "stiffness", "scale"):
        assert key in text
    assert "joint 1" in text


def test_parse_robot_units_and_defaults():
    doc = {
        "convention": "modified",
        "joints": [
            {
                "type": "revolute",
                "a": "10cm",
                "alpha": "-90deg",
                "d": 0,
                "limits": ["-90deg", "1.5rad"],
                "vmax": "60deg/s",
            },
            {
                "type": "prismatic",
                "a": 0,
                "alpha": 0,
                "theta": "30deg",
                "limits": ["0mm", "250mm"],
                "vmax": "0.5m/s",
                "amax": "2m/s^2",
            },
        ],
        "home": ["10deg", "100mm"],
    }
    robot = parse_robot(doc, "doc.yaml", default_name="doc")
    j1, j2 = robot.joints
    assert robot.name == "doc" and robot.convention == "modified"
    assert j1.a == pytest.approx(0.1) and j1.alpha == pytest.approx(-math.pi / 2)
    assert j1.limits == pytest.approx((-math.pi / 2, 1.5)) and j1.vmax == pytest.approx(math.pi / 3)
    assert j1.offset == 0.0 and j1.amax is None
    assert j2.theta == pytest.approx(math.pi / 6) and j2.limits == pytest.approx((0.0, 0.25))
    assert (j2.vmax, j2.amax) == pytest.approx((0.5, 2.0))
    np.testing.assert_allclose(robot.home, [10 * DEG, 0.1])
    np.testing.assert_allclose(robot.base, np.eye(4))


ONE_JOINT = (
    "convention: standard\njoints:\n  - {type: revolute, a: 1, alpha: 0, d: 0, limits: [-3, 3]}\n"
)
SIX_JOINTS = (
    "convention: standard\njoints:\n"
    + "  - {type: revolute, a: 0.2, alpha: 90deg, d: 0.1, limits: [-3, 3]}\n" * 6
)


@pytest.mark.parametrize(
    "task, rows",
    [
        ("[x, y, z]", 3),
        ("[x, y, z, yaw]", 4),
        ("[x, y, z, pitch]", 4),
        ("[x, y, z, axis]", 5),
        ("[x, y, z, roll, pitch, yaw]", 6),
    ],
)
def test_task_key_is_parsed_and_stored(tmp_path, task, rows):
    f = tmp_path / "r.yaml"
    f.write_text(SIX_JOINTS + "home: [0, 0, 0, 0, 0, 0]\n" + f"task: {task}\n")
    robot = load_robot(f)
    assert robot.task == tuple(task.strip("[]").split(", "))
    assert TASK_ROWS[robot.task] == rows


def test_task_defaults_to_position_below_six_joints_and_pose_from_six():
    assert replace(shipped("ffsr4"), task=None).task == ("x", "y", "z")
    assert replace(shipped("scara"), task=None).task == ("x", "y", "z")
    assert shipped("ur5").task == ("x", "y", "z", "roll", "pitch", "yaw")
    assert shipped("puma560").task == ("x", "y", "z", "roll", "pitch", "yaw")
    assert load_robot(ROBOTS / "panda.yaml").task == ("x", "y", "z", "roll", "pitch", "yaw")


@pytest.mark.parametrize(
    "task, match",
    [
        ("[x, y, z, spin]", "field 'task'.*unknown"),
        ("[z, y, x]", "field 'task'.*unknown"),
        ("xyz", "field 'task'.*unknown"),
        ("[x, y, z, 5]", "field 'task'.*unknown"),
        ("[x, y, z, yaw]", "field 'task' \\[x, y, z, yaw\\] has 4 constraints for 1 joints"),
    ],
)
def test_bad_task_is_an_input_error_naming_the_key(tmp_path, task, match):
    f = tmp_path / "r.yaml"
    f.write_text(ONE_JOINT + f"home: [0]\ntask: {task}\n")
    with pytest.raises(InputError, match=match) as info:
        load_robot(f)
    assert info.value.exit_code == 2 and str(f) in str(info.value)
    with pytest.raises(InputError, match="task"):
        replace(shipped("ffsr4"), task=("x", "y", "z", "roll", "pitch", "yaw"))


def test_joint_names_are_parsed_with_q_defaults(tmp_path):
    assert load_robot(ROBOTS / "panda.yaml").joint_names == tuple(
        f"panda_joint{i}" for i in range(1, 8)
    )
    assert shipped("ffsr4").joint_names == ("q1", "q2", "q3", "q4")
    f = tmp_path / "r.yaml"
    two = "  - {type: revolute, a: 1, alpha: 0, d: 0, limits: [-3, 3], name: elbow}\n"
    f.write_text("convention: standard\njoints:\n" + two * 2 + "home: [0, 0]\n")
    with pytest.raises(InputError, match="'elbow' is given twice"):
        load_robot(f)
    f.write_text(ONE_JOINT.replace("[-3, 3]}", "[-3, 3], name: 7}") + "home: [0]\n")
    with pytest.raises(InputError, match="joint 1: field 'name'"):
        load_robot(f)


def test_robot_show_prints_table_limits_home_and_reach(run_nurbs):
    code, out, err = run_nurbs(["robot", "show", ROBOTS / "scara.yaml"])
    assert code == 0, err
    assert "prismatic" in out and "[0, 300] mm" in out and "[-150, 150] deg" in out
    assert "1000 mm/s" in out and "300 deg/s" in out
    assert "pose at home" in out and "reach: ~" in out
    assert "xyz [30.000, 0.000, 80.000] mm" in out  # the tool
    code, out, err = run_nurbs(["robot", "show", BAD / "unknown_type.yaml"])
    assert code == 2 and out == "" and err.startswith("error: ") and len(err.splitlines()) == 1


def test_shipped_tasks_names_and_jerk_limits():
    """ffsr4 controls its pitch, the SCARA its yaw; the UR5 has UR's joint
    names, the Panda Franka's names and jerk limits (rad/s^3)."""
    assert shipped("ffsr4").task == ("x", "y", "z", "pitch")
    assert shipped("scara").task == ("x", "y", "z", "yaw")
    assert shipped("ur5").joint_names == (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
    assert shipped("ffsr4").joint_names == ("q1", "q2", "q3", "q4")
    panda = load_robot(ROBOTS / "panda.yaml")
    assert panda.jmax.tolist() == [7500, 3750, 5000, 6250, 7500, 10000, 10000]
    assert np.all(np.isinf(shipped("ur5").jmax))


@pytest.mark.parametrize(
    "jmax, expected",
    [("5000deg/s^3", 5000 * math.pi / 180), (12.5, 12.5), ("2m/s^3", None)],
)
def test_joint_jmax_is_parsed_in_its_units(tmp_path, jmax, expected):
    f = tmp_path / "r.yaml"
    f.write_text(
        "convention: standard\njoints:\n"
        f"  - {{type: revolute, a: 0.3, alpha: 0, d: 0, limits: [-1, 1], jmax: {jmax}}}\n"
        "home: [0]\n"
    )
    if expected is None:
        with pytest.raises(InputError, match="joint 1: field 'jmax'"):
            load_robot(f)
        return
    assert load_robot(f).joints[0].jmax == pytest.approx(expected, rel=1e-15)
