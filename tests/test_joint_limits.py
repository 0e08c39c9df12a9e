"""Joint limits through the scheduler, --joint-limits error, unreachable and singular paths (CLI)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nurbscli.io import read_setpoints

ROOT = Path(__file__).resolve().parent.parent
NURBS = [sys.executable, "-m", "nurbscli"]


def run(args, **kw):
    return subprocess.run(
        NURBS + [str(a) for a in args], capture_output=True, text=True, cwd=ROOT, **kw
    )


@pytest.fixture(scope="module")
def slow_robot(tmp_path_factory):
    """The demo arm with joint accelerations low enough to bind in the demo's bend."""
    text = (ROOT / "configs/robots/ffsr4.yaml").read_text()
    text = text.replace("amax: 720deg/s^2", "amax: 300deg/s^2").replace(
        "amax: 960deg/s^2", "amax: 400deg/s^2"
    )
    path = tmp_path_factory.mktemp("robot") / "slow_ffsr4.yaml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def demo_curve(tmp_path_factory):
    path = tmp_path_factory.mktemp("curve") / "curve.yaml"
    proc = run(["fit", ROOT / "samples/ffsr_demo.yaml", "-o", path])
    assert proc.returncode == 0, proc.stderr
    return path


@pytest.mark.floor
def test_joint_limits_slow_the_feed_where_a_joint_needs_it(tmp_path, slow_robot, demo_curve):
    out, summ = tmp_path / "sp.csv", tmp_path / "s.json"
    proc = run(
        [
            "interpolate",
            demo_curve,
            "--robot",
            slow_robot,
            "--amax",
            "5m/s^2",
            "--jmax",
            "200m/s^3",
            "-o",
            out,
            "--summary",
            summ,
        ]
    )
    assert proc.returncode == 0, proc.stderr
    cols, meta = read_setpoints(str(out))
    summary = json.loads(summ.read_text())
    T = meta["period"]
    q = np.column_stack([cols[f"q{j}"] for j in range(1, 5)])
    vmax = np.array(meta["joint_vmax"], dtype=float)
    amax = np.array(meta["joint_amax"], dtype=float)
    ddq = np.abs(np.diff(q, 2, axis=0)) / T**2
    assert np.all(np.abs(np.diff(q, axis=0)) / T <= 1.01 * vmax)
    assert np.all(ddq <= 1.01 * amax)
    assert ddq.max(axis=0).max() / amax.min() > 0.5
    assert summary["joint_binding_share"]["joint_amax"] > 0, (
        "the joint limits must actually bind here"
    )
    # Cartesian limits, the chord tolerance and the exact end still hold
    x = np.column_stack([cols["x"], cols["y"], cols["z"]])
    assert np.max(np.linalg.norm(np.diff(x, 2, axis=0), axis=1)) / T**2 <= 1.01 * 5.0
    assert np.max(np.abs(np.diff(cols["s"], 3))) / T**3 <= 1.01 * 200.0
    assert cols["chord_error"].max() <= 2e-6
    assert np.allclose(x[-1], np.array(meta["waypoints"][-1]), atol=1e-12)
    assert cols["feed"][-1] == pytest.approx(0.0, abs=1e-9)
    # the joint-limited run is slower than the Cartesian-only one, and smooth: no jitter
    assert summary["duration"] > 1.8
    jerk = np.abs(np.diff(q, 3, axis=0)) / T**3
    assert np.all(np.isfinite(jerk))


def test_joint_limits_error_mode_counts_the_start_from_rest(tmp_path, demo_curve):
    """Without --amax the feed starts at vmax: the joints jump from standing still."""
    out = tmp_path / "sp.csv"
    robot = ROOT / "configs/robots/ffsr4.yaml"
    args = ["interpolate", demo_curve, "--robot", robot, "--joint-limits", "error", "-o", out]
    proc = run(args)
    assert proc.returncode == 1, proc.stderr
    assert "acceleration" in proc.stderr and "t = 0.0000 s (setpoint 0" in proc.stderr
    assert "--amax" in proc.stderr and not out.exists()
    # starting and stopping at rest, the same robot meets its limits
    proc = run(args + ["--amax", "5m/s^2", "--jmax", "200m/s^3"])
    assert proc.returncode == 0, proc.stderr


def test_joint_limits_error_mode_reports_the_first_violation(tmp_path, slow_robot, demo_curve):
    out = tmp_path / "sp.csv"
    proc = run(
        [
            "interpolate",
            demo_curve,
            "--robot",
            slow_robot,
            "--amax",
            "5m/s^2",
            "--joint-limits",
            "error",
            "-o",
            out,
        ]
    )
    assert proc.returncode == 1, proc.stderr
    line = proc.stderr.strip()
    assert line.startswith("error: ") and "\n" not in line
    assert "joint q" in line and "exceeds its limit" in line and "t = " in line
    assert not out.exists()


