"""End to end: `nurbs run` on the demo, the fit | interpolate | plot pipeline, failing jobs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from nurbscli.io import read_setpoints

ROOT = Path(__file__).resolve().parent.parent
NURBS = [sys.executable, "-m", "nurbscli"]


def run(args, **kw):
    return subprocess.run(
        NURBS + [str(a) for a in args],
        capture_output=True,
        text=True,
        cwd=kw.pop("cwd", ROOT),
        **kw,
    )


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "ffsr_demo"
    proc = run(["run", ROOT / "configs/jobs/ffsr_demo.yaml", "-o", out])
    assert proc.returncode == 0, proc.stderr
    return out, proc


@pytest.mark.floor
def test_demo_writes_the_full_folder(demo):
    out, proc = demo
    assert (out / "curve.yaml").is_file()
    assert (out / "setpoints.csv").is_file()
    assert (out / "summary.json").is_file()
    names = sorted(p.name for p in (out / "plots").iterdir())
    assert names == [
        "chord_error.png",
        "feedrate.png",
        "joint_velocity.png",
        "joints.png",
        "path.png",
    ]
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1  # the summary line, after the fit's warnings (its bend strays)
    assert "ffsr_demo" in lines[0] and "setpoints" in lines[0]
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")], (
        "no temporary folders left behind"
    )


@pytest.mark.floor
def test_demo_summary_agrees_with_the_csv(demo):
    out, _ = demo
    cols, meta = read_setpoints(str(out / "setpoints.csv"))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["setpoints"] == len(cols["t"])
    assert summary["duration"] == pytest.approx(cols["t"][-1], abs=1e-12)
    assert summary["max_chord_error"] == pytest.approx(cols["chord_error"].max(), rel=1e-6)
    assert summary["max_feed"] == pytest.approx(cols["feed"].max(), rel=1e-6)
    assert summary["max_chord_error"] <= 2e-6
    assert summary["constant_feed"]["max_chord_error"] > 2e-6, (
        "the demo's bend must exceed tol at constant feed (Fig. 7)"
    )
    assert {"q1", "q2", "q3", "q4", "dq1", "ddq4"} <= set(cols)
    assert meta["name"] == "ffsr_demo" and meta["robot"] == "ffsr4"
    for j in range(1, 5):
        ext = summary["joint_extremes"][f"q{j}"]
        assert ext["min"] == pytest.approx(cols[f"q{j}"].min(), abs=1e-9)
        assert ext["max"] == pytest.approx(cols[f"q{j}"].max(), abs=1e-9)
    assert summary["ik_max_residual"] <= 1e-9


def test_demo_joint_rates_within_limits(demo):
    out, _ = demo
    cols, meta = read_setpoints(str(out / "setpoints.csv"))
    T = meta["period"]
    q = np.column_stack([cols[f"q{j}"] for j in range(1, 5)])
    vmax = np.array(meta["joint_vmax"], dtype=float)
    amax = np.array(meta["joint_amax"], dtype=float)
    assert np.all(np.abs(np.diff(q, axis=0)) / T <= 1.01 * vmax)
    assert np.all(np.abs(np.diff(q, 2, axis=0)) / T**2 <= 1.01 * amax)
    x = np.column_stack([cols["x"], cols["y"], cols["z"]])
    assert np.max(np.linalg.norm(np.diff(x, axis=0), axis=1)) / T <= 1.01 * meta["vmax"]
    assert np.max(np.linalg.norm(np.diff(x, 2, axis=0), axis=1)) / T**2 <= 1.01 * meta["amax"]
    assert np.max(np.abs(np.diff(cols["s"], 3))) / T**3 <= 1.01 * meta["jmax"]


def test_pipeline_through_stdin_and_stdout(tmp_path):
    fit = run(["fit", ROOT / "samples/figure_eight.yaml"])
    assert fit.returncode == 0, fit.stderr
    interp = run(["interpolate", "-", "--amax", "5m/s^2", "--quiet"], input=fit.stdout)
    assert interp.returncode == 0, interp.stderr
    assert interp.stdout.startswith("# format: nurbs-setpoints/1")
    plots = run(["plot", "-", "-o", tmp_path / "plots"], input=interp.stdout)
    assert plots.returncode == 0, plots.stderr
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "chord_error.png",
        "feedrate.png",
        "path.png",
    ]


def test_unreachable_job_leaves_no_folder(tmp_path):
    far = tmp_path / "far.yaml"
    far.write_text("units: mm\npoints:\n  - [742, 0, 144]\n  - [900, 0, 300]\n  - [1600, 0, 300]\n")
    job = tmp_path / "job.yaml"
    job.write_text(f"waypoints: {far}\nrobot: {ROOT / 'configs/robots/ffsr4.yaml'}\namax: 5m/s^2\n")
    out = tmp_path / "out" / "far"
    proc = run(["run", job, "-o", out])
    assert proc.returncode == 1, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "Traceback" not in proc.stderr
    assert not out.exists()
    assert not any((tmp_path / "out").iterdir()) if (tmp_path / "out").exists() else True


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ("waypoints: w.yaml\nperiod: 2mm\n", "period"),
        ("waypoints: w.yaml\nvmax: -1\n", "vmax"),
        ("waypoints: w.yaml\nscheduler: fast\n", "scheduler"),
        ("waypoints: w.yaml\njoint_limits: maybe\n", "joint_limits"),
        ("waypoints: w.yaml\nstart_tangent: [1, 2]\n", "start_tangent"),
        ("waypoints: w.yaml\njmax: 200m/s^3\n", "jmax"),
        ("waypoints: w.yaml\nvstep: 5mm/s\n", "vstep"),
        ("waypoints: w.yaml\nscheduler: paper\namax: 5m/s^2\n", "scheduler"),
        ("robot: r.yaml\n", "waypoints"),
        ("waypoints: w.yaml\ncorners: round\n", "corners"),
        ("waypoints: w.yaml\nblend: 1s\n", "blend"),
        ("waypoints: w.yaml\ncorner_angle: 200deg\n", "corner_angle"),
        ("waypoints: w.yaml\ncorner_angle: 5mm\n", "corner_angle"),
        ("waypoints: w.yaml\nfit_tol: -1um\n", "fit_tol"),
        ("waypoints: w.yaml\nangle_units: grad\n", "angle_units"),
    ],
)
def test_bad_job_values_exit_2_naming_the_key(tmp_path, body, key):
    (tmp_path / "w.yaml").write_text("points: [[0, 0, 0], [0.1, 0, 0]]\n")
    job = tmp_path / "job.yaml"
    job.write_text("format: nurbs-job/1\n" + body)
    proc = run(["run", job, "-o", tmp_path / "out"])
    assert proc.returncode == 2, proc.stderr
    assert key in proc.stderr and proc.stderr.startswith("error: ")
    assert not (tmp_path / "out").exists()
    if key != "waypoints":  # a present key is named with its line (the 3rd line)
        assert f"job.yaml:3: key '{key}'" in proc.stderr, proc.stderr


def test_empty_run_file_is_named(tmp_path):
    empty = tmp_path / "job.yaml"
    empty.write_text("")
    proc = run(["run", empty, "-o", tmp_path / "out"])
    assert proc.returncode == 2
    assert "job.yaml: the file is empty (expected a job file" in proc.stderr


def test_an_unknown_job_key_is_exit_2_at_its_line(tmp_path):
    (tmp_path / "w.yaml").write_text("points: [[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0]]\n")
    job = tmp_path / "job.yaml"
    job.write_text("format: nurbs-job/1\nwaypoints: w.yaml\ncolour: blue\n")
    proc = run(["run", job, "-o", tmp_path / "bad", "--no-plots"])
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert line.startswith(f"error: {job}:3: unknown key 'colour' (expected a key of a job file: ")
    assert "did you mean" not in line and not (tmp_path / "bad").exists()
    job.write_text("format: nurbs-job/1\nwaypoints: w.yaml\ntol: 2um\ntol: 3um\n")
    proc = run(["run", job, "-o", tmp_path / "out2", "--no-plots"])
    assert proc.returncode == 0, proc.stderr
    assert "job.yaml:4: key 'tol' given again (first on line 3)" in proc.stderr
    assert (tmp_path / "out2" / "setpoints.csv").is_file()


def test_command_line_overrides_the_job(tmp_path):
    (tmp_path / "w.yaml").write_text("points: [[0, 0, 0], [0.2, 0, 0]]\n")
    job = tmp_path / "job.yaml"
    job.write_text("format: nurbs-job/1\nwaypoints: w.yaml\nvmax: 500mm/s\n")
    proc = run(["run", job, "-o", tmp_path / "out", "--vmax", "100mm/s", "--no-plots"])
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["vmax"] == pytest.approx(0.1)
    assert summary["duration"] == pytest.approx(2.0, abs=0.0021)


def test_fit_keys_of_the_job_and_their_overrides(tmp_path):
    rect = ROOT / "samples" / "rectangle.yaml"
    job = tmp_path / "job.yaml"
    job.write_text(
        f"waypoints: {rect}\ncorners: blend\nblend: 2mm\ncorner_angle: 45deg\namax: 2m/s^2\n"
    )
    proc = run(["run", job, "-o", tmp_path / "out", "--no-plots"])
    assert proc.returncode == 0, proc.stderr
    curve = yaml.safe_load((tmp_path / "out" / "curve.yaml").read_text())
    assert curve["format"] == "nurbs-curve/2"
    assert [b["requested"] for b in curve["fit"]["blends"]] == [pytest.approx(2e-3)] * 3
    proc = run(["run", job, "-o", tmp_path / "out2", "--no-plots", "--corners", "smooth"])
    assert proc.returncode == 0, proc.stderr
    assert "warning: key 'blend' is the tolerance of --corners blend" in proc.stderr
    curve = yaml.safe_load((tmp_path / "out2" / "curve.yaml").read_text())
    assert curve["format"] == "nurbs-curve/1"
    proc = run(["run", job, "-o", tmp_path / "out3", "--fit-tol", "-1mm"])
    assert proc.returncode == 2 and proc.stderr.startswith(
        "error: --fit-tol '-1mm' is not positive"
    )


def test_shorthand_without_a_job_file(tmp_path):
    out = tmp_path / "short"
    proc = run(
        [
            "run",
            ROOT / "samples/ffsr_demo.yaml",
            "--robot",
            ROOT / "configs/robots/ffsr4.yaml",
            "-o",
            out,
            "--no-plots",
        ]
    )
    assert proc.returncode == 0, proc.stderr
    cols, meta = read_setpoints(str(out / "setpoints.csv"))
    assert "q4" in cols and meta["name"] == "ffsr_demo"


def test_units_disagreeing_with_yaml_waypoints_is_exit_2(tmp_path):
    job = tmp_path / "job.yaml"
    job.write_text(f"waypoints: {ROOT / 'samples/ffsr_demo.yaml'}\nunits: m\n")
    proc = run(["run", job, "-o", tmp_path / "out"])
    assert proc.returncode == 2, proc.stderr
    assert "units" in proc.stderr


@pytest.mark.parametrize(
    "job",
    [
        name
        for name in sorted(
            p.name for p in (ROOT / "configs/jobs").glob("*.yaml") if p.stem != "ffsr_demo"
        )
    ],
)
def test_every_shipped_job_runs(tmp_path, job):
    out = tmp_path / "out"
    proc = run(["run", ROOT / "configs/jobs" / job, "-o", out, "--no-plots"])
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["max_chord_error"] <= summary["tol"]
    assert summary["fd_jerk_max"] <= 1.01 * summary["jmax"]


@pytest.mark.parametrize("kind", ["file", "folder_with_files", "device"])
def test_run_refuses_to_replace_what_it_did_not_write(tmp_path, kind):
    if kind == "file":
        target = tmp_path / "afile.txt"
        target.write_text("keep me\n")
    elif kind == "folder_with_files":
        target = tmp_path / "victim"
        target.mkdir()
        (target / "notes.txt").write_text("keep me\n")
    else:
        target = Path("/dev/null")
    proc = run(["run", ROOT / "samples/square.csv", "--units", "mm", "-o", target, "--no-plots"])
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("error: ")
    if kind == "file":
        assert target.read_text() == "keep me\n"
    elif kind == "folder_with_files":
        assert (target / "notes.txt").read_text() == "keep me\n"
    else:
        assert target.is_char_device()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_run_replaces_its_own_previous_folder(tmp_path):
    out = tmp_path / "again"
    for _ in range(2):
        proc = run(["run", ROOT / "samples/square.csv", "--units", "mm", "-o", out, "--no-plots"])
        assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["curve.yaml", "setpoints.csv", "summary.json"]
    assert oct(out.stat().st_mode & 0o777) != oct(0o700)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_long_run_skips_the_constant_feed_comparison_and_says_so(capsys):
    """The comparison is the paper's per-setpoint method: a 1 h program would
    spend a minute and a GB on it, so past 2^18 setpoints it is skipped."""
    from nurbscli.curve import fit_waypoints
    from nurbscli.job import constant_feed_run
    from nurbscli.plan import Limits

    x = np.linspace(0.0, 600.0, 4)  # 600 m at 1 m/s, 2 ms: 3e5 steps
    fit = fit_waypoints(np.column_stack([x, np.zeros(4), np.zeros(4)]))
    assert constant_feed_run(fit, Limits(period=0.002, tol=2e-6, vmax=1.0)) is None
    err = capsys.readouterr().err
    assert "warning: the constant-feed comparison is skipped: 3e+05 setpoints" in err
    short = constant_feed_run(fit, Limits(period=0.002, tol=2e-6, vmax=10.0))
    assert short is not None and short.count > 3e4
