"""Jobs written from waypoint CSV text and run once per module session (the turn tests)."""

from __future__ import annotations

from pathlib import Path

from nurbscli.io import load_job
from nurbscli.job import run_job

_RUNS: dict = {}


def job_file(tmp: Path, name: str, csv: str, **keys) -> Path:
    """A job of the waypoints ``csv`` (mm, deg) with the turn tests' limits, ``keys`` added."""
    (tmp / f"{name}.csv").write_text(csv)
    lines = [
        "format: nurbs-job/1",
        f"name: {name}",
        f"waypoints: {name}.csv",
        "units: mm",
        "angle_units: deg",
        "period: 2ms",
        "tol: 2um",
        "vmax: 250mm/s",
        "amax: 2m/s^2",
        *(f"{k}: {v}" for k, v in keys.items()),
    ]
    path = tmp / f"{name}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def run(tmp_path_factory, name: str, csv: str, **keys):
    """:func:`run_job` of :func:`job_file`, computed once for the same arguments."""
    key = (name, csv, tuple(sorted(keys.items())))
    if key not in _RUNS:
        tmp = tmp_path_factory.mktemp(name)
        _RUNS[key] = run_job(load_job(str(job_file(tmp, name, csv, **keys))))
    return _RUNS[key]
