"""Warnings: one 'warning:' line each, and the job goes on."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from nurbscli.units import implausible_bare_number

ROOT = Path(__file__).resolve().parent.parent


def nurbs(args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "nurbscli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        **kw,
    )


def test_implausible_bare_numbers_are_named():
    assert "500mm/s" in implausible_bare_number("500", "speed", 500.0, "--vmax")
    assert "2um" in implausible_bare_number(2, "length", 2.0, "--tol")
    assert implausible_bare_number("0.5", "speed", 0.5, "--vmax") is None
    assert implausible_bare_number("500m/s", "speed", 500.0, "--vmax") is None  # a unit was written


def test_bare_vmax_in_mm_per_s_warns_and_runs(tmp_path):
    fit = nurbs(["fit", "samples/square.csv", "--units", "mm"])
    proc = nurbs(
        ["interpolate", "-", "--vmax", "500", "--quiet", "-o", tmp_path / "sp.csv"],
        input=fit.stdout,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: --vmax 500 is read as 500 m/s")
    assert (tmp_path / "sp.csv").is_file()


def test_csv_millimetres_without_units_warn(tmp_path):
    proc = nurbs(["fit", "samples/taught_path.csv", "-o", tmp_path / "c.yaml"])
    assert proc.returncode == 0
    assert (
        proc.stderr.startswith("warning: samples/taught_path.csv: no --units given")
        and "--units mm" in proc.stderr
    )
    quiet = nurbs(["fit", "samples/taught_path.csv", "--units", "mm", "-o", tmp_path / "d.yaml"])
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_a_misspelt_job_key_is_exit_2_suggesting_the_near_miss(tmp_path):
    # a typo'd limit must not run the job without the limit
    job = tmp_path / "job.yaml"
    job.write_text(f"waypoints: {ROOT / 'samples/square.csv'}\nunits: mm\nvmaxx: 300mm/s\n")
    proc = nurbs(["run", job, "-o", tmp_path / "out", "--no-plots"])
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == (
        f"error: {job}:3: unknown key 'vmaxx' (did you mean 'vmax'?) "
        "(expected 'vmax' or another key of a job file)\n"
    )
    assert not (tmp_path / "out").exists()


def test_paper_scheduler_over_tol_warns_and_lookahead_does_not(tmp_path):
    fit = nurbs(["fit", "samples/figure_eight.yaml"])
    paper = nurbs(
        ["interpolate", "-", "--scheduler", "paper", "--quiet", "-o", tmp_path / "a.csv"],
        input=fit.stdout,
    )
    assert paper.returncode == 0, paper.stderr
    lines = paper.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "warning: the paper's rule let the TRUE chord error exceed tol"
    )
    ahead = nurbs(["interpolate", "-", "--quiet", "-o", tmp_path / "b.csv"], input=fit.stdout)
    assert ahead.returncode == 0 and ahead.stderr == ""


def test_jerk_limited_ratio_names_the_no_jerk_bound(tmp_path):
    fit = nurbs(["fit", "samples/figure_eight.yaml"])
    proc = nurbs(
        ["interpolate", "-", "--amax", "5m/s^2", "--jmax", "200m/s^3", "-o", tmp_path / "a.csv"],
        input=fit.stdout,
    )
    assert proc.returncode == 0, proc.stderr
    assert "x the no-jerk bound" in proc.stderr
    proc = nurbs(
        ["interpolate", "-", "--amax", "5m/s^2", "-o", tmp_path / "b.csv"], input=fit.stdout
    )
    assert "x optimum" in proc.stderr
