"""`nurbs interpolate` end to end: the CSV layout, stdin/stdout, atomic output,
the summary, and every invalid option combination (exit 2, one line)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from interp_helpers import TOL, VMAX, T, circle_curve

from nurbscli.curve import Fit, fit_waypoints
from nurbscli.io import read_setpoints, write_curve
from nurbscli.job import interpolate
from nurbscli.plan import Limits

NURBS = str(Path(sys.executable).parent / "nurbs")
BEND = np.array(
    [[0.0, 0.0, 0.0], [0.06, 0.0, 0.0], [0.08, 0.015, 0.0], [0.1, 0.0, 0.0], [0.16, 0.0, 0.0]]
)
BEND_CSV = "x,y,z\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in BEND.tolist())
HEADER = "t,u,s,x,y,z,feed,accel,accel_normal,jerk,chord_error"
META_KEYS = [
    "format",
    "name",
    "period",
    "tol",
    "vmax",
    "amax",
    "jmax",
    "scheduler",
    "curve",
    "waypoints",
    "control_points",
]
SUMMARY_KEYS = {
    "scheduler",
    "duration",
    "setpoints",
    "path_length",
    "max_chord_error",
    "max_feed",
    "max_accel",
    "max_jerk",
    "binding_share",
    "time_optimal_bound",
    "ratio_to_optimum",
    "feed_fluctuation",
}


@pytest.fixture
def bend_curve(tmp_path) -> Path:
    path = tmp_path / "bend.yaml"
    write_curve(fit_waypoints(BEND), str(path))
    return path


def split_csv(text: str) -> tuple[list[str], str, np.ndarray]:
    lines = text.splitlines()
    meta = [ln for ln in lines if ln.startswith("#")]
    body = [ln for ln in lines if ln and not ln.startswith("#")]
    rows = np.array([[float(v) for v in ln.split(",")] for ln in body[1:]])
    return meta, body[0], rows


def test_csv_layout_metadata_header_columns(run_nurbs, bend_curve, tmp_path):
    out = tmp_path / "sp.csv"
    code, stdout, stderr = run_nurbs(["interpolate", bend_curve, "-o", out, "--quiet"])
    assert (code, stdout, stderr) == (0, "", "")
    text = out.read_text()
    meta_lines, header, rows = split_csv(text)
    # metadata first, then exactly one header, then numbers only
    lines = text.splitlines()
    assert lines[: len(meta_lines)] == meta_lines and lines[len(meta_lines)] == HEADER
    assert all(ln.startswith("# ") and ": " in ln for ln in meta_lines)
    assert [ln[2:].split(":", 1)[0] for ln in meta_lines] == META_KEYS
    assert meta_lines[0] == "# format: nurbs-setpoints/1"
    assert header == HEADER
    data, meta = read_setpoints(str(out))
    assert list(data) == HEADER.split(",")
    assert meta["period"] == T and meta["tol"] == TOL and meta["vmax"] == VMAX
    assert meta["amax"] is None and meta["jmax"] is None
    assert (
        meta["scheduler"] == "lookahead"
        and meta["curve"] == str(bend_curve)
        and meta["name"] == "bend"
    )
    np.testing.assert_array_equal(meta["waypoints"], BEND)
    # the rows against the in-memory result: t and u round-trip, positions to 1e-10 m
    ref = interpolate(
        fit_waypoints(BEND), Limits(period=T, tol=TOL, vmax=VMAX), bound=False
    ).setpoints
    assert rows.shape == (ref.count, 11)
    np.testing.assert_array_equal(data["t"], ref.t)
    np.testing.assert_array_equal(data["t"], np.arange(ref.count) * T)
    np.testing.assert_array_equal(data["u"], ref.u)
    for k, col in enumerate("xyz"):
        np.testing.assert_allclose(data[col], ref.xyz[:, k], rtol=0, atol=1e-10)
    np.testing.assert_allclose(data["s"], ref.s, rtol=0, atol=1e-10)
    np.testing.assert_allclose(data["chord_error"], ref.chord_error, rtol=1e-8, atol=1e-18)
    np.testing.assert_allclose(data["feed"], ref.feed, rtol=1e-8, atol=1e-15)
    # first row the first waypoint at u = 0, last row exactly the last one at u = 1
    assert data["u"][0] == 0.0 and data["u"][-1] == 1.0
    np.testing.assert_allclose([data["x"][0], data["y"][0], data["z"][0]], BEND[0], atol=1e-11)
    np.testing.assert_allclose([data["x"][-1], data["y"][-1], data["z"][-1]], BEND[-1], atol=1e-11)
    assert data["chord_error"][0] == 0.0 and data["chord_error"].max() <= TOL
    assert np.all(np.diff(data["u"]) > 0) and np.all(np.diff(data["s"]) > 0)


def test_circle_csv_chord_error_column(run_nurbs, tmp_path):
    n_steps = 314
    R = n_steps * VMAX * T / (2 * np.pi)
    path = tmp_path / "circle.yaml"
    fit = Fit(
        curve=circle_curve(R),
        waypoints=np.zeros((0, 3)),
        params=np.zeros(0),
        parametrization="chord",
        end="natural",
    )
    write_curve(fit, str(path))
    code, stdout, _ = run_nurbs(["interpolate", path, "--tol", "100um", "--vmax", "500mm/s", "-q"])
    assert code == 0
    _, header, rows = split_csv(stdout)
    col = header.split(",").index("chord_error")
    assert len(rows) == n_steps + 1
    expected = R * (1 - math.cos(VMAX * T / (2 * R)))
    assert rows[0, col] == 0.0
    np.testing.assert_allclose(rows[1:, col], expected, rtol=1e-3)


def test_pipe_fit_into_interpolate_via_stdin_and_stdout(tmp_path):
    pts = tmp_path / "pts.csv"
    pts.write_text(BEND_CSV)
    fit = subprocess.run([NURBS, "fit", str(pts)], capture_output=True, text=True, timeout=60)
    assert fit.returncode == 0, fit.stderr
    run = subprocess.run(
        [NURBS, "interpolate", "-"], input=fit.stdout, capture_output=True, text=True, timeout=60
    )
    assert run.returncode == 0, run.stderr
    meta, header, rows = split_csv(run.stdout)
    assert header == HEADER
    assert (
        '# curve: "-"' in meta and '# name: "pts"' in meta
    )  # the waypoint file's stem, carried by the curve
    assert rows[0, 1] == 0.0 and rows[-1, 1] == 1.0
    np.testing.assert_allclose(rows[-1, 3:6], BEND[-1], atol=1e-11)
    # one summary line on stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("lookahead:") and "Traceback" not in run.stderr
    # `-o -` is stdout as well, and the same bytes
    again = subprocess.run(
        [NURBS, "interpolate", "-", "-o", "-", "-q"],
        input=fit.stdout,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert again.returncode == 0 and again.stderr == ""
    assert again.stdout == run.stdout


def test_output_file_atomic_and_untouched_by_a_failing_run(run_nurbs, bend_curve, tmp_path):
    out = tmp_path / "new.csv"
    code, _, err = run_nurbs(["interpolate", bend_curve, "-o", out, "--period", "2mm"])
    assert code == 2 and err.startswith("error:")
    assert not out.exists()
    # an existing file survives a failing run unchanged, and no temporary is left behind
    out.write_text("previous\n")
    code, _, _ = run_nurbs(["interpolate", bend_curve, "-o", out, "--tol", "-1um"])
    assert code == 2 and out.read_text() == "previous\n"
    code, _, _ = run_nurbs(["interpolate", tmp_path / "missing.yaml", "-o", out])
    assert code == 2 and out.read_text() == "previous\n"
    code, _, _ = run_nurbs(["interpolate", bend_curve, "-o", out, "-q"])
    assert code == 0 and out.read_text().startswith("# format: nurbs-setpoints/1\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bend.yaml", "new.csv"]


def test_summary_json_and_stderr_line(run_nurbs, bend_curve, tmp_path):
    summary = tmp_path / "summary.json"
    code, stdout, stderr = run_nurbs(
        ["interpolate", bend_curve, "--amax", "5m/s^2", "--summary", summary]
    )
    assert code == 0
    doc = json.loads(summary.read_text())
    assert SUMMARY_KEYS <= set(doc)
    _, header, rows = split_csv(stdout)
    assert doc["setpoints"] == len(rows) and doc["duration"] == rows[-1, 0]
    assert doc["path_length"] == pytest.approx(rows[-1, 2], abs=1e-10)
    assert (
        doc["max_chord_error"] == pytest.approx(rows[:, 10].max(), rel=1e-8)
        and doc["max_chord_error"] <= TOL
    )
    assert doc["ratio_to_optimum"] == pytest.approx(doc["duration"] / doc["time_optimal_bound"])
    assert 1.0 <= doc["ratio_to_optimum"] <= 1.0 + max(0.01, T / doc["time_optimal_bound"])
    assert doc["feed_fluctuation"] <= 1e-6
    assert doc["max_feed"] <= VMAX and doc["max_accel"] <= 5.0 * 1.01
    assert {"vmax", "chord", "amax"} <= set(doc["binding_share"])
    assert rows[0, 6] == 0.0  # at rest with --amax
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("lookahead:")


def test_quiet_silences_stderr(run_nurbs, bend_curve):
    code, stdout, stderr = run_nurbs(["interpolate", bend_curve, "--quiet"])
    assert code == 0 and stderr == "" and stdout.startswith("# format: nurbs-setpoints/1")


def test_jerk_limits_from_the_command_line(run_nurbs, bend_curve, tmp_path):
    out = tmp_path / "j.csv"
    code, _, _ = run_nurbs(
        ["interpolate", bend_curve, "-o", out, "-q", "--amax", "5 m/s2", "--jmax", "200m/s^3"]
    )
    assert code == 0
    data, meta = read_setpoints(str(out))
    assert meta["amax"] == 5.0 and meta["jmax"] == 200.0
    assert data["feed"][0] == 0.0 and data["accel"][0] == 0.0
    assert abs(data["feed"][-1]) <= 1e-9 and abs(data["accel"][-1]) <= 1e-9
    assert np.abs(np.diff(data["s"], 3)).max() / T**3 <= 1.01 * 200.0


def test_paper_scheduler_from_the_command_line(run_nurbs, bend_curve, tmp_path):
    summary = tmp_path / "p.json"
    code, stdout, stderr = run_nurbs(
        ["interpolate", bend_curve, "--scheduler", "paper", "--no-adapt", "--summary", summary]
    )
    assert code == 0
    doc = json.loads(summary.read_text())
    assert doc["scheduler"] == "paper (no adaptation)" and doc["max_chord_error"] > TOL
    meta, header, rows = split_csv(stdout)
    assert header == HEADER and '# scheduler: "paper (no adaptation)"' in meta
    np.testing.assert_array_equal(rows[:, 0], np.arange(len(rows)) * T)
    assert rows[0, 1] == 0.0 and rows[-1, 1] == 1.0
    code, _, _ = run_nurbs(
        ["interpolate", bend_curve, "--scheduler", "paper", "--vstep", "10mm/s", "-q"]
    )
    assert code == 0


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--jmax", "200m/s^3"], "--jmax"),
        (["--scheduler", "paper", "--amax", "5"], "--amax"),
        (["--scheduler", "paper", "--amax", "5", "--jmax", "200"], "--amax"),
        (["--no-adapt"], "--no-adapt"),
        (["--vstep", "5mm/s"], "--vstep"),
        (["--scheduler", "paper", "--vstep", "0"], "--vstep"),
        (["--period", "2mm"], "--period"),
        (["--period", "0ms"], "--period"),
        (["--tol", "-1um"], "--tol"),
        (["--tol", "2"], None),
        (["--scheduler", "bogus"], "--scheduler"),
        (["--vmax", "0"], "--vmax"),
        (["--vmax", "500mm"], "--vmax"),
        (["--amax", "5m/s"], "--amax"),
        (["--amax", "5", "--jmax", "nan"], "--jmax"),
    ],
)
def test_invalid_combinations_exit_2_one_line(run_nurbs, bend_curve, tmp_path, args, needle):
    out = tmp_path / "never.csv"
    code, stdout, stderr = run_nurbs(["interpolate", bend_curve, "-o", out, *args])
    if needle is None:  # --tol 2 (metres) is odd but valid: the run succeeds
        assert code == 0
        return
    assert code == 2, stderr
    assert stdout == ""
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), stderr
    assert needle in lines[0]
    assert "Traceback" not in stderr
    assert not out.exists()


def test_invalid_combination_real_process_no_traceback(bend_curve):
    run = subprocess.run(
        [NURBS, "interpolate", str(bend_curve), "--jmax", "200m/s^3"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 2 and run.stdout == ""
    assert (
        run.stderr.count("\n") == 1 and run.stderr.startswith("error:") and "--amax" in run.stderr
    )


def test_stdin_dash_in_process(run_nurbs, bend_curve):
    code, stdout, _ = run_nurbs(["interpolate", "-", "-q"], stdin=bend_curve.read_text())
    assert code == 0 and '# curve: "-"' in stdout
