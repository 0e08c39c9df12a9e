"""Inverse kinematics along a path: accuracy, optimality, smoothness, errors."""

from __future__ import annotations

import importlib
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nurbscli.errors import InfeasibleError, InputError
from nurbscli.io import load_robot
from nurbscli.robot.ik import (
    Criterion,
    IKSettings,
    JointPath,
    feed_limit_from_joints,
    joints_at,
    singular_check,
    solve_path,
)
from nurbscli.robot.kinematics import position_jacobian, tool_positions

DEFAULTS = IKSettings()
IK_POSITION_TOL = DEFAULTS.position_tol
IK_OPTIMALITY_TOL = DEFAULTS.optimality_tol
SINGULAR_FEED_FRACTION = DEFAULTS.singular_feed_fraction
ROBOTS = Path(__file__).resolve().parents[1] / "configs" / "robots"
SHIPPED = ["ffsr4", "puma560", "ur5", "scara"]
_CACHE: dict = {}


def shipped(name: str):
    if name not in _CACHE:
        _CACHE[name] = load_robot(ROBOTS / f"{name}.yaml")
    return _CACHE[name]


def wiggle(robot, s, rng, amp=0.04, offset=(0.0, 0.0, 0.0)):
    """A smooth analytic path x(s) near the home pose (s is its parameter,
    |dx/ds| ~ 1, so a grid in s is ~1 mm apart in space at 1e-3)."""
    p0 = tool_positions(robot, robot.home) + np.asarray(offset)
    w = rng.uniform(8.0, 16.0, 3)
    ph = rng.uniform(0, 2 * np.pi, 3)
    a = amp * rng.uniform(0.5, 1.0, 3)

    def x(t):
        t = np.asarray(t, dtype=float)
        return p0 + np.stack(
            [a[k] * (np.sin(w[k] * t + ph[k]) - np.sin(ph[k])) for k in range(3)], axis=-1
        )

    return x


def joint_wiggle(robot, rng, amp=0.04):
    """x(s) = FK(q(s)) for a smooth wiggle q(s) of every joint about home, kept
    inside the joint limits: a path the robot can follow (|dx/ds| ~ 1)."""
    revolute = np.array([j.type == "revolute" for j in robot.joints])
    # amp is metres of tool motion: about amp/0.6 m of arm for a revolute joint
    a = np.where(revolute, amp / 0.6, amp) * rng.uniform(0.5, 1.0, robot.n)
    room = np.minimum(robot.home - robot.lower, robot.upper - robot.home)
    a = np.minimum(a, 0.4 * room)  # |sin - sin| <= 2: stays 20 % inside the limits
    w = rng.uniform(8.0, 16.0, robot.n)
    ph = rng.uniform(0, 2 * np.pi, robot.n)

    def x(t):
        t = np.asarray(t, dtype=float)
        q = robot.home + a * (np.sin(np.multiply.outer(t, w) + ph) - np.sin(ph))
        return tool_positions(robot, np.atleast_2d(q)).reshape(np.shape(t) + (3,))

    return x


def kkt_residuals(robot, q, x):
    """Independent optimality check: the criterion's gradient by central
    differences of Criterion.value, the multiplier by least squares with the
    public position Jacobian. Returns (position residual, normalized projected
    gradient) per point."""
    crit = Criterion.of(robot)
    h = 1e-7 * crit.r
    grad = np.empty_like(q)
    for j in range(robot.n):
        dq = np.zeros(robot.n)
        dq[j] = h[j]
        grad[:, j] = (crit.value(q + dq) - crit.value(q - dq)) / (2 * h[j])
    jac = position_jacobian(robot, q)  # (N, 3, n)
    lam = -np.linalg.solve(jac @ np.transpose(jac, (0, 2, 1)), jac @ grad[:, :, None])
    proj = grad + (np.transpose(jac, (0, 2, 1)) @ lam)[:, :, 0]
    pos = np.linalg.norm(tool_positions(robot, q) - x, axis=1)
    return pos, np.max(np.abs(proj) * crit.r, axis=1)


# ---------------------------------------------------------------------------
# The criterion and the start


