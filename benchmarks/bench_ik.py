"""Benchmark: IK of the 6-DOF UR5 along a long smooth path, position only and full pose.

The path is ~300 m of a Lissajous-like space curve in front of the robot (an
epitrochoid in x-y, which has no cusps, with an incommensurate vertical
oscillation), parametrized by exact arc length (Gauss-Legendre arc length
and Newton inversion) and sampled at 1 mm: the grid for ``solve_path``.
Setpoints are the midpoints, as a servo loop at 2 ms and 0.5 m/s would ask
for them (exact positions on the curve at their arc length): the input of
``joints_at``. Setpoints/s counts setpoints over the time of both calls.

The pose case commands the tool frame too (the UR5's default task, the full
pose: a square system): the home pose's frame (tool z down) tilted by up to
0.2 rad about two horizontal axes and turned by up to 0.5 rad about the
vertical, slowly along the path (``orientations``).

If roboticstoolbox is importable (it is not a dependency), its C++ ``ik_LM``
is run on a subset, warm-started per setpoint from the previous solution,
with a position-only mask, for comparison.

Run: ``python benchmarks/bench_ik.py [points] [--pose]``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nurbscli.io.robot_file import load_robot  # noqa: E402
from nurbscli.robot.ik import joints_at, solve_path  # noqa: E402
from nurbscli.robot.kinematics import fk, tool_positions  # noqa: E402

CENTER = np.array([-0.45, -0.15, 0.35])
A, B, K, C, W = 0.15, 0.05, np.sqrt(5.0), 0.08, np.sqrt(3.0)
_GX, _GW = np.polynomial.legendre.leggauss(8)


def curve(t: np.ndarray) -> np.ndarray:
    """(N, 3) points [m] of the benchmark curve at parameter t (N,)."""
    return CENTER + np.stack(
        [A * np.cos(t) + B * np.cos(K * t), A * np.sin(t) + B * np.sin(K * t), C * np.sin(W * t)],
        axis=1,
    )


def _speed(t: np.ndarray) -> np.ndarray:
    d = np.stack(
        [
            -A * np.sin(t) - B * K * np.sin(K * t),
            A * np.cos(t) + B * K * np.cos(K * t),
            C * W * np.cos(W * t),
        ],
        axis=1,
    )
    return np.linalg.norm(d, axis=1)


def _arc_table(t_end: float, pieces: int) -> tuple[np.ndarray, np.ndarray]:
    tj = np.linspace(0.0, t_end, pieces + 1)
    h = tj[1] - tj[0]
    nodes = tj[:-1, None] + (_GX[None, :] + 1.0) * h / 2.0
    seg = (_speed(nodes.ravel()).reshape(nodes.shape) * _GW).sum(axis=1) * h / 2.0
    return tj, np.concatenate([[0.0], np.cumsum(seg)])


def _s_to_t(s: np.ndarray, tj: np.ndarray, table: np.ndarray) -> np.ndarray:
    t = np.interp(s, table, tj)
    for _ in range(3):
        j = np.clip(np.searchsorted(tj, t, side="right") - 1, 0, tj.size - 2)
        h = t - tj[j]
        nodes = tj[j][:, None] + (_GX[None, :] + 1.0) * h[:, None] / 2.0
        st = table[j] + (_speed(nodes.ravel()).reshape(nodes.shape) * _GW).sum(axis=1) * h / 2.0
        t = t - (st - s) / _speed(t)
    return t


def make_path(points: int, spacing: float = 1e-3):
    """Grid (s, x) and setpoints (s_k, x_k) on the benchmark curve."""
    length = (points - 1) * spacing
    t_end = 1.2 * length / 0.17 + 10.0  # mean |dC/dt| ~ 0.17 m per unit t
    tj, table = _arc_table(t_end, max(1000, int(t_end * 200)))
    if table[-1] < length:
        raise RuntimeError("arc-length table too short")
    s = np.arange(points) * spacing
    sk = 0.5 * (s[:-1] + s[1:])
    return s, curve(_s_to_t(s, tj, table)), sk, curve(_s_to_t(sk, tj, table))


def orientations(s: np.ndarray, home_rot: np.ndarray) -> np.ndarray:
    """(N, 3, 3) commanded tool frames at arc length s [m]: home_rot turned
    about the world z by 0.5 sin(0.3 s) and tilted about its own x and y by
    0.2 sin(0.9 s) and 0.2 sin(0.7 s + 1) (rad; smooth on a metre scale)."""
    from scipy.spatial.transform import Rotation

    yaw = Rotation.from_rotvec(np.outer(0.5 * np.sin(0.3 * s), [0.0, 0.0, 1.0]))
    tilt = Rotation.from_euler(
        "xy", np.stack([0.2 * np.sin(0.9 * s), 0.2 * np.sin(0.7 * s + 1.0)], axis=1)
    )
    return (yaw * Rotation.from_matrix(home_rot) * tilt).as_matrix()


def _rtb_compare(
    robot_file: Path, sk: np.ndarray, xk: np.ndarray, q_ref: np.ndarray, count: int
) -> dict:
    try:
        import roboticstoolbox as rtb  # noqa: F401
        from spatialmath import SE3
    except ImportError:
        return {"rtb": "roboticstoolbox is not installed"}
    robot = load_robot(robot_file)
    # the same D-H table as ours (RTB's bundled UR5 has d1 = 89.459 mm, the
    # published one 89.159 mm), so both solve the same problem
    model = rtb.DHRobot(
        [rtb.RevoluteDH(d=j.d, a=j.a, alpha=j.alpha, offset=j.offset) for j in robot.joints],
        base=SE3(robot.base),
        tool=SE3(robot.tool),
    )
    q = q_ref[0].copy()
    out = np.empty((count, 6))
    start = time.perf_counter()
    for i in range(count):
        sol = model.ik_LM(SE3(*xk[i]), q0=q, mask=[1, 1, 1, 0, 0, 0], tol=1e-12)
        q = sol[0]
        out[i] = q
    elapsed = time.perf_counter() - start
    err = np.linalg.norm(tool_positions(robot, out) - xk[:count], axis=1)
    return {
        "rtb_setpoints_per_s": count / elapsed,
        "rtb_max_residual_m": float(err.max()),
        "rtb_count": count,
    }


def run(points: int = 300_000, pose: bool = False) -> dict:
    """Run the benchmark (``pose``: with the tool frame); returns the figures as a dict."""
    robot_file = ROOT / "configs" / "robots" / "ur5.yaml"
    robot = load_robot(robot_file)
    s, x, sk, xk = make_path(points)
    rot = rot_k = None
    if pose:
        home_rot = fk(robot, robot.home)[:3, :3]
        rot, rot_k = orientations(s, home_rot), orientations(sk, home_rot)
    t0, c0 = time.perf_counter(), time.process_time()
    path = solve_path(robot, s, x, rot)
    t1 = time.perf_counter()
    qk, res_k, rres_k = joints_at(robot, path, sk, xk, rot_k, return_orientation=True)
    t2, c2 = time.perf_counter(), time.process_time()
    check = np.linalg.norm(tool_positions(robot, qk) - xk, axis=1)
    figures = {
        "robot": robot.name,
        "task": "pose" if pose else "position",
        "grid_points": int(s.size),
        "path_length_m": float(s[-1]),
        "setpoints": int(sk.size),
        "solve_path_s": t1 - t0,
        "joints_at_s": t2 - t1,
        "cpu_s": (c2 - c0),
        "setpoints_per_s": sk.size / (t2 - t0),
        "setpoints_per_cpu_s": sk.size / (c2 - c0),
        "grid_residual_m": path.residual,
        "grid_optimality": path.optimality,
        "setpoint_residual_m": res_k,
        "setpoint_residual_check_m": float(check.max()),
        "grid_orientation_residual_rad": path.orientation_residual,
        "setpoint_orientation_residual_rad": rres_k,
        "newton_iterations_max": path.iterations,
        "max_abs_q_s": float(np.abs(path.q_s).max()),
    }
    if pose:
        from scipy.spatial.transform import Rotation

        reached = fk(robot, qk)[:, :3, :3]
        rel = Rotation.from_matrix(np.transpose(rot_k, (0, 2, 1)) @ reached)
        figures["setpoint_orientation_check_rad"] = float(rel.magnitude().max())
    else:
        figures.update(_rtb_compare(robot_file, sk, xk, qk, min(2000, sk.size)))
    return figures


def main(argv: list[str]) -> int:
    args = [a for a in argv[1:] if not a.startswith("--")]
    points = int(args[0]) if args else 300_000
    f = run(points, pose="--pose" in argv)
    print(
        f"IK benchmark: {f['robot']} ({f['task']}), {f['grid_points']} grid points over {f['path_length_m']:.1f} m (1 mm), {f['setpoints']} setpoints"
    )
    print(f"{'stage':<28}{'value':>16}")
    rows = [
        ("solve_path [s]", f"{f['solve_path_s']:.3f}"),
        ("joints_at [s]", f"{f['joints_at_s']:.3f}"),
        ("setpoints/s (wall)", f"{f['setpoints_per_s']:.3g}"),
        ("setpoints/s (cpu)", f"{f['setpoints_per_cpu_s']:.3g}"),
        ("max residual grid [m]", f"{f['grid_residual_m']:.2e}"),
        ("max optimality grid", f"{f['grid_optimality']:.2e}"),
        ("max residual setpoints [m]", f"{f['setpoint_residual_check_m']:.2e}"),
        ("max orientation grid [rad]", f"{f['grid_orientation_residual_rad']:.2e}"),
        ("max orientation setp. [rad]", f"{f.get('setpoint_orientation_check_rad', 0.0):.2e}"),
        ("Newton iterations (max)", f"{f['newton_iterations_max']}"),
    ]
    if "rtb_setpoints_per_s" in f:
        rows += [
            (f"rtb ik_LM ({f['rtb_count']} pts) /s", f"{f['rtb_setpoints_per_s']:.3g}"),
            ("rtb max residual [m]", f"{f['rtb_max_residual_m']:.2e}"),
        ]
    for name, value in rows:
        print(f"{name:<28}{value:>16}")
    if "rtb" in f:
        print(f"comparison: {f['rtb']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
