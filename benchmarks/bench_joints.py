"""Joint-limited durations on UR5 paths against a phase-plane optimum computed here.

Issue 11's bench figure: the look-ahead's duration with tight joint limits
(the joints bind) divided by the rest-to-rest optimum of each piece between
stops (tests/references.py's node-by-node integration on the IK's joint
path, with its own finite-difference derivatives), plus one period per
piece for the period lock. Without a jerk limit: the reference has none.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from references import exact_chord_speed, joint_limited_optimum  # noqa: E402

from nurbscli.curve import fit_waypoints  # noqa: E402
from nurbscli.io import load_program, load_robot  # noqa: E402
from nurbscli.job import interpolate  # noqa: E402
from nurbscli.plan import Limits  # noqa: E402
from nurbscli.robot.ik import solve_path  # noqa: E402

T, TOL, VMAX, AMAX = 2e-3, 2e-6, 0.25, 2.0
# tight enough that the joints bind on a good share of each path
JOINT_VMAX_DEG, JOINT_AMAX_DEG = 30.0, 90.0
NODES = 3000  # per piece: the reference's first-order error is well under 0.1 %


def tight_ur5():
    robot = load_robot(str(ROOT / "configs/robots/ur5.yaml"))
    joints = [
        replace(j, vmax=np.deg2rad(JOINT_VMAX_DEG), amax=np.deg2rad(JOINT_AMAX_DEG))
        for j in robot.joints
    ]
    return replace(robot, joints=tuple(joints))


def helix_points() -> np.ndarray:
    """The IK bench's UR5 curve (two lobes of an epicycloid with a wave), 40 points."""
    import bench_ik

    return bench_ik.curve(np.linspace(0.0, 6.0, 40))


def paths(robot):
    from nurbscli.curve import FitOptions, fit_program

    program = load_program(str(ROOT / "samples/ur5_pick_place.csv"), units="mm")
    yield "ur5_pick_place", fit_program(program.program, FitOptions())
    yield "ur5_helix", fit_waypoints(helix_points())


def piece_reference(fit, robot, u0, u1, start_q):
    curve = fit.curve
    s0, s1 = curve.arc_length(np.array([u0, u1]))
    s = np.linspace(s0, s1, NODES)
    u = curve.param_at_length(s)
    path = solve_path(robot, s - s0, curve(u), start_q=start_q)
    kappa = np.nan_to_num(curve.curvature(u), nan=0.0, posinf=1e300)
    limit = exact_chord_speed(curve, s, tol=TOL, period=T, vmax=VMAX)
    t = joint_limited_optimum(
        s - s0, path.q, kappa, limit, amax=AMAX, joint_vmax=robot.vmax, joint_amax=robot.amax
    )
    return t, path.q[-1]


def run() -> dict:
    robot = tight_ur5()
    limits = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX)
    out = {}
    for name, fit in paths(robot):
        t0 = time.perf_counter()
        result = interpolate(fit, limits, robot=robot, bound=False)
        dt = time.perf_counter() - t0
        reference, start = 0.0, None
        for piece in result.plan.pieces:
            t_piece, start = piece_reference(fit, robot, piece.u0, piece.u1, start)
            reference += t_piece
        pieces = len(result.plan.pieces)
        duration = result.summary.duration
        joint_share = max(
            (v for k, v in result.summary.binding_share.items() if k.startswith("joint")),
            default=0.0,
        )
        out[name] = {
            "duration": duration,
            "reference": reference,
            "pieces": pieces,
            "ratio": duration / (reference + pieces * T),
            "joint_binding_share": joint_share,
            "seconds": dt,
        }
    return out


def print_table(rows: dict) -> None:
    print(
        f"\nJoint-limited UR5 (joint vmax {JOINT_VMAX_DEG:g} deg/s, amax {JOINT_AMAX_DEG:g} deg/s^2; "
        f"vmax {VMAX} m/s, amax {AMAX} m/s^2): duration / (phase-plane optimum + a period per piece)"
    )
    for name, r in rows.items():
        print(
            f"  {name:16s} {r['duration']:.4f} s / ({r['reference']:.4f} + {r['pieces']}T) = "
            f"{r['ratio']:.4f} (target <= 1.01); joints bind {r['joint_binding_share']:.0%}"
        )


if __name__ == "__main__":
    print_table(run())