def test_optimum_at_home_pose_is_home_and_start_distance():
    robot = shipped("ur5")
    rng = np.random.default_rng(101)
    x = wiggle(robot, None, rng)
    s = np.linspace(0, 0.2, 201)
    jp = solve_path(robot, s, x(s))
    assert jp.start_distance == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(jp.q[0], robot.home, atol=1e-12)
    moved = x(s) + np.array([0.05, -0.03, 0.02])
    jp2 = solve_path(robot, s, moved)
    assert jp2.start_distance == pytest.approx(np.linalg.norm([0.05, -0.03, 0.02]), rel=1e-12)
    pos, opt = kkt_residuals(robot, jp2.q[:1], moved[:1])
    assert pos[0] <= IK_POSITION_TOL and opt[0] < 1e-6


def test_each_point_is_a_local_minimum_of_the_criterion():
    """Perturb the joints inside the constraint (null-space move, re-projected
    onto p(q) = x by Gauss-Newton): the criterion never decreases."""
    robot = shipped("ffsr4")
    rng = np.random.default_rng(102)
    x = wiggle(robot, None, rng, amp=0.08)
    s = np.linspace(0, 0.3, 301)
    jp = solve_path(robot, s, x(s))
    crit = Criterion.of(robot)
    for i in (0, 100, 250):
        q0, target = jp.q[i], x(s[i])
        f0 = crit.value(q0)[0]
        for _ in range(6):
            jac = position_jacobian(robot, q0)
            null = np.linalg.svd(jac)[2][3:].T  # (n, n-3)
            q = q0 + 1e-3 * null @ rng.standard_normal(null.shape[1])
            for _ in range(20):
                e = target - tool_positions(robot, q)
                q = q + np.linalg.pinv(position_jacobian(robot, q)) @ e
            assert np.linalg.norm(tool_positions(robot, q) - target) < 1e-13
            assert crit.value(q)[0] >= f0 - 1e-13


# ---------------------------------------------------------------------------
# Round trips, limits and continuity on every shipped robot


@pytest.mark.parametrize("name", SHIPPED)
def test_round_trip_on_random_reachable_path(name):
    robot = shipped(name)
    rng = np.random.default_rng(103 + SHIPPED.index(name))
    x = wiggle(robot, None, rng, offset=(0.01, -0.01, 0.01))
    s = np.linspace(0.0, 0.6, 601)
    jp = solve_path(robot, s, x(s))
    assert jp.q.shape == jp.q_s.shape == jp.q_ss.shape == (601, robot.n)
    pos, opt = kkt_residuals(robot, jp.q, x(s))
    assert pos.max() <= IK_POSITION_TOL and jp.residual <= IK_POSITION_TOL
    assert opt.max() < 1e-6  # finite-difference gradient: ~1e-9 noise
    assert jp.optimality <= IK_OPTIMALITY_TOL
    assert np.all(jp.q > robot.lower) and np.all(jp.q < robot.upper)
    # setpoints between the grid points
    sk = np.sort(rng.uniform(0.0, 0.6, 500))
    qk, res = joints_at(robot, jp, sk, x(sk))
    assert qk.shape == (500, robot.n)
    assert res <= IK_POSITION_TOL
    assert np.max(np.linalg.norm(tool_positions(robot, qk) - x(sk), axis=1)) <= IK_POSITION_TOL
    assert kkt_residuals(robot, qk, x(sk))[1].max() < 1e-6
    assert np.all(qk > robot.lower) and np.all(qk < robot.upper)
    # on the same optimum as the grid: interpolation from it is within O(h^4)
    near = np.array([np.interp(sk, s, jp.q[:, j]) for j in range(robot.n)]).T
    assert np.max(np.abs(qk - near)) < 1e-5


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(SHIPPED),
    seed=st.integers(0, 2**31 - 1),
    amp=st.floats(0.01, 0.06),
    length=st.floats(0.05, 0.5),
)
def test_property_continuous_within_limits_and_exact(name, seed, amp, length):
    robot = shipped(name)
    rng = np.random.default_rng(seed)
    # a Cartesian wiggle can leave the workspace (hypothesis found a SCARA
    # path 0.14 mm beyond its reach); the image of a joint-space wiggle that
    # stays inside the limits is reachable continuously from home
    x = joint_wiggle(robot, rng, amp=amp)
    s = np.linspace(0.0, length, int(length * 1000) + 1)
    jp = solve_path(robot, s, x(s))
    assert np.all(jp.q > robot.lower) and np.all(jp.q < robot.upper)
    assert np.max(np.linalg.norm(tool_positions(robot, jp.q) - x(s), axis=1)) <= IK_POSITION_TOL
    # continuity: every step is what q_s predicts (no branch flip, no 2 pi jump)
    dq = np.diff(jp.q, axis=0)
    pred = 0.5 * (jp.q_s[1:] + jp.q_s[:-1]) * np.diff(s)[:, None]
    assert np.max(np.abs(dq - pred)) < 1e-5


