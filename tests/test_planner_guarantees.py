"""The planner's promises on the geometry taught programs have (the issue's own cases).

All in mm with --units mm, tol 2 um, vmax 500 mm/s: a vertical line down and
back up (a cusp of the fit), the same 1 um and 0.1 mm off the line, a
joint-limited Puma 560 path, and the paper scheduler with a robot.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from interp_helpers import SLACK, T

from nurbscli.curve import fit_waypoints
from nurbscli.io import load_robot, read_setpoints
from nurbscli.job import interpolate
from nurbscli.plan import Limits
from nurbscli.robot import tool_positions

ROOT = Path(__file__).resolve().parent.parent
LINE = "x,y,z\n450,0,220\n450,0,180\n{x3},0,160\n450,0,200\n"


@pytest.fixture
def line(tmp_path, run_nurbs):
    def make(x3="450", *options):
        src = tmp_path / f"line_{x3}.csv"
        src.write_text(LINE.format(x3=x3))
        curve = tmp_path / f"line_{x3}.yaml"
        code, _, err = run_nurbs(["fit", src, "--units", "mm", "-o", curve])
        assert code == 0, err
        out, summary = tmp_path / "sp.csv", tmp_path / "sp.json"
        code, _, err = run_nurbs(["interpolate", curve, *options, "-o", out, "--summary", summary])
        return code, err, out, summary

    return make


def test_the_reversal_keeps_amax_on_the_samples(line):
    code, err, out, summary = line("450", "--amax", "5m/s^2")
    assert code == 0, err
    cols, meta = read_setpoints(str(out))
    doc = json.loads(summary.read_text())
    xyz = np.column_stack([cols["x"], cols["y"], cols["z"]])
    fd_a = np.linalg.norm(np.diff(xyz, 2, axis=0), axis=1) / T**2
    assert fd_a.max() <= SLACK * 5.0  # was 478 m/s^2
    # the CSV's positions are rounded to 1e-11 m: 2.5e-6 m/s^2 at 2 ms
    assert doc["max_accel"] >= fd_a.max() - 1e-5
    assert doc["fd_accel_max"] == pytest.approx(fd_a.max(), abs=1e-5)
    assert doc["feed_fluctuation"] <= 1e-6  # was 1.7e-2
    assert doc["interior_stops"] == 1 and meta["stops"]
    t_stop, u_stop = meta["stops"][0]
    k = int(np.flatnonzero(np.isclose(cols["t"], t_stop))[0])
    assert cols["feed"][k] == 0.0 and cols["u"][k] == pytest.approx(u_stop, abs=0)
    # the turn is where the motion reverses: the lowest point of the run
    assert cols["z"][k] == cols["z"].min()


def test_the_chord_error_column_measures_against_the_segment():
    """A step across a reversal: its chord's line holds the whole arc, the segment does not."""
    from nurbscli.curve import chord_errors

    fit = fit_waypoints(
        np.array([[450, 0, 220], [450, 0, 180], [450, 0, 160], [450, 0, 200]]) * 1e-3
    )
    u = np.array([0.55, 0.72])  # on both sides of the turn at u ~ 0.638
    pts = fit.curve(u)
    dense = fit.curve(np.linspace(u[0], u[1], 2001))
    lowest = dense[:, 2].min()
    overshoot = min(pts[0, 2], pts[1, 2]) - lowest  # how far the arc runs past the chord's end
    assert overshoot > 1e-4
    assert chord_errors(fit.curve, u)[1] == pytest.approx(overshoot, rel=1e-6)


def test_a_near_reversal_without_amax_is_met(line):
    code, err, out, summary = line("450.1")
    assert code == 0, err  # was: chord error 5.028 um > tol after 6 re-plans
    assert "warning: no --amax: the feed steps to 0 at 1 stops (finite-difference |a| up to" in err
    doc = json.loads(summary.read_text())
    assert doc["max_chord_error"] <= 2e-6 and doc["feed_fluctuation"] <= 1e-6


def test_a_near_reversal_with_jerk_takes_about_the_s_curve_more(line):
    code, err, out, summary = line("450.001", "--amax", "5m/s^2", "--jmax", "200m/s^3")
    assert code == 0, err
    doc = json.loads(summary.read_text())
    # two pieces, each at most its acceleration-only optimum's 1.2x plus the
    # S-curve's amax/jmax and one period (was 437.7 s, 1092x the bound)
    slack = 2 * (5.0 / 200.0 + T)
    assert doc["duration"] <= 1.2 * doc["time_optimal_bound"] + slack


