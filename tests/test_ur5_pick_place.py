"""Issue 12's done criterion on the shipped UR5 pick-and-place job.

The pick and the place reverse the path; the fit makes each a stop. The
run must never go below a taught pick or place height, land a setpoint on
each, and take at most 1.10x the sum of the rest-to-rest optima of its
pieces plus one period per piece. The reference here (tests/references.py,
independent of the planner) leaves out the jerk and the joint limits: it is
a lower bound of the true reference, so the criterion checked is stricter.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from references import optimum

from nurbscli.io import load_curve, parse_setpoints

JOB = "configs/jobs/ur5_pick_place.yaml"
PICK = np.array([-0.450, -0.300, 0.160])
PLACE = np.array([-0.450, 0.300, 0.160])


@pytest.fixture(scope="module")
def ur5_run(tmp_path_factory):
    from nurbscli.cli import main

    out = tmp_path_factory.mktemp("ur5pp") / "out"
    with pytest.raises(SystemExit) as info:
        main(["run", JOB, "-o", str(out), "--no-plots", "--quiet"])
    assert info.value.code in (0, None)
    return out


def test_never_below_the_pick_or_the_place_and_a_setpoint_on_each(ur5_run):
    path = ur5_run / "setpoints.csv"
    columns, _ = parse_setpoints(path.read_text(), str(path))
    xyz = np.column_stack([columns[k] for k in ("x", "y", "z")])
    assert xyz[:, 2].min() >= PICK[2] - 1e-12
    for taught in (PICK, PLACE):
        assert np.linalg.norm(xyz - taught, axis=1).min() <= 1e-9


def test_duration_within_1_10_of_the_pieces_rest_to_rest_optima(ur5_run):
    summary = json.loads((ur5_run / "summary.json").read_text())
    fit = load_curve(str(ur5_run / "curve.yaml"))
    curve = fit.curve
    stops_s = [float(curve.arc_length(np.array([st.u]))[0]) for st in fit.interior_stops]
    assert len(stops_s) == 2
    # rest at the ends and at both stops: the sum of the three pieces' optima
    reference = optimum(curve, tol=2e-6, period=2e-3, vmax=0.25, amax=2.0, stops_s=stops_s)
    pieces = len(stops_s) + 1
    assert summary["duration"] <= 1.10 * (reference + pieces * 2e-3)
