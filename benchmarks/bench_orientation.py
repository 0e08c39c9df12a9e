"""Benchmark: the tool orientation's cost (issue 14).

* pose IK throughput on a long UR5 path (``bench_ik.run(pose=True)``: the
  full pose, the home frame tilted and turned slowly along ~300 m), in
  process: setpoints per second of ``solve_path`` and ``joints_at``
  together (target >= 1e5/s);
* the whole process of ``nurbs run`` on the UR5 pick-and-place, position
  only (the shipped job) against ``--orientation fixed`` and the taught job
  with its angular limits, best of REPEATS.

Run: ``python benchmarks/bench_orientation.py [points]``
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
REPEATS = 3
NURBS = str(Path(sys.executable).with_name("nurbs"))
CASES = {
    "position only": ["configs/jobs/ur5_pick_place.yaml"],
    "orientation fixed": ["configs/jobs/ur5_pick_place.yaml", "--orientation", "fixed"],
    "orientation taught + wmax/alphamax": ["configs/jobs/ur5_pick_place_oriented.yaml"],
}


def _process_seconds(args: list[str]) -> float:
    best = float("inf")
    for _ in range(REPEATS):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run(
                [NURBS, "run", *args, "-o", f"{tmp}/out", "--no-plots", "-q"],
                cwd=ROOT,
                check=True,
                capture_output=True,
            )
            best = min(best, time.perf_counter() - t0)
    return best


def run(points: int = 300_000) -> dict:
    import bench_ik

    pose = bench_ik.run(points, pose=True)
    process = {name: _process_seconds(args) for name, args in CASES.items()}
    base = process["position only"]
    return {
        "pose_ik_setpoints_per_s": pose["setpoints_per_s"],
        "pose_ik_setpoints_per_cpu_s": pose["setpoints_per_cpu_s"],
        "pose_ik_setpoints": pose["setpoints"],
        "pose_ik_orientation_check_rad": pose.get("setpoint_orientation_check_rad"),
        "pose_ik_residual_m": pose["setpoint_residual_check_m"],
        "process_seconds": process,
        "process_ratio_to_position_only": {k: v / base for k, v in process.items()},
    }


def print_table(f: dict) -> None:
    print("\nTool orientation (issue 14)")
    print(
        f"  pose IK, UR5 long path   {f['pose_ik_setpoints_per_s']:.3g} setpoints/s wall "
        f"({f['pose_ik_setpoints_per_cpu_s']:.3g}/cpu s, {f['pose_ik_setpoints']} setpoints, "
        f"orientation residual {f['pose_ik_orientation_check_rad']:.1e} rad, "
        f"position {f['pose_ik_residual_m']:.1e} m; target >= 1e5/s)"
    )
    for name, sec in f["process_seconds"].items():
        ratio = f["process_ratio_to_position_only"][name]
        print(f"  nurbs run ur5 pick-place  {name:<36s} {sec:6.2f} s  ({ratio:.2f}x)")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    print_table(run(int(args[0]) if args else 300_000))
