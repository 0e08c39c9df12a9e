"""Benchmark: the shipped jobs as one batch against one process per job (issue 18).

* batch: ``nurbs run configs/jobs/*.yaml --jobs 2 -o DIR --quiet`` (the
  jobs side by side in spawn-started workers, one BLAS thread each);
* serial: ``nurbs run JOB -o DIR/<name> --quiet`` per job, one after the
  other (each pays Python's start-up and the imports again).

Both write the same folders (setpoints, summary and plots); the figure is
the ratio of the wall times (target >= 1.5x on 2 cores), best of
``REPEATS`` each, measured in alternation so that both see the same load.

Run: ``python benchmarks/bench_batch.py``
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NURBS = str(Path(sys.executable).with_name("nurbs"))
JOBS = sorted(str(p) for p in (ROOT / "configs" / "jobs").glob("*.yaml"))
REPEATS = 2
TARGET_SPEEDUP = 1.5


def _batch(out: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([NURBS, "run", *JOBS, "--jobs", "2", "-o", out, "--quiet"], check=True)
    return time.perf_counter() - t0


def _serial(out: str) -> float:
    t0 = time.perf_counter()
    for job in JOBS:
        folder = str(Path(out) / Path(job).stem)
        subprocess.run([NURBS, "run", job, "-o", folder, "--quiet"], check=True)
    return time.perf_counter() - t0


def run() -> dict:
    """Wall times [s] of the batch and of the serial runs, and their ratio."""
    batch, serial = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(REPEATS):
            batch.append(_batch(str(Path(tmp) / f"batch{k}")))
            serial.append(_serial(str(Path(tmp) / f"serial{k}")))
    return {
        "jobs": len(JOBS),
        "batch_seconds": min(batch),
        "serial_seconds": min(serial),
        "speedup": min(serial) / min(batch),
        "target_speedup": TARGET_SPEEDUP,
        "within_target": bool(min(serial) / min(batch) >= TARGET_SPEEDUP),
    }


def print_table(results: dict) -> None:
    r = results
    print(f"\nThe {r['jobs']} shipped jobs, whole process, best of {REPEATS}:")
    print(
        f"  one batch (--jobs 2) {r['batch_seconds']:.1f} s, one process per job "
        f"{r['serial_seconds']:.1f} s: {r['speedup']:.2f}x (target >= {TARGET_SPEEDUP}x)"
    )


if __name__ == "__main__":
    res = run()
    print_table(res)
    print(json.dumps(res, indent=2))
