"""Benchmark: long programs in bounded memory (issue 18), whole process.

* the 1 h UR5 program: a helix of 286 turns (radius 80 mm, 144 m) at
  40 mm/s, ~1.8e6 setpoints at 2 ms, ``nurbs interpolate --robot ur5``
  (targets <= 20 s, <= 600 MB peak RSS);
* the 1e7-setpoint curve: ``long_curve_points`` scaled to 10 km at
  500 mm/s, no robot (targets <= 60 s, <= 600 MB).

Each is one ``nurbs interpolate`` process writing a CSV, measured by
``/usr/bin/time`` (wall, user + sys CPU, peak RSS); without it by
``resource.getrusage(RUSAGE_CHILDREN)`` (a fresh measuring process per
run, so its peak is that run's). Wall is inflated on a loaded machine:
judge the speed by the CPU time then.

Run: ``python benchmarks/bench_long_program.py [--quick]``
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

# the long-curve bench's own curve, scaled to 10 km here
from bench import long_curve_points  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NURBS = str(Path(sys.executable).with_name("nurbs"))
TARGETS = {"ur5_1h": (20.0, 600.0), "curve_1e7": (60.0, 600.0)}
_CHILD = (
    "import json, resource, subprocess, sys, time; t0 = time.perf_counter(); "
    "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
    "r = resource.getrusage(resource.RUSAGE_CHILDREN); "
    "print(json.dumps([time.perf_counter() - t0, r.ru_utime + r.ru_stime, r.ru_maxrss]))"
)


def ur5_helix_points(turns: int = 286) -> np.ndarray:
    """The UR5 helix (16 waypoints a turn, radius 80 mm about (0.45, 0, 0.25) m, z +-50 mm)."""
    t = np.linspace(0.0, 1.0, turns * 16 + 1)
    a = 2 * np.pi * turns * t
    return np.c_[0.45 + 0.08 * np.cos(a), 0.08 * np.sin(a), 0.25 + 0.05 * np.sin(2 * np.pi * 3 * t)]


def _measure(args: list[str]) -> dict:
    """Wall [s], CPU (user + sys) [s] and peak RSS [MB] of one process."""
    if Path("/usr/bin/time").exists():
        with tempfile.NamedTemporaryFile("r", suffix=".time") as out:
            cmd = ["/usr/bin/time", "-o", out.name, "-f", "%e %U %S %M", *args]
            subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
            wall, user, system, kb = out.read().split()[-4:]
        return {
            "wall_s": float(wall),
            "cpu_s": float(user) + float(system),
            "rss_MB": int(kb) / 1024,
        }
    raw = subprocess.run(
        [sys.executable, "-c", _CHILD, *args], cwd=ROOT, check=True, capture_output=True
    )
    wall, cpu, kb = json.loads(raw.stdout)
    return {"wall_s": wall, "cpu_s": cpu, "rss_MB": kb / 1024}


def _case(name: str, points: np.ndarray, options: list[str], tmp: str) -> dict:
    from nurbscli.curve import fit_waypoints
    from nurbscli.io import write_curve

    curve = os.path.join(tmp, f"{name}.yaml")
    write_curve(fit_waypoints(points), curve)
    out = os.path.join(tmp, f"{name}.csv")
    row = _measure([NURBS, "interpolate", curve, *options, "-o", out, "--quiet"])
    row["setpoints"] = _data_rows(out)
    secs, mb = TARGETS.get(name, (None, None))
    row.update(target_s=secs, target_MB=mb)
    return row


def _data_rows(path: str) -> int:
    """The setpoint rows of a CSV (neither the metadata lines nor the column header)."""
    with open(path, "rb") as f:
        return sum(1 for line in f if not line.startswith(b"#")) - 1


def run(quick: bool = False) -> dict:
    """The two long programs (``quick``: a tenth of each, for a smoke test)."""
    scale = 0.1 if quick else 1.0
    robot = ["--robot", "configs/robots/ur5.yaml", "--vmax", "40mm/s"]
    with tempfile.TemporaryDirectory() as tmp:
        ur5 = _case("ur5_1h", ur5_helix_points(int(286 * scale)), robot, tmp)
        curve = _case("curve_1e7", long_curve_points(10_000.0 * scale), [], tmp)
    return {"ur5_1h": ur5, "curve_1e7": curve}


def print_table(results: dict) -> None:
    print("\nLong programs, whole process (nurbs interpolate to CSV): wall, CPU, peak RSS")
    print(
        f"  {'program':12s} {'setpoints':>10s} {'wall s':>8s} {'CPU s':>8s} {'RSS MB':>8s}  target"
    )
    for name, r in results.items():
        target = f"<= {r['target_s']:.0f} s, <= {r['target_MB']:.0f} MB" if r["target_s"] else ""
        print(
            f"  {name:12s} {r['setpoints']:10d} {r['wall_s']:8.1f} {r['cpu_s']:8.1f} "
            f"{r['rss_MB']:8.0f}  {target}"
        )


if __name__ == "__main__":
    res = run(quick="--quick" in sys.argv)
    print_table(res)
    print(json.dumps(res, indent=2))
