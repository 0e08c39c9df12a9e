"""Benchmark: writing 1e5 setpoints of a 6-joint robot in each setpoint format.

Each format is written through :func:`nurbscli.io.write_setpoint_file` (the
bytes built in memory, then the atomic write into a temporary folder): the
CSV (its rows formatted in bulk, on two cores above 1e5 rows), the npz, and
the ROS 2 JointTrajectory as YAML and as JSON. Best of 3 runs. For scale,
PyYAML's own ``yaml.safe_dump`` of the same message as nested dicts and
``json.dump`` of it are timed on a tenth of the points and extrapolated.

Run: ``python benchmarks/bench_formats.py [points]``
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nurbscli.io import write_setpoint_file  # noqa: E402
from nurbscli.modes import SetpointFormat  # noqa: E402
from nurbscli.plan import Setpoints  # noqa: E402
from nurbscli.plan.setpoints import SetpointMeta  # noqa: E402

T = 0.002
JOINTS = 6


def synthetic(n: int) -> tuple[Setpoints, SetpointMeta]:
    """n setpoints along a helix with smooth joint columns (seeded)."""
    rng = np.random.default_rng(20240611)
    t = np.arange(n) * T
    u = t / t[-1]
    s = 0.5 * t
    xyz = np.column_stack([0.4 + 0.1 * np.cos(u * 40), 0.1 * np.sin(u * 40), 0.3 + 0.05 * u])
    phase = rng.uniform(0, 2 * np.pi, JOINTS)
    q = np.sin(np.outer(u * 30, np.ones(JOINTS)) + phase)
    dq = np.cos(np.outer(u * 30, np.ones(JOINTS)) + phase) * 30 / t[-1]
    ddq = -q * (30 / t[-1]) ** 2
    feed = np.full(n, 0.5)
    zeros = np.zeros(n)
    sp = Setpoints(
        t=t,
        u=u,
        s=s,
        xyz=xyz,
        feed=feed,
        accel=zeros,
        accel_normal=feed**2 * 10,
        jerk=zeros,
        chord_error=rng.uniform(0, 2e-6, n),
        q=q,
        dq=dq,
        ddq=ddq,
        joint_names=tuple(f"joint_{j + 1}" for j in range(JOINTS)),
        joint_units=("rad",) * JOINTS,
    )
    meta = SetpointMeta(
        name="bench",
        period=T,
        tol=2e-6,
        vmax=0.5,
        amax=None,
        jmax=None,
        scheduler="lookahead",
        curve=None,
        waypoints=[],
        control_points=[],
    )
    return sp, meta


def best_of(fn, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def naive_message(sp: Setpoints, k: int) -> dict:
    """The message as nested dicts (what a per-point yaml.dump would take)."""
    points = [
        {
            "positions": sp.q[i].tolist(),
            "velocities": sp.dq[i].tolist(),
            "accelerations": sp.ddq[i].tolist(),
            "effort": [],
            "time_from_start": {
                "sec": (i * 2_000_000) // 10**9,
                "nanosec": (i * 2_000_000) % 10**9,
            },
        }
        for i in range(k)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(sp.joint_names),
        "points": points,
    }


def main() -> None:
    import yaml

    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    sp, meta = synthetic(n)
    print(f"{n} setpoints, {JOINTS} joints, best of 3")
    print(f"{'format':<12} {'seconds':>8} {'MB':>8} {'setpoints/s':>12}")
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in SetpointFormat:
            path = Path(tmp) / f"sp{fmt.suffix}"
            secs = best_of(lambda fmt=fmt, path=path: write_setpoint_file(str(path), fmt, sp, meta))
            mb = path.stat().st_size / 1e6
            print(f"{fmt.value:<12} {secs:8.3f} {mb:8.1f} {n / secs:12.3g}")
        k = max(1, n // 10)
        msg = naive_message(sp, k)
        for label, dump in (
            ("yaml.safe_dump", lambda: yaml.safe_dump(msg, default_flow_style=None)),
            ("json.dumps", lambda: json.dumps(msg)),
        ):
            secs = best_of(dump, runs=1) * n / k
            print(f"{label:<12} {secs:8.3f} {'':>8} {n / secs:12.3g}  (nested dicts, extrapolated)")


if __name__ == "__main__":
    main()
