"""The fit of taught programs at scale: in-process and whole-process time and memory.

Each case runs in a fresh Python process, so its peak RSS is its own:

* in-process ``fit_program`` (what ``nurbs fit`` runs) on a smooth path of
  1e5 and 1e6 waypoints 2 mm apart: interpolating; interpolating with 10
  stops; approximating (``--fit-tol 0.05mm --corners blend``) on noisy points
  (sigma 10 um, clipped at 30 um). Wall and CPU seconds of the fit, the
  process's peak RSS (``getrusage``: interpreter, numpy, scipy and the input
  included) and the fit's own part of it (peak minus the RSS before the fit);
* the whole process ``nurbs fit pts.csv --units mm -o c.json`` (reading the
  CSV, fitting, writing the curve file), timed from a wrapper process whose
  ``getrusage(RUSAGE_CHILDREN)`` gives the command's peak RSS and CPU.

Targets (issue 13): 1e5 waypoints within 2 s and 300 MB, 1e6 within 20 s and
2 GB; the whole process within twice that. This machine is shared: the load
average is recorded, and CPU seconds are the steadier figure.

Run alone: ``.venv/bin/python benchmarks/bench_fit.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SIZES = (100_000, 1_000_000)
TARGETS = {100_000: (2.0, 300.0), 1_000_000: (20.0, 2000.0)}  # seconds, MB

POINTS = r"""
import numpy as np

def points(case, n):
    t = np.linspace(0.0, 1.0, n)
    if case == "approximate":  # ~140 um between points, noise sigma 10 um clipped at 30 um
        scale = max(1.0, n / 2e4)
        q = scale * np.stack([0.4 + 1.2 * np.cos(3 * t), 0.8 * np.sin(2 * t), 0.3 * t + 0.1 * np.sin(7 * t)], 1)
        rng = np.random.default_rng(1)
        noise = rng.normal(scale=10e-6, size=(n, 3))
        return q + noise * np.minimum(1.0, 30e-6 / np.linalg.norm(noise, axis=1, keepdims=True))
    turns = 2e-3 * n / 0.5  # 2 mm between points on a slowly rising spiral
    return np.stack([0.5 * np.cos(turns * t), 0.3 * np.sin(turns * t), 0.1 * np.sin(7 * t)], 1)
"""

IN_PROCESS = (
    POINTS
    + r"""
import json, resource, sys, time
sys.path.insert(0, {root!r})
from nurbscli.curve import FitOptions, TaughtProgram, fit_program

case, n = {case!r}, {n}
q = points(case, n)
stop = None
if case == "stops":
    stop = np.full(n, np.nan)
    stop[n // 10 :: n // 10] = 1.0
    stop[-1] = np.nan
program = TaughtProgram(points=q, stop=stop)
options = FitOptions(fit_tol=5e-5, corners="blend") if case == "approximate" else FitOptions()
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
w, c = time.perf_counter(), time.process_time()
fit = fit_program(program, options)
wall, cpu = time.perf_counter() - w, time.process_time() - c
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(dict(wall=wall, cpu=cpu, peak_rss_mb=peak, fit_rss_mb=peak - base,
                      control_points=fit.report.n_control_points, stops=len(fit.stops),
                      trials=fit.report.trials)))
"""
)

WRITE_CSV = (
    POINTS
    + r"""
q = points("interpolate", {n}) * 1e3
with open({path!r}, "w") as fh:
    fh.write("# a smooth path in mm\nx,y,z\n")
    np.savetxt(fh, q, fmt="%.4f", delimiter=",")
"""
)

WRAPPER = r"""
import json, resource, subprocess, sys, time
w = time.perf_counter()
subprocess.run({cmd!r}, check=True, stderr=subprocess.DEVNULL)
wall = time.perf_counter() - w
r = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps(dict(wall=wall, cpu=r.ru_utime + r.ru_stime, peak_rss_mb=r.ru_maxrss / 1024)))
"""


# Linux keeps a process's peak RSS across fork and exec: a case started
# straight from the bench (hundreds of MB by then) would report the bench's
# peak. A small interpreter in between starts each case from its own size.
TRAMPOLINE = (
    "import subprocess, sys; "
    "r = subprocess.run([sys.executable, '-c', sys.argv[1]], capture_output=True, text=True); "
    "sys.stdout.write(r.stdout); sys.exit(r.returncode)"
)


def _python(code: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", TRAMPOLINE, code], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def in_process(case: str, n: int) -> dict:
    return _python(IN_PROCESS.format(root=str(ROOT), case=case, n=n))


def whole_process(n: int, folder: Path, suffix: str = ".json") -> dict:
    path = folder / f"pts_{n}.csv"
    if not path.exists():
        subprocess.run([sys.executable, "-c", WRITE_CSV.format(n=n, path=str(path))], check=True)
    out = folder / f"curve_{n}{suffix}"
    cmd = [sys.executable, "-m", "nurbscli", "fit", str(path), "--units", "mm", "-o", str(out)]
    row = _python(WRAPPER.format(cmd=cmd))
    row["file_mb"] = out.stat().st_size / 1e6
    return row


def run(sizes=SIZES) -> dict:
    """Every case at every size, with the load average before and after."""
    results: dict = {"load_average_before": os.getloadavg()[0]}
    for case in ("interpolate", "stops", "approximate"):
        results[case] = {str(n): in_process(case, n) for n in sizes}
    with tempfile.TemporaryDirectory() as tmp:
        results["whole_process_json"] = {str(n): whole_process(n, Path(tmp)) for n in sizes}
        results["whole_process_yaml"] = {
            str(n): whole_process(n, Path(tmp), ".yaml") for n in sizes
        }
    results["load_average_after"] = os.getloadavg()[0]
    return results


def print_table(results: dict) -> None:
    print(
        f"\nFit of taught programs (load average {results['load_average_before']:.1f} -> "
        f"{results['load_average_after']:.1f} on {os.cpu_count()} cores)"
    )
    print(
        f"  {'case':24s} {'n':>9s} {'wall s':>8s} {'CPU s':>8s} {'peak RSS MB':>12s} "
        f"{'fit MB':>8s} {'target':>14s}  notes"
    )
    for case in ("interpolate", "stops", "approximate", "whole_process_json", "whole_process_yaml"):
        for n, row in results[case].items():
            seconds, mb = TARGETS[int(n)]
            factor = 2 if case.startswith("whole") else 1
            target = f"{factor * seconds:g} s, {factor * mb:g} MB"
            fit_mb = f"{row['fit_rss_mb']:8.0f}" if "fit_rss_mb" in row else f"{'':8s}"
            notes = (
                f"{row['control_points']} control points, {row['trials']} trials"
                if "control_points" in row
                else f"{row.get('file_mb', 0):.0f} MB file"
            )
            print(
                f"  {case:24s} {int(n):9d} {row['wall']:8.2f} {row['cpu']:8.2f} "
                f"{row['peak_rss_mb']:12.0f} {fit_mb} {target:>14s}  {notes}"
            )


if __name__ == "__main__":
    res = run()
    print_table(res)
    print(json.dumps(res, indent=1))
