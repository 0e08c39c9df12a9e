"""A quiet stderr (issue 15): no numpy or matplotlib warning beside the one line, plain numbers."""

from __future__ import annotations

import numpy as np
import pytest
from reliability_helpers import ROOT, nurbs

from nurbscli.curve import NurbsCurve
from nurbscli.errors import InputError
from nurbscli.plan import Limits

JOBS = sorted((ROOT / "configs/jobs").glob("*.yaml"))
STRICT = {"PYTHONWARNINGS": "error"}  # any warning would end the run as an internal error


@pytest.mark.parametrize("job", JOBS, ids=lambda p: p.stem)
def test_the_shipped_jobs_print_only_their_line_with_warnings_as_errors(tmp_path, job):
    proc = nurbs(["run", job, "-o", tmp_path / "out"], extra_env=STRICT)
    assert proc.returncode == 0, proc.stderr
    # the fit's own warnings (spec section 9) are lines of their own; nothing else
    (line,) = [x for x in proc.stderr.decode().splitlines() if not x.startswith("warning: ")]
    assert line.startswith(f"{job.stem}: ")


@pytest.fixture(scope="module")
def setpoints(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sp")
    curve, csv = folder / "c.yaml", folder / "sp.csv"
    assert nurbs(["fit", ROOT / "samples/square.csv", "--units", "mm", "-o", curve]).returncode == 0
    assert nurbs(["interpolate", curve, "-o", csv, "--quiet"]).returncode == 0
    return csv.read_text().splitlines()


def header_of(lines):
    return [line for line in lines if line.startswith("#")]


def test_a_header_only_setpoint_file_is_one_error_line(tmp_path, setpoints):
    meta = header_of(setpoints)
    path = tmp_path / "empty.csv"
    path.write_text("\n".join([*meta, setpoints[len(meta)]]) + "\n")
    proc = nurbs(["plot", path, "-o", tmp_path / "plots"])  # loadtxt warned here
    assert proc.returncode == 2
    assert proc.stderr.decode() == (
        f"error: {path}: no rows after the header (expected at least 2 rows of 11)\n"
    )


def test_a_run_of_one_instant_plots_without_matplotlib_warnings(tmp_path, setpoints):
    meta = header_of(setpoints)
    head, row = setpoints[len(meta)], setpoints[len(meta) + 1]
    path = tmp_path / "still.csv"  # two rows at the same t and point: flat axes everywhere
    path.write_text("\n".join([*meta, head, row, row]) + "\n")
    out = tmp_path / "plots"
    proc = nurbs(["plot", path, "-o", out])  # "identical low and high xlims" before
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.decode().splitlines() == [
        str(out / f"{name}.png") for name in ("path", "chord_error", "feedrate")
    ]


def test_messages_show_plain_numbers_not_numpy_reprs():
    cps = np.zeros((4, 3)) + np.arange(4)[:, None]
    with pytest.raises(InputError) as info:
        NurbsCurve(
            degree=3,
            knots=np.array([0, 0, 0, 0, 1, 1, 1, 1.0]),
            control_points=cps,
            weights=np.array([1.0, -2.0, 1.0, 1.0]),
        )
    assert str(info.value) == "weights[1] = -2.0 (expected weights > 0)"
    with pytest.raises(InputError) as info:
        NurbsCurve(
            degree=1,
            knots=np.array([0, 0, 0.6, 0.2, 1, 1.0]),
            control_points=cps,
            weights=np.ones(4),
        )
    assert str(info.value) == (
        "knots[3] = 0.2 < knots[2] = 0.6 (expected a non-decreasing knot vector)"
    )
    with pytest.raises(InputError) as info:
        Limits(period=np.float64(-1.0), tol=2e-6, vmax=0.5)
    assert "np.float64" not in str(info.value) and "-1.0" in str(info.value)