def test_the_paper_scheduler_with_a_robot_says_it_ignores_joint_limits(tmp_path, run_nurbs):
    curve = tmp_path / "demo.yaml"
    assert run_nurbs(["fit", ROOT / "samples/ffsr_demo.yaml", "-o", curve])[0] == 0
    code, _, err = run_nurbs(
        [
            "interpolate",
            curve,
            "--scheduler",
            "paper",
            "--robot",
            ROOT / "configs/robots/ffsr4.yaml",
            "-o",
            tmp_path / "p.csv",
        ]
    )
    assert code == 0
    lines = [ln for ln in err.splitlines() if "does not apply joint limits" in ln]
    assert len(lines) == 1
    assert lines[0].startswith(
        "warning: --scheduler paper does not apply joint limits: joint q2 reaches 1.2x of its amax 12.57 rad/s^2 at t = 1.0"
    )


def _tight(robot, vmax_deg: float, amax_deg: float):
    joints = [
        replace(j, vmax=np.deg2rad(vmax_deg), amax=np.deg2rad(amax_deg)) for j in robot.joints
    ]
    return replace(robot, joints=tuple(joints))


@pytest.mark.parametrize("name", ["puma560", "ur5"])
@settings(
    max_examples=8,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(seed=st.integers(0, 100_000))
def test_joint_limited_paths_never_exit_1(name, seed):
    """Random smooth reachable paths near home (the FK image of joint waypoints
    close to it), joint vmax 45 deg/s and amax 120 deg/s^2, --tol 1mm --vmax 3m/s:
    only the joints bind, and the re-plan always converges."""
    robot = _tight(load_robot(ROOT / f"configs/robots/{name}.yaml"), 45.0, 120.0)
    rng = np.random.default_rng(seed)
    q = robot.home + rng.normal(0.0, 0.2, (5, robot.n)) * np.array([1, 0.5, 0.5, 1, 0.5, 1])
    q = np.clip(q, robot.lower + 0.2, robot.upper - 0.2)
    pts = tool_positions(robot, q)
    if np.min(np.linalg.norm(np.diff(pts, axis=0), axis=1)) < 0.02:
        return
    res = interpolate(fit_waypoints(pts), Limits(period=T, tol=1e-3, vmax=3.0), robot=robot)
    fd_q = np.abs(np.diff(res.setpoints.q, axis=0)) / T
    assert (fd_q <= SLACK * robot.vmax[None, :]).all()
    fd_qq = np.abs(np.diff(res.setpoints.q, 2, axis=0)) / T**2
    assert (fd_qq <= SLACK * robot.amax[None, :]).all()


@settings(
    max_examples=4,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(seed=st.integers(0, 100_000))
def test_joint_jerk_limited_paths_never_fail(seed):
    """As above with the tangential jerk and the joints' jmax too: the jerk
    repair's re-plans converge (or plan afresh), and every joint limit holds
    on the samples."""
    robot = load_robot(ROOT / "configs/robots/puma560.yaml")
    tight = {"vmax": np.deg2rad(45), "amax": np.deg2rad(120), "jmax": np.deg2rad(1500)}
    robot = replace(robot, joints=tuple(replace(j, **tight) for j in robot.joints))
    rng = np.random.default_rng(seed)
    q = robot.home + rng.normal(0.0, 0.2, (5, robot.n)) * np.array([1, 0.5, 0.5, 1, 0.5, 1])
    pts = tool_positions(robot, np.clip(q, robot.lower + 0.2, robot.upper - 0.2))
    if np.min(np.linalg.norm(np.diff(pts, axis=0), axis=1)) < 0.02:
        return
    limits = Limits(period=T, tol=1e-4, vmax=1.0, amax=5.0, jmax=100.0)
    q = interpolate(fit_waypoints(pts), limits, robot=robot).setpoints.q
    for k, limit in enumerate((robot.vmax, robot.amax, robot.jmax), start=1):
        assert (np.abs(np.diff(q, k, axis=0)) / T**k <= SLACK * limit).all()