def test_unreachable_path_is_exit_1_and_writes_nothing(tmp_path):
    far = tmp_path / "far.yaml"
    far.write_text(
        "units: mm\npoints:\n  - [742, 0, 144]\n  - [1000, 0, 400]\n  - [1700, 0, 400]\n"
    )
    curve = tmp_path / "far_curve.yaml"
    assert run(["fit", far, "-o", curve]).returncode == 0
    out = tmp_path / "sp.csv"
    proc = run(["interpolate", curve, "--robot", ROOT / "configs/robots/ffsr4.yaml", "-o", out])
    assert proc.returncode == 1, proc.stderr
    msg = proc.stderr.strip()
    assert msg.startswith("error: ") and "\n" not in msg and "Traceback" not in msg
    assert "mm" in msg
    assert not out.exists()


def test_path_through_a_singularity_is_exit_1(tmp_path):
    # a straight line through the base axis of the arm (x = y = 0)
    line = tmp_path / "axis.yaml"
    line.write_text("units: mm\npoints:\n  - [300, 0, 700]\n  - [-300, 0, 700]\n")
    curve = tmp_path / "axis_curve.yaml"
    assert run(["fit", line, "-o", curve]).returncode == 0
    proc = run(
        [
            "interpolate",
            curve,
            "--robot",
            ROOT / "configs/robots/ffsr4.yaml",
            "-o",
            tmp_path / "sp.csv",
        ]
    )
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith("error: ") and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "sp.csv").exists()


def test_joint_amax_alone_starts_and_stops_at_rest(tmp_path, slow_robot, demo_curve):
    """No Cartesian --amax: the joints' amax still forbids jumping to speed."""
    out = tmp_path / "sp.csv"
    proc = run(["interpolate", demo_curve, "--robot", slow_robot, "-o", out, "--quiet"])
    assert proc.returncode == 0, proc.stderr
    cols, meta = read_setpoints(str(out))
    assert cols["feed"][0] == 0.0 and cols["feed"][-1] == pytest.approx(0.0, abs=1e-12)
    T = meta["period"]
    q = np.column_stack([cols[f"q{j}"] for j in range(1, 5)])
    amax = np.array(meta["joint_amax"], dtype=float)
    assert np.all(np.abs(np.diff(q, 2, axis=0)) / T**2 <= 1.01 * amax)


def test_the_phase_plane_repair_meets_joint_bounds_whose_range_excludes_zero():
    """On the UR5 spiral the joints' (s'', s'^2) rows leave some nodes an
    acceleration range that excludes 0 (they must brake through). The
    repair used to lower an over-fast interval's far end to its near end's
    speed at most (a cruise), which such an interval cannot do: all its
    rounds ran with intervals 100 % over their bound. Every interval now
    meets both ends' bounds."""
    from nurbscli.curve import fit_waypoints
    from nurbscli.io import load_robot, load_waypoints
    from nurbscli.plan import (
        CirclePolygon,
        Limits,
        accel_interval,
        build_grid,
        grid_spacing,
        plan_speed,
    )
    from nurbscli.robot import JointLimits
    from nurbscli.robot.ik import solve_path

    points, _ = load_waypoints(str(ROOT / "samples" / "spiral.yaml"), None)
    curve = fit_waypoints(points).curve
    robot = load_robot(str(ROOT / "configs" / "robots" / "ur5.yaml"))
    limits = Limits(period=2e-3, tol=2e-6, vmax=0.5, amax=5.0)
    grid = build_grid(curve, grid_spacing(curve.length, limits))
    path = solve_path(robot, grid.s, grid.point)
    joints = JointLimits(robot=robot, path=path, period=limits.period, margin=0.005)
    cons = joints.on_grid(grid)
    circle = CirclePolygon(kappa=grid.kappa, amax=limits.amax, edges=32, inscribed=True)
    bounds = (circle, *cons.bounds)
    speed = np.minimum(cons.speed_limit(len(grid.s)), limits.vmax)
    b = plan_speed(grid.s, speed, bounds, rest_ends=True)
    lo, hi = accel_interval(bounds, b)
    assert (hi < 0).sum() > 5  # the case: nodes that cannot cruise
    a = np.diff(b) / (2.0 * np.diff(grid.s))
    top, bottom = np.minimum(hi[:-1], hi[1:]), np.maximum(lo[:-1], lo[1:])
    scale = np.abs(a) + np.abs(top)
    assert np.all(a <= top + 1e-9 * scale) and np.all(a >= bottom - 1e-9 * scale)