def test_long_path_lanes_agree_with_one_sequential_lane():
    """Several lanes swept side by side give the continuation of one lane."""
    robot = shipped("ur5")
    rng = np.random.default_rng(104)
    x = wiggle(robot, None, rng, amp=0.1)
    s = np.linspace(0.0, 2.4, 2401)  # 300 skeleton steps -> 19 lanes
    multi = solve_path(robot, s, x(s))
    single = solve_path(robot, s, x(s), settings=IKSettings(single_lane_steps=10**6))
    np.testing.assert_allclose(multi.q, single.q, atol=1e-10)
    np.testing.assert_allclose(multi.q_s, single.q_s, atol=1e-7)


def test_lanes_without_a_start_are_filled_by_the_chain(monkeypatch):
    """Lane starts that the continuation from home could not provide (or
    that land elsewhere) are re-swept from their predecessor's end."""
    robot = shipped("puma560")
    rng = np.random.default_rng(105)
    x = wiggle(robot, None, rng, amp=0.08)
    s = np.linspace(0.0, 1.6, 1601)
    reference = solve_path(robot, s, x(s))
    # fault injection into the internal step that provides the lane starts
    steps = importlib.import_module("nurbscli.robot.ik.path")
    original = steps.from_home

    def broken(pb, qh, lh, xh, goals, levels=None):
        qs, ls, ok, fail, targets, iters = original(pb, qh, lh, xh, goals, levels)
        ok = ok.copy()
        ok[3:7] = False  # four lanes in a row without a start
        qs = qs.copy()
        qs[-1][:, 9] += 0.2  # and one with a wrong start
        return qs, ls, ok, fail, targets, iters

    monkeypatch.setattr(steps, "from_home", broken)
    repaired = solve_path(robot, s, x(s))
    np.testing.assert_allclose(repaired.q, reference.q, atol=1e-10)


# ---------------------------------------------------------------------------
# Smoothness and derivatives


def test_joint_path_is_smooth_not_iteration_noise():
    """At 2 ms a joint noise of 1 urad is 0.25 rad/s^2; the fourth differences
    of q on a 0.5 mm grid must be the smooth h^4 q'''' (~1e-12), not noise."""
    robot = shipped("ur5")
    rng = np.random.default_rng(106)
    x = wiggle(robot, None, rng, amp=0.05)
    h = 5e-4
    s = np.arange(0, 0.3 + h / 2, h)
    jp = solve_path(robot, s, x(s))
    d4 = np.diff(jp.q, 4, axis=0)
    d5 = np.diff(jp.q, 5, axis=0)
    # the fourth derivative from differences on a 4x coarser grid (noise /256)
    q4 = np.max(np.abs(np.diff(jp.q[::4], 4, axis=0))) / (4 * h) ** 4
    assert np.max(np.abs(d4)) <= 1.2 * h**4 * q4
    # smooth fifth differences are h^5 q^(5) ~ 3e-12 here; noise e would show
    # as ~16-32 e, so this bounds the noise below ~1e-12 rad
    assert np.max(np.abs(d5)) < 2e-11
    # second differences agree with the smooth q_ss
    d2 = np.diff(jp.q, 2, axis=0) / h**2
    assert np.max(np.abs(d2 - jp.q_ss[1:-1])) < 1e-3 * max(1.0, np.abs(jp.q_ss).max())
    # setpoints at a 2 ms period along the path at 0.25 m/s: no jitter either
    sk = np.arange(0, 0.3, 0.25 * 0.002)
    qk, _ = joints_at(robot, jp, sk, x(sk))
    acc = np.diff(qk, 2, axis=0) / 0.002**2
    smooth = jp.q_ss[np.searchsorted(s, sk[1:-1])] * 0.25**2
    assert np.max(np.abs(acc - smooth)) < 0.02


