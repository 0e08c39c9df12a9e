"""The wrong kind of file for a command: exit 2 with a line that says what the file is."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.floor
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (
            ["interpolate", "samples/ffsr_demo.yaml"],
            "this is a waypoint file, for nurbs fit, not a curve file (run 'nurbs fit' on it first)",
        ),
        (["interpolate", "samples/square.csv"], "plain text, not a curve file"),
        (["fit", "configs/robots/ffsr4.yaml"], "this is a robot file"),
    ],
)
def test_wrong_kind_of_file(args, needle):
    proc = subprocess.run(
        [sys.executable, "-m", "nurbscli", *args], capture_output=True, text=True, cwd=ROOT
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0]


def test_job_without_waypoints_names_the_key(tmp_path):
    job = tmp_path / "job.yaml"
    job.write_text("robot: ../robots/ffsr4.yaml\nvmax: 300mm/s\n")
    proc = subprocess.run(
        [sys.executable, "-m", "nurbscli", "run", job, "-o", tmp_path / "o"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert proc.returncode == 2 and "missing key 'waypoints'" in proc.stderr
