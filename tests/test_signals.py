"""Signals (formats-2 section 8, issue 15) on real subprocesses with large outputs.

SIGINT, SIGTERM and SIGHUP remove every temporary and exit 130, 143 and 129
with one error line; during a run folder's swap DIR is the old or the new
folder; a broken pipe on stdout is a quiet exit 0 whatever the output's size.
The process is held where it matters through the test-only hook
NURBS_TEST_PAUSE_AT (nurbscli/io/faults.py).
"""

from __future__ import annotations

import json
import signal
import subprocess

import pytest
from reliability_helpers import ROOT, hidden, nurbs, own_lines, start, temporaries, wait_for

SIGNALS = {
    "SIGINT": (signal.SIGINT, 130, "interrupted"),
    "SIGTERM": (signal.SIGTERM, 143, "terminated"),
    "SIGHUP": (signal.SIGHUP, 129, "hung up"),
}
# the demo at a tenth of its feed: about 9400 setpoints, 1.4 MB of CSV
LARGE = ["--vmax", "50mm/s"]
RUN = ["run", ROOT / "samples/ffsr_demo.yaml", "--robot", ROOT / "configs/robots/ffsr4.yaml"]


@pytest.fixture(scope="module")
def curve(tmp_path_factory):
    path = tmp_path_factory.mktemp("curve") / "demo.yaml"
    proc = nurbs(["fit", ROOT / "samples/ffsr_demo.yaml", "-o", path])
    assert proc.returncode == 0, proc.stderr
    return path


def vmax_of(folder) -> float:
    return json.loads((folder / "summary.json").read_text())["vmax"]


@pytest.mark.parametrize("name", SIGNALS)
def test_a_signal_while_a_file_is_written_removes_its_temporary(tmp_path, curve, name):
    sig, code, what = SIGNALS[name]
    out = tmp_path / "out"
    out.mkdir()
    target = out / "sp.csv"
    target.write_text("previous\n")
    mark = tmp_path / "paused"
    proc = start(
        ["interpolate", curve, *LARGE, "-o", target, "--quiet"],
        extra_env={"NURBS_TEST_PAUSE_AT": "rename", "NURBS_TEST_PAUSE_MARK": str(mark)},
    )
    wait_for(mark.exists, proc)
    assert temporaries(out)  # the finished temporary, just before its rename
    proc.send_signal(sig)
    assert proc.wait(timeout=60) == code
    assert own_lines(proc.stderr.read()) == f"error: {what}\n"
    assert hidden(out) == [] and target.read_text() == "previous\n"


@pytest.mark.parametrize("name", SIGNALS)
def test_a_signal_during_a_run_leaves_no_temporary_folder(tmp_path, name):
    sig, code, what = SIGNALS[name]
    out = tmp_path / "out"
    first = nurbs([*RUN, "-o", out, "--no-plots"])
    assert first.returncode == 0, first.stderr
    proc = start([*RUN, *LARGE, "-o", out])
    wait_for(lambda: bool(temporaries(tmp_path)), proc)  # the folder is being filled
    proc.send_signal(sig)
    assert proc.wait(timeout=60) == code
    assert own_lines(proc.stderr.read()) == f"error: {what}\n"
    assert hidden(tmp_path) == []
    assert vmax_of(out) == pytest.approx(0.5)  # the earlier run, untouched


@pytest.mark.parametrize("mode", ["exchange", "two renames"])
def test_a_signal_during_the_swap_leaves_the_old_or_the_new_folder(tmp_path, mode):
    out = tmp_path / "out"
    first = nurbs([*RUN, "-o", out, "--no-plots"])
    assert first.returncode == 0, first.stderr
    mark = tmp_path / "paused"
    hooks = {
        "NURBS_TEST_PAUSE_AT": "swap",
        "NURBS_TEST_PAUSE_MARK": str(mark),
        "NURBS_TEST_PAUSE_SECONDS": "3",  # held back in the fallback: the whole pause
    }
    if mode == "two renames":
        hooks["NURBS_TEST_NO_EXCHANGE"] = "1"
    proc = start([*RUN, "--vmax", "200mm/s", "-o", out, "--no-plots"], extra_env=hooks)
    wait_for(mark.exists, proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143
    assert own_lines(proc.stderr.read()) == "error: terminated\n"
    # the signal came mid-swap: the handler (or, between the fallback's two
    # renames, the end of the held-back stretch) leaves DIR the new folder
    assert vmax_of(out) == pytest.approx(0.2)
    assert hidden(tmp_path) == []


@pytest.mark.parametrize("output", [[], ["-o", "/dev/stdout"]], ids=["stdout", "-o /dev/stdout"])
def test_a_broken_pipe_on_a_large_output_is_a_quiet_exit_0(curve, output):
    proc = start(["interpolate", curve, *LARGE, "--quiet", *output], stdout=subprocess.PIPE)
    assert proc.stdout.readline().startswith(b"# format:")
    proc.stdout.close()  # as `| head -1` does
    assert proc.wait(timeout=300) == 0
    assert own_lines(proc.stderr.read()) == ""


@pytest.mark.parametrize(
    "args",
    [
        ["fit", ROOT / "samples/ffsr_demo.yaml"],
        ["robot", "show", ROOT / "configs/robots/ffsr4.yaml"],
        ["--help"],
    ],
    ids=["fit", "robot show", "help"],
)
def test_a_pipe_closed_before_a_small_output_is_a_quiet_exit_0(args):
    proc = start(args, stdout=subprocess.PIPE)
    proc.stdout.close()  # as `| true` does
    assert proc.wait(timeout=300) == 0
    assert own_lines(proc.stderr.read()) == ""