def test_q_s_and_q_ss_match_finite_differences():
    robot = shipped("scara")
    rng = np.random.default_rng(107)
    x = wiggle(robot, None, rng, amp=0.05)
    h = 1e-3
    s = np.arange(0, 0.4 + h / 2, h)
    jp = solve_path(robot, s, x(s))
    q = jp.q
    fd1 = (8 * (q[3:-1] - q[1:-3]) - (q[4:] - q[:-4])) / (12 * h)
    fd2 = (-q[4:] + 16 * q[3:-1] - 30 * q[2:-2] + 16 * q[1:-3] - q[:-4]) / (12 * h * h)
    scale1, scale2 = np.abs(fd1).max(), np.abs(fd2).max()
    assert np.max(np.abs(jp.q_s[2:-2] - fd1)) < 1e-6 * scale1
    assert np.max(np.abs(jp.q_ss[2:-2] - fd2)) < 1e-4 * scale2
    # and against an independent solve at s +- 1e-5 (the sensitivity is exact
    # at every point, including the ends)
    for i in (0, 150, len(s) - 1):
        e = 1e-5
        pair = solve_path(robot, np.array([s[i] - e, s[i] + e]), x(np.array([s[i] - e, s[i] + e])))
        np.testing.assert_allclose(jp.q_s[i], (pair.q[1] - pair.q[0]) / (2 * e), atol=1e-6 * scale1)


# ---------------------------------------------------------------------------
# Joint limits


def test_joint_kept_inside_limit_and_beyond_it_is_infeasible():
    robot = shipped("scara")
    home = tool_positions(robot, robot.home)
    # z = 0.27 m - q3 on this SCARA: going down to z = -0.02 needs q3 = 0.29 m
    # (inside the 0.3 m limit, in the barrier's margin).
    s = np.linspace(0, 0.19, 191)
    down = home + np.outer(s, [0.0, 0.0, -1.0])
    jp = solve_path(robot, s, down)
    assert np.all(jp.q[:, 2] < 0.3) and jp.q[-1, 2] == pytest.approx(0.29, abs=1e-9)
    # 20 mm further the quill would need q3 = 0.31 m: out of reach within limits
    s2 = np.linspace(0, 0.21, 211)
    deeper = home + np.outer(s2, [0.0, 0.0, -1.0])
    with pytest.raises(InfeasibleError) as info:
        solve_path(robot, s2, deeper)
    msg = str(info.value)
    i = info.value.index  # (the message names no grid index: the caller names a waypoint)
    assert not re.search(r"point \d", msg)
    miss = float(re.search(r"missed by ([0-9.]+) mm", msg).group(1))
    # limits are strict (the barrier is infinite on them): q3 = 0.3 m itself fails
    first_beyond = int(np.argmax(0.27 - deeper[:, 2] >= 0.3 - 1e-12))
    assert i == first_beyond
    assert miss == pytest.approx(max(0.0, 1e3 * (0.27 - deeper[i, 2] - 0.3)), abs=2e-3)
    assert "joint 3 at its limit" in msg
    assert info.value.exit_code == 1


# ---------------------------------------------------------------------------
# Unreachable and singular paths


def test_out_of_reach_names_first_point_and_miss_distance():
    robot = shipped("ffsr4")
    shoulder = np.array([0.0, 0.0, 0.25])
    u = np.array([math.cos(0.3), 0.0, math.sin(0.3)])
    # from 0.6 m to 1.2 m from the shoulder; the arm reaches 1.05 m
    s = np.linspace(0.0, 0.6, 601)
    xs = shoulder + np.outer(0.6 + s, u)
    with pytest.raises(InfeasibleError) as info:
        solve_path(robot, s, xs)
    msg = str(info.value)
    i = info.value.index  # (the message names no grid index: the caller names a waypoint)
    assert not re.search(r"point \d", msg)
    miss = float(re.search(r"missed by ([0-9.]+) mm", msg).group(1))
    dist = np.linalg.norm(xs - shoulder, axis=1)
    # at exactly full stretch (point 450) the arm is singular: that point fails
    first = int(np.argmax(dist >= 1.05 - 1e-12))
    assert i == first
    assert miss == pytest.approx(max(0.0, 1e3 * (dist[i] - 1.05)), abs=1e-3)
    assert f"s = {s[i]:.6g} m" in msg and "mm)" in msg
    assert ("out of reach" in msg) or ("singular" in msg)
    # a point clearly beyond the reach is out of reach by its distance
    with pytest.raises(
        InfeasibleError, match=r"^the path point \(s = 0\.05 m, .*out of reach: missed by 0\.500 mm"
    ) as far:
        solve_path(robot, s[:101], shoulder + np.outer(1.0005 + s[:101], u))
    assert far.value.index == 50 and far.value.kind == "out_of_reach"


