"""The run folder's swap (issue 15): DIR whole at every instant, a crash repaired by the next run.

The faults come through the test-only hooks of nurbscli/io/faults.py:
NURBS_TEST_CRASH_AT=swap (os._exit between the swap's steps),
NURBS_TEST_EIO_AT=swap (the swap's rename fails with EIO) and
NURBS_TEST_NO_EXCHANGE=1 (the two-rename fallback instead of renameat2).
"""

from __future__ import annotations

import json
import signal

import pytest
from reliability_helpers import ROOT, hidden, nurbs, own_lines, start, temporaries, wait_for

SQUARE = ["run", ROOT / "samples/square.csv", "--units", "mm", "--no-plots"]
MODES = {"exchange": {}, "two renames": {"NURBS_TEST_NO_EXCHANGE": "1"}}


def vmax_of(folder) -> float:
    return json.loads((folder / "summary.json").read_text())["vmax"]


def run_into(out, vmax: str, **extra_env):
    return nurbs([*SQUARE, "-o", out, "--vmax", vmax], extra_env=extra_env)


@pytest.fixture
def old_run(tmp_path):
    out = tmp_path / "out"
    proc = run_into(out, "100mm/s")
    assert proc.returncode == 0, proc.stderr
    assert vmax_of(out) == pytest.approx(0.1)
    return out


@pytest.mark.parametrize("mode", MODES)
def test_a_crash_mid_swap_leaves_a_state_the_next_run_repairs(tmp_path, old_run, mode):
    out = old_run
    crash = run_into(out, "200mm/s", NURBS_TEST_CRASH_AT="swap", **MODES[mode])
    assert crash.returncode == 99
    if mode == "exchange":  # one system call: DIR is already the new folder
        assert vmax_of(out) == pytest.approx(0.2)
        (left,) = temporaries(tmp_path)
        assert left.endswith(".tmp")  # the old folder, under its temporary name
    else:  # between the two renames: DIR missing, the old folder whole beside it
        assert not out.exists()
        (old,) = [n for n in temporaries(tmp_path) if n.endswith(".old")]
        assert vmax_of(tmp_path / old) == pytest.approx(0.1)
    proc = run_into(out, "300mm/s")
    assert proc.returncode == 0, proc.stderr
    assert vmax_of(out) == pytest.approx(0.3)
    assert hidden(tmp_path) == []


def test_a_failing_run_after_a_cut_short_swap_still_puts_the_old_folder_back(tmp_path, old_run):
    out = old_run
    run_into(out, "200mm/s", NURBS_TEST_CRASH_AT="swap", NURBS_TEST_NO_EXCHANGE="1")
    assert not out.exists()
    proc = nurbs([*SQUARE, "-o", out, "--jmax", "200m/s^3"])  # fails after the folder check
    assert proc.returncode == 2
    assert vmax_of(out) == pytest.approx(0.1)
    assert hidden(tmp_path) == []


@pytest.mark.parametrize("mode", MODES)
def test_an_io_error_at_the_swap_keeps_the_old_folder(tmp_path, old_run, mode):
    out = old_run
    proc = run_into(out, "200mm/s", NURBS_TEST_EIO_AT="swap", **MODES[mode])
    assert proc.returncode == 1
    assert own_lines(proc.stderr) == f"error: {out}: could not write: input/output error\n"
    assert vmax_of(out) == pytest.approx(0.1)
    assert hidden(tmp_path) == []


def test_kill_9_mid_run_leaves_a_temporary_the_next_run_removes(tmp_path, old_run):
    out = old_run
    proc = start(
        [*SQUARE[:-1], "-o", out, "--vmax", "200mm/s"],
        extra_env={"NURBS_TEST_PAUSE_AT": "rename"},  # the first file of the folder
    )
    wait_for(lambda: any(n.endswith(".tmp") for n in temporaries(tmp_path)), proc)
    proc.send_signal(signal.SIGKILL)
    assert proc.wait(timeout=60) == -signal.SIGKILL
    assert temporaries(tmp_path)  # nothing can clean up after kill -9 ...
    assert vmax_of(out) == pytest.approx(0.1)
    again = run_into(out, "300mm/s")
    assert again.returncode == 0, again.stderr
    assert hidden(tmp_path) == []  # ... but the next run does
    assert vmax_of(out) == pytest.approx(0.3)
