"""Many jobs in one command, the batch table, and the batch rebuilt from finished folders."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
JOBS = ROOT / "configs" / "jobs"


def _job(tmp: Path, name: str, waypoints: str, extra: str = "") -> Path:
    path = tmp / f"{name}.yaml"
    path.write_text(f"name: {name}\nwaypoints: {waypoints}\nvmax: 400mm/s\namax: 4m/s^2\n{extra}")
    return path


def _six_jobs(tmp: Path) -> list[Path]:
    samples = ROOT / "samples"
    jobs = [
        _job(tmp, "a", str(samples / "pick_place.yaml")),
        _job(tmp, "b", str(samples / "weld_seam.yaml")),
        _job(tmp, "c", str(samples / "square.csv"), "units: mm\n"),
        _job(tmp, "d", str(samples / "figure_eight.yaml")),
        _job(tmp, "e", str(samples / "sharp_corner.yaml")),
        _job(tmp, "bad", str(samples / "pick_place.yaml"), "tol: 5s\n"),
    ]
    return jobs


def test_a_batch_with_one_bad_job_writes_the_others_and_names_it(tmp_path, run_nurbs):
    jobs = _six_jobs(tmp_path)
    out = tmp_path / "out"
    code, stdout, err = run_nurbs(["run", *jobs, "-o", out, "--no-plots", "--jobs", "2"])
    assert code == 2, err
    assert sorted(p.name for p in out.iterdir()) == ["a", "b", "c", "d", "e"]
    for name in "abcde":
        assert (out / name / "summary.json").is_file()
    table = err[err.index(" name ") :]
    assert "bad" in table and "exit 2" in table and "bad: error: " in table and "key 'tol'" in table
    assert table.count(" ok ") == 5
    # one line per finished job (stderr is not a terminal here)
    assert sum(1 for line in err.splitlines() if line.rstrip().endswith("/6]")) == 6


def test_duplicate_names_exit_2_before_any_work(tmp_path, run_nurbs):
    samples = ROOT / "samples"
    one = _job(tmp_path, "same", str(samples / "pick_place.yaml"))
    other = tmp_path / "other.yaml"
    other.write_text(f"name: same\nwaypoints: {samples / 'weld_seam.yaml'}\n")
    code, _, err = run_nurbs(["run", one, other, "-o", tmp_path / "out"])
    assert code == 2 and "both named 'same'" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_quiet_batch_prints_nothing(tmp_path, run_nurbs):
    jobs = _six_jobs(tmp_path)[:2]
    code, stdout, err = run_nurbs(["run", *jobs, "-o", tmp_path / "out", "--no-plots", "-q"])
    assert code == 0 and err == "" and stdout == ""


def test_report_prints_the_table_of_finished_folders(tmp_path, run_nurbs):
    jobs = _six_jobs(tmp_path)[:2]
    out = tmp_path / "out"
    assert run_nurbs(["run", *jobs, "-o", out, "--no-plots", "-q"])[0] == 0
    code, stdout, err = run_nurbs(["report", out / "a", out / "b"])
    assert code == 0 and err == ""
    assert stdout.splitlines()[0].split()[:2] == ["name", "duration"]
    rows = [line.split() for line in stdout.splitlines()[2:]]
    assert [r[0] for r in rows] == ["a", "b"] and all(r[-1] == "ok" for r in rows)
    # a batch's folder stands for the runs inside it; a folder without a summary is exit 2
    assert run_nurbs(["report", out])[1] == stdout
    code, stdout, _ = run_nurbs(["report", out, tmp_path])
    assert code == 2 and "no summary.json" in stdout


def test_the_readme_cluster_example_runs_and_report_rebuilds_the_table(tmp_path):
    """examples/slurm_array.sh as Slurm would run it: one array task per job file."""
    jobs_dir = tmp_path / "jobs"
    jobs_dir.mkdir()
    for job in _six_jobs(tmp_path)[:3]:
        shutil.copy(job, jobs_dir / job.name)
    nurbs = str(Path(sys.executable).parent / "nurbs")
    env = {**os.environ, "NURBS": nurbs}
    for task in range(3):
        proc = subprocess.run(
            ["bash", ROOT / "examples/slurm_array.sh", jobs_dir, tmp_path / "out"],
            env={**env, "SLURM_ARRAY_TASK_ID": str(task)},
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 0, proc.stderr
    proc = subprocess.run([nurbs, "report", tmp_path / "out"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert [line.split()[0] for line in proc.stdout.splitlines()[2:]] == ["a", "b", "c"]


def test_shell_completion_is_offered(run_nurbs):
    code, out, _ = run_nurbs(["--show-completion", "bash"])
    assert code == 0 and "_nurbs_completion" in out and "complete " in out


def test_run_quiet_and_dpi(tmp_path, run_nurbs):
    out = tmp_path / "demo"
    code, stdout, err = run_nurbs(
        ["run", JOBS / "weld_seam.yaml", "-o", out, "--quiet", "--dpi", "50"]
    )
    assert code == 0 and err == "" and stdout == ""
    import matplotlib.image as mpimg

    width = mpimg.imread(out / "plots" / "path.png").shape[1]
    assert width == 550  # 11 in at 50 dpi