def test_start_out_of_reach_is_reported_at_point_zero():
    robot = shipped("ffsr4")
    s = np.linspace(0.0, 0.01, 11)
    xs = np.array([2.0, 0.0, 0.25]) + np.outer(s, [0.0, 1.0, 0.0])
    with pytest.raises(
        InfeasibleError, match=r"path point \(s = 0 m, .*missed by 950\.000 mm.*approach"
    ):
        solve_path(robot, s, xs)


def test_line_through_the_base_axis_is_singular():
    robot = shipped("ffsr4")
    for th_deg, count in ((30.0, 201), (0.0, 201), (60.0, 193)):
        th = math.radians(th_deg)
        t = np.linspace(0.1, -0.1, count)  # t = 0, on the axis, is the middle point
        xs = np.stack([t * math.cos(th), t * math.sin(th), np.full_like(t, 0.6)], axis=1)
        s = np.abs(t - t[0])
        with pytest.raises(InfeasibleError, match="singular") as info:
            solve_path(robot, s, xs)
        i = info.value.index
        assert i == count // 2
        assert info.value.exit_code == 1


def test_stretched_arm_feed_collapse_is_singular():
    robot = shipped("ffsr4")
    shoulder = np.array([0.0, 0.0, 0.25])
    u = np.array([math.cos(0.2), 0.0, math.sin(0.2)])
    end = 1.05 - 1e-7  # 0.1 um short of full stretch
    s = np.linspace(0.0, 0.3, 301)
    xs = shoulder + np.outer(end - 0.3 + s, u)
    jp = solve_path(robot, s, xs)
    feed = feed_limit_from_joints(jp, robot.vmax)
    assert feed.shape == (301,) and feed[0] > 0.1
    assert feed[-1] < SINGULAR_FEED_FRACTION * 0.5
    with pytest.raises(InfeasibleError, match="singular") as info:
        singular_check(jp, robot, 0.5)
    i = info.value.index
    assert i > 290
    # a relaxed job (slower feed limit of the path) passes and gets the feeds
    ok = singular_check(solve_path(robot, s[:200], xs[:200]), robot, 0.5)
    assert np.all(ok > SINGULAR_FEED_FRACTION * 0.5)


def test_feed_limit_without_vmax_is_infinite():
    robot = shipped("ur5")
    rng = np.random.default_rng(108)
    x = wiggle(robot, None, rng)
    s = np.linspace(0, 0.1, 101)
    jp = solve_path(robot, s, x(s))
    v = np.full(robot.n, np.inf)
    assert np.all(np.isinf(feed_limit_from_joints(jp, v)))
    v[1] = 1.0
    np.testing.assert_allclose(feed_limit_from_joints(jp, v), 1.0 / np.abs(jp.q_s[:, 1]))
    with pytest.raises(InputError):
        feed_limit_from_joints(jp, np.ones(3))
    with pytest.raises(InputError):
        singular_check(jp, robot, -1.0)


# ---------------------------------------------------------------------------
# Input errors


def test_bad_inputs_are_input_errors():
    robot = shipped("ffsr4")
    s = np.linspace(0, 0.01, 11)
    x = np.tile(tool_positions(robot, robot.home), (11, 1))
    with pytest.raises(InputError, match="shape"):
        solve_path(robot, s, x[:, :2])
    with pytest.raises(InputError, match="increasing"):
        solve_path(robot, s[::-1], x)
    jp = solve_path(robot, s, x + np.outer(s, [0, 1, 0]))
    with pytest.raises(InputError, match="outside the path"):
        joints_at(robot, jp, np.array([0.5]), x[:1])
    with pytest.raises(InfeasibleError, match="setpoint 0"):
        joints_at(robot, jp, np.array([0.005]), x[:1] + 0.2)
    assert joints_at(robot, jp, np.zeros(0), np.zeros((0, 3)))[0].shape == (0, 4)
    with pytest.raises(InputError):
        JointPath(
            s=s,
            q=np.zeros((3, 4)),
            q_s=np.zeros((3, 4)),
            q_ss=np.zeros((3, 4)),
            residual=0.0,
            iterations=0,
            start_distance=0.0,
        )
