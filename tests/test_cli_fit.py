"""`nurbs fit` end to end: the bad-input corpus, pipelines, output formats, startup."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from nurbscli import __version__
from nurbscli.curve import fit_waypoints
from nurbscli.io import load_curve, load_waypoints

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

BAD = Path(__file__).resolve().parent / "data" / "bad"
CORPUS = sorted(p.name for p in BAD.iterdir())
# A few go through a real subprocess: the dangerous ones and a binary file.
VIA_SUBPROCESS = {"python_tag.yaml", "alias_bomb.yaml", "binary.yaml"}
MARKER = "nurbs_pwned_marker"  # python_tag.yaml would `touch` it in the working folder

SQUARE_CSV = "# mm\nx,y,z\n0,0,0\n100,0,0\n100,100,0\n0,100,50\n"
SQUARE_YAML = "# taught points\nunits: mm\npoints:\n  - [0, 0, 0]\n  - [100, 0, 0]\n  - [100, 100, 0]\n  - [0, 100, 50]\n"


def nurbs_subprocess(args, *, stdin: bytes | None = None, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "nurbscli", *map(str, args)],
        input=stdin,
        capture_output=True,
        cwd=cwd,
        timeout=60,
        check=False,
    )


def assert_one_error_line(err: str, name: str) -> None:
    assert "Traceback" not in err
    # warnings may come first (e.g. CSV metres that look like mm); the error is one line
    lines = [line for line in err.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), err
    assert name in lines[0], err
    assert err.endswith("\n")


def test_corpus_is_big_enough():
    assert len(CORPUS) >= 15


@pytest.mark.parametrize("case", [*CORPUS, "<directory>", "<missing>"])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(case, tmp_path, monkeypatch, run_nurbs):
    if case == "<directory>":
        src = tmp_path / "a_folder.yaml"
        src.mkdir()
    elif case == "<missing>":
        src = tmp_path / "not_there.csv"
    else:
        src = BAD / case
    outdir = tmp_path / "out"
    outdir.mkdir()
    out = outdir / "curve.yaml"
    work = tmp_path / "cwd"
    work.mkdir()
    if case in VIA_SUBPROCESS:
        proc = nurbs_subprocess(["fit", src, "-o", out], cwd=work)
        code, stdout, err = proc.returncode, proc.stdout.decode(), proc.stderr.decode()
    else:
        monkeypatch.chdir(work)
        code, stdout, err = run_nurbs(["fit", src, "-o", out])
    assert code == 2, err
    assert_one_error_line(err, str(src))
    assert stdout == ""
    assert not out.exists()
    assert os.listdir(outdir) == []  # no temporary file either
    assert not (work / MARKER).exists() and os.listdir(work) == []


def test_bad_stdin_is_one_line_naming_stdin(run_nurbs):
    for data in (b"\xff\xfe\x00\x81", b"", b"x,y,z\n0,0,0\n", b"points: [[0, 0, 0], [1, 0]]\n"):
        code, out, err = run_nurbs(["fit", "-"], stdin=data)
        assert code == 2 and out == ""
        assert_one_error_line(err, "<stdin>")


def test_failed_fit_keeps_an_existing_output(tmp_path, run_nurbs):
    out = tmp_path / "curve.yaml"
    out.write_text("previous\n")
    code, _, err = run_nurbs(["fit", BAD / "nan.csv", "-o", out])
    assert code == 2 and err.startswith("error: ")
    assert out.read_text() == "previous\n"


# -- pipelines over stdin and stdout --------------------------------------------------------------
@pytest.mark.parametrize("text", [SQUARE_CSV, SQUARE_YAML], ids=["csv", "yaml"])
def test_stdin_to_stdout_round_trip(text, tmp_path):
    args = ["fit", "-", "--units", "mm"] if text is SQUARE_CSV else ["fit", "-"]
    proc = nurbs_subprocess(args, stdin=text.encode())
    assert proc.returncode == 0, proc.stderr.decode()
    # the square's corners are sharp: the smooth curve strays (spec section 9), nothing else
    assert all("the curve strays" in line for line in proc.stderr.decode().splitlines())
    (tmp_path / "c.yaml").write_bytes(proc.stdout)
    fit = load_curve(str(tmp_path / "c.yaml"))
    pts = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [0, 100, 50]]) * 1e-3
    ref = fit_waypoints(pts)
    np.testing.assert_array_equal(fit.waypoints, pts)
    assert fit.curve.control_points.tobytes() == ref.curve.control_points.tobytes()
    assert fit.curve.knots.tobytes() == ref.curve.knots.tobytes()
    np.testing.assert_allclose(fit.curve(fit.params), pts, atol=1e-15)


def test_stdin_in_process_matches_file(tmp_path, run_nurbs):
    code, out, err = run_nurbs(["fit", "-"], stdin=SQUARE_YAML)
    assert code == 0 and all(line.startswith("warning: <stdin>:") for line in err.splitlines())
    (tmp_path / "a.yaml").write_text(out)
    src = tmp_path / "pts.yaml"
    src.write_text(SQUARE_YAML)
    code, _, _ = run_nurbs(["fit", src, "-o", tmp_path / "b.yaml"])
    assert code == 0
    a = yaml.safe_load((tmp_path / "a.yaml").read_text())
    b = yaml.safe_load((tmp_path / "b.yaml").read_text())
    assert b.pop("name") == "pts" and "name" not in a  # a file's stem names the job
    assert a == b  # format 1: no source or waypoint lines in the file


def test_output_json_and_yaml(tmp_path, run_nurbs):
    src = tmp_path / "pts.csv"
    src.write_text(SQUARE_CSV)
    assert run_nurbs(["fit", src, "--units", "mm", "-o", tmp_path / "c.json"])[0] == 0
    assert run_nurbs(["fit", src, "--units", "mm", "-o", tmp_path / "c.yaml"])[0] == 0
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc["format"] == "nurbs-curve/1" and doc["degree"] == 3 and doc["units"] == "m"
    a, b = load_curve(str(tmp_path / "c.json")), load_curve(str(tmp_path / "c.yaml"))
    for x, y in [
        (a.curve.knots, b.curve.knots),
        (a.curve.control_points, b.curve.control_points),
        (a.curve.weights, b.curve.weights),
    ]:
        assert x.tobytes() == y.tobytes()
    assert sorted(os.listdir(tmp_path)) == ["c.json", "c.yaml", "pts.csv"]


def test_options_reach_the_fit(tmp_path, run_nurbs):
    src = tmp_path / "pts.yaml"
    src.write_text(SQUARE_YAML)
    out = tmp_path / "c.yaml"
    code, _, err = run_nurbs(
        [
            "fit",
            src,
            "--param",
            "centripetal",
            "--end",
            "tangent",
            "--start-tangent",
            "0,0,2",
            "--end-tangent",
            "-1,0,0",
            "-o",
            out,
        ]
    )
    assert code == 0, err
    fit = load_curve(str(out))
    assert (fit.parametrization, fit.end) == ("centripetal", "tangent")
    pts = load_waypoints(str(src))[0]
    total = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
    d = fit.curve.derivatives([0.0, 1.0], 1)[1]
    np.testing.assert_allclose(d, [[0, 0, total], [-total, 0, 0]], rtol=1e-12, atol=1e-14)


def test_two_points_give_a_line(tmp_path, run_nurbs):
    src = tmp_path / "two.csv"
    src.write_text("x,y,z\n0,0,0\n3,4,0\n")
    code, out, _ = run_nurbs(["fit", src])
    assert code == 0
    (tmp_path / "c.yaml").write_text(out)
    fit = load_curve(str(tmp_path / "c.yaml"))
    assert fit.curve.degree == 1 and fit.curve.length == pytest.approx(5.0, rel=1e-15)


def test_start_tangent_needs_end_tangent(tmp_path, run_nurbs):
    src = tmp_path / "pts.csv"
    src.write_text(SQUARE_CSV)
    out = tmp_path / "c.yaml"
    code, stdout, err = run_nurbs(["fit", src, "--start-tangent", "1,0,0", "-o", out])
    assert code == 2 and stdout == ""
    assert_one_error_line(err, "--end tangent")
    assert not out.exists()


@pytest.mark.floor
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["fit"], "nurbs fit"),
        (["fit", "pts.csv", "--bogus"], "--bogus"),
        (["fit", "pts.csv", "--end", "tangent", "--start-tangent", "1,x,0"], "--start-tangent"),
        (["fit", "pts.csv", "--end", "tangent", "--start-tangent", "1,0"], "--start-tangent"),
        (["fit", "pts.csv", "--end", "tangent", "--end-tangent", "0,0,0"], "zero vector"),
        (["fit", "pts.csv", "--param", "foley"], "parametrization"),
        (["fit", "pts.csv", "--end", "loose"], "end condition"),
        (["fit", "pts.csv", "--units", "s"], "--units"),
        (["fit", "pts.csv", "-o", "no/such/folder/c.yaml"], "does not exist"),
        (["frobnicate"], "frobnicate"),
    ],
)
def test_usage_errors_are_one_line_exit_2(args, needle, tmp_path, monkeypatch, run_nurbs):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "pts.csv").write_text(SQUARE_CSV)
    code, out, err = run_nurbs(args)
    assert code == 2 and out == ""
    assert_one_error_line(err, needle)
    assert sorted(os.listdir(tmp_path)) == ["pts.csv"]


def test_samples_fit(repo, tmp_path, run_nurbs):
    samples = sorted([*repo.glob("samples/*.csv"), *repo.glob("samples/*.yaml")])
    assert len(samples) >= 3
    for path in samples:
        units = ["--units", "mm"] if path.suffix == ".csv" else []
        out = tmp_path / (path.stem + ".yaml")
        code, _, err = run_nurbs(["fit", path, *units, "-o", out])
        assert code == 0, (path, err)
        fit = load_curve(str(out))
        numbers = np.array(fit.waypoint_numbers or range(1, len(fit.waypoints) + 1))
        blended = [b.waypoint for b in fit.report.blends] if fit.report else []
        exact = ~np.isin(numbers, blended)  # a blended corner is passed within its tolerance
        np.testing.assert_allclose(
            fit.curve(fit.params[exact]),
            fit.waypoints[exact],
            rtol=0,
            atol=1e-12 * max(1.0, np.ptp(fit.waypoints)),
        )


# -- startup -----------------------------------------------------------------------------
@pytest.mark.floor
def test_help_does_not_import_scipy_or_matplotlib():
    code = (
        "import sys\n"
        "from nurbscli.cli.main import main\n"
        "for argv in (['--help'], ['fit', '--help']):\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit as exc:\n"
        "        assert exc.code in (0, None), exc.code\n"
        "print('scipy' in sys.modules, 'matplotlib' in sys.modules)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.returncode == 0, proc.stderr
    *help_text, last = proc.stdout.strip().splitlines()
    assert last == "False False"
    assert any("fit" in line for line in help_text) and any(
        "--start-tangent" in line for line in help_text
    )


@pytest.mark.floor
def test_version():
    proc = nurbs_subprocess(["--version"])
    assert proc.returncode == 0
    assert proc.stdout.decode().strip() == f"nurbs {__version__}"
    assert proc.stderr == b""


@pytest.mark.floor
def test_unknown_option_through_the_console_script_is_one_line_exit_2():
    """`nurbs fit --bogus`, the installed script as a user runs it: click's usage error
    (reached without any private typer module) becomes one stderr line and exit 2."""
    nurbs = Path(sys.executable).parent / "nurbs"
    proc = subprocess.run(
        [str(nurbs), "fit", "--bogus"], capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), proc.stderr
    assert "--bogus" in lines[0] and "nurbs fit" in lines[0], proc.stderr


def test_the_waypoint_files_own_name_labels_the_curve(tmp_path, run_nurbs):
    """A YAML waypoint file's ``name`` is the curve's name (it was ignored for
    the file's stem); without it the stem names the curve."""
    src = tmp_path / "pp.yaml"
    src.write_text(
        "name: my_pick_place\nunits: mm\npoints:\n  - [400, 0, 200]\n  - [450, 50, 220]\n"
    )
    out = tmp_path / "c.yaml"
    code, _, err = run_nurbs(["fit", src, "-o", out])
    assert code == 0, err
    assert yaml.safe_load(out.read_text())["name"] == "my_pick_place"
    src.write_text("units: mm\npoints:\n  - [400, 0, 200]\n  - [450, 50, 220]\n")
    assert run_nurbs(["fit", src, "-o", out])[0] == 0
    assert yaml.safe_load(out.read_text())["name"] == "pp"
