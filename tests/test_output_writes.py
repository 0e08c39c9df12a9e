"""Writes that cannot lie (issue 15): every byte checked, the earlier output kept, no leftovers."""

from __future__ import annotations

import os
import subprocess

import pytest
from reliability_helpers import (
    DEMO_JOB,
    HOST,
    NURBS,
    ROOT,
    hidden,
    nurbs,
    own_lines,
    temporaries,
    without_write_permission,
)

from nurbscli.io import check_run_folder, write_text


@pytest.fixture(scope="module")
def curve(tmp_path_factory):
    path = tmp_path_factory.mktemp("curve") / "demo.yaml"
    proc = nurbs(["fit", ROOT / "samples/ffsr_demo.yaml", "-o", path])
    assert proc.returncode == 0, proc.stderr
    return path


def test_a_file_cut_short_by_ulimit_is_exit_1_and_the_earlier_file_stays(tmp_path, curve):
    target = tmp_path / "sp.csv"
    target.write_text("previous\n")
    proc = nurbs(["interpolate", curve, "-o", target, "--quiet"], fsize=20_000)
    assert proc.returncode == 1
    assert own_lines(proc.stderr) == f"error: {target}: could not write: file too large\n"
    assert target.read_text() == "previous\n"
    assert os.listdir(tmp_path) == ["sp.csv"]  # no temporary left


def test_stdout_cut_short_by_ulimit_is_exit_1_naming_stdout(tmp_path, curve):
    with open(tmp_path / "sp.csv", "wb") as out:
        proc = nurbs(["interpolate", curve, "--quiet"], fsize=20_000, stdout=out)
    assert proc.returncode == 1
    assert own_lines(proc.stderr) == "error: <stdout>: could not write: file too large\n"


@pytest.mark.parametrize("command", ["fit", "interpolate"])
def test_dev_full_as_stdout_is_exit_1_no_space_left(curve, command):
    args = ["fit", ROOT / "samples/ffsr_demo.yaml"] if command == "fit" else ["interpolate", curve]
    with open("/dev/full", "wb") as full:
        proc = nurbs([*args, "--quiet"] if command == "interpolate" else args, stdout=full)
    assert proc.returncode == 1
    assert own_lines(proc.stderr) == "error: <stdout>: could not write: no space left on device\n"


def test_a_closed_stdout_is_one_error_line(curve):
    proc = nurbs(["interpolate", curve, "--quiet"], stdout=None, close_stdout=True)
    assert proc.returncode == 2
    assert own_lines(proc.stderr) == (
        "error: <stdout>: cannot write: stdout is closed (expected an open stdout)\n"
    )


def test_dev_full_as_the_output_file_is_exit_1(curve):
    proc = nurbs(["interpolate", curve, "-o", "/dev/full", "--quiet"])
    assert proc.returncode == 1
    assert own_lines(proc.stderr) == "error: /dev/full: could not write: no space left on device\n"


def test_a_crash_at_the_rename_leaves_a_temporary_that_the_next_write_removes(tmp_path, curve):
    target = tmp_path / "sp.csv"
    target.write_text("previous\n")
    crash = nurbs(
        ["interpolate", curve, "-o", target, "--quiet"], extra_env={"NURBS_TEST_CRASH_AT": "rename"}
    )
    assert crash.returncode == 99  # the test hook's os._exit, as a kill -9 there
    (left,) = temporaries(tmp_path)
    assert left.startswith(".sp.csv.nurbs-")
    assert target.read_text() == "previous\n"
    # a temporary of a process that is alive (this one), or of another
    # machine's (whose processes cannot be seen from here), is not touched
    alive = tmp_path / f".other.csv.nurbs-{os.getpid()}-{HOST}-0123abcd.tmp"
    alive.write_text("in the works\n")
    remote = tmp_path / ".other.csv.nurbs-999999999-0000beef-0123abcd.tmp"
    remote.write_text("in the works elsewhere\n")
    proc = nurbs(["interpolate", curve, "-o", target, "--quiet"])
    assert proc.returncode == 0, proc.stderr
    assert temporaries(tmp_path) == sorted([alive.name, remote.name])
    assert target.read_text().startswith("# format: nurbs-setpoints/1")


def test_a_plot_that_fails_on_a_full_disk_leaves_no_empty_folder(tmp_path, curve):
    setpoints = tmp_path / "sp.csv"
    assert nurbs(["interpolate", curve, "-o", setpoints, "--quiet"]).returncode == 0
    out = tmp_path / "plots" / "deep"
    proc = nurbs(["plot", setpoints, "-o", out], fsize=30_000)
    assert proc.returncode == 1
    lines = proc.stderr.decode().splitlines()
    assert len(lines) == 1 and lines[0].endswith("could not write: file too large"), lines
    assert sorted(os.listdir(tmp_path)) == ["sp.csv"]  # neither plots/ nor plots/deep


def test_run_into_the_current_empty_folder(tmp_path):
    here = tmp_path / "here"
    here.mkdir()
    args = ["run", ROOT / "samples/square.csv", "--units", "mm", "-o", ".", "--no-plots"]
    proc = nurbs(args, cwd=here)
    assert proc.returncode == 0, proc.stderr
    assert sorted(os.listdir(here)) == ["curve.yaml", "setpoints.csv", "summary.json"]
    assert hidden(tmp_path) == []


def test_run_into_a_folder_nobody_may_write_is_exit_2(tmp_path):
    prefix = without_write_permission()
    if prefix is None:
        pytest.skip("root without setpriv: the permission bits do not bind")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        cases = {
            "run": ["run", DEMO_JOB, "-o", locked / "out", "--no-plots"],
            "fit": ["fit", ROOT / "samples/ffsr_demo.yaml", "-o", locked / "c.yaml"],
        }
        for command, args in cases.items():
            argv = [*prefix, *NURBS, *map(str, args)]
            proc = subprocess.run(argv, cwd=ROOT, capture_output=True, check=False)
            assert proc.returncode == 2, (command, proc.stderr)
            (line,) = own_lines(proc.stderr).splitlines()
            assert line.startswith(f"error: {locked}/") and "Permission denied" in line, line
        assert os.listdir(locked) == []
    finally:
        locked.chmod(0o755)


def test_the_run_folder_check_puts_back_an_old_folder_a_cut_short_swap_left(tmp_path):
    old = tmp_path / f".out.nurbs-999999999-{HOST}-0123abcd.old"  # no such process
    old.mkdir()
    write_text(old / "summary.json", "{}\n")
    check_run_folder(tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").read_text() == "{}\n"
    assert hidden(tmp_path) == []
