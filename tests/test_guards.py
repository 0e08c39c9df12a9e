"""Guards before work (issue 15): a schedule too large is refused at once, values far outside
their physical range are usage errors, and the paper scheduler always moves on."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest
import yaml
from interp_helpers import circle_curve
from reliability_helpers import DEMO_JOB, ROOT, hidden, nurbs

from nurbscli.curve import NurbsCurve
from nurbscli.errors import InfeasibleError
from nurbscli.io import load_curve
from nurbscli.job import RANGES, interpolate, parse_count, parse_limits, planner_settings
from nurbscli.plan import (
    DEFAULT_PLANNER,
    Limits,
    ScheduleTooLarge,
    check_schedule,
    interpolate_paper,
    node_estimate,
    setpoint_estimate,
    shortest_duration,
)

DEMO_LENGTH = 0.8646528767366722  # the demo curve's arc length [m]


@pytest.fixture(scope="module")
def curve(tmp_path_factory):
    path = tmp_path_factory.mktemp("curve") / "demo.yaml"
    proc = nurbs(["fit", ROOT / "samples/ffsr_demo.yaml", "-o", path])
    assert proc.returncode == 0, proc.stderr
    return path


def one_error(proc) -> str:
    """The one error line (after the fit's warnings, which a run prints first)."""
    lines = [x for x in proc.stderr.decode().splitlines() if not x.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


@pytest.mark.parametrize("scheduler", ["lookahead", "paper"])
def test_a_tiny_vmax_is_refused_at_once(curve, scheduler):
    began = time.monotonic()
    proc = nurbs(["interpolate", curve, "--vmax", "1e-6m/s", "--scheduler", scheduler])
    assert proc.returncode == 1 and proc.stdout == b""
    line = one_error(proc)
    assert line.startswith("error: the path needs at least 432326440 setpoints (864.7 mm at --vmax")
    assert "at most 20000000 setpoints" in line and "--max-setpoints N" in line
    assert time.monotonic() - began < 60  # it ran for ever before


def test_run_refuses_the_demo_at_0_02_mm_s_before_planning(tmp_path):
    # 40 s and 10.5 GB before "path needs 5404087 planning nodes" without the guard
    out = tmp_path / "out"
    proc = nurbs(["run", DEMO_JOB, "-o", out, "--vmax", "0.02mm/s"])
    assert proc.returncode == 1
    assert "needs at least 21616323 setpoints" in one_error(proc)
    proc = nurbs(["run", DEMO_JOB, "-o", out, "--vmax", "0.025mm/s"])
    assert proc.returncode == 1
    assert "needs at least 4323265 planning nodes" in one_error(proc)
    assert not out.exists() and hidden(tmp_path) == []


def test_a_grid_denser_than_its_limit_is_refused_before_its_nodes_exist(tmp_path, curve):
    # a weight of 1e-12 bends the curve into a near-cusp whose density asks for
    # 5e11 nodes: "out of memory" before, after the allocation failed. A curve
    # file with it is refused when read (its weights' ratio, issue 15); made in
    # memory, the grid's own guard refuses it before allocating.
    doc = yaml.safe_load(curve.read_text())
    doc["weights"][0] = 1e-12
    bent = tmp_path / "bent.yaml"
    bent.write_text(yaml.safe_dump(doc))
    proc = nurbs(["interpolate", bent, "-o", tmp_path / "sp.csv"])
    assert proc.returncode == 2
    assert one_error(proc) == (
        f"error: {bent}: weights from 1e-12 to 1 span a ratio of 1e+12 "
        "(expected a largest / smallest weight of at most 10000)"
    )
    assert not (tmp_path / "sp.csv").exists()
    fit = load_curve(str(curve))
    c = fit.curve
    weights = np.array(c.weights)
    weights[0] = 1e-12
    bent_curve = NurbsCurve(
        degree=c.degree, knots=c.knots, control_points=c.control_points, weights=weights
    )
    limits = Limits(period=2e-3, tol=2e-6, vmax=0.5)
    with pytest.raises(InfeasibleError, match="planning nodes"):
        interpolate(replace(fit, curve=bent_curve), limits)


def test_the_paper_schedulers_decrement_search_is_guarded(curve):
    proc = nurbs(["interpolate", curve, "--scheduler", "paper", "--vstep", "1e-9m/s"])
    assert proc.returncode == 1
    assert one_error(proc) == (
        "error: --vstep 1e-09 m/s lowers the feed in up to 500000000 steps every servo cycle "
        "(expected at most 10000: a --vstep of at least 5e-05 m/s (--vmax/10000))"
    )


def test_max_setpoints_lowers_and_raises_the_limit(curve, tmp_path):
    out = tmp_path / "sp.csv"
    low = nurbs(["interpolate", curve, "--max-setpoints", "100", "-o", out])
    assert low.returncode == 1 and "at most 100 setpoints" in one_error(low)
    # above the estimate (866 at vmax) but below what the plan needs (873):
    # refused before the samples are allocated
    tight = nurbs(["interpolate", curve, "--max-setpoints", "870", "-o", out])
    assert tight.returncode == 1
    assert one_error(tight).startswith("error: the planned feed needs more than 870 setpoints")
    ok = nurbs(["interpolate", curve, "--max-setpoints", "2e3", "-o", out, "--quiet"])
    assert ok.returncode == 0, ok.stderr
    assert out.is_file()
    bad = nurbs(["interpolate", curve, "--max-setpoints", "1.5"])
    assert bad.returncode == 2
    assert one_error(bad) == (
        "error: --max-setpoints '1.5' is not a whole number >= 1 "
        "(expected a count, e.g. 20000000 or 2e7)"
    )


def test_max_setpoints_is_a_job_key(tmp_path):
    job = tmp_path / "job.yaml"
    job.write_text(f"waypoints: {ROOT / 'samples/square.csv'}\nunits: mm\nmax_setpoints: 10\n")
    proc = nurbs(["run", job, "-o", tmp_path / "out", "--no-plots"])
    assert proc.returncode == 1
    assert (
        "at most 10 setpoints" in one_error(proc)
        and "key 'max_setpoints' N" in proc.stderr.decode()
    )
    job.write_text(f"waypoints: {ROOT / 'samples/square.csv'}\nunits: mm\nmax_setpoints: lots\n")
    proc = nurbs(["run", job, "-o", tmp_path / "out", "--no-plots"])
    assert proc.returncode == 2
    assert one_error(proc).startswith(f"error: {job}:3: key 'max_setpoints' 'lots' is not a whole")


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--tol", "1e-300"],
            "error: --tol '1e-300' is below 1e-12 m (expected at least 1e-12 m: below 1e-12 m a "
            "chord error is round-off of the coordinates)",
        ),
        (
            ["--period", "1e-300"],
            "error: --period '1e-300' is below 1e-06 s (expected at least 1e-06 s: a servo "
            "period from 1 us to 10 s)",
        ),
        (
            ["--amax", "5m/s^2", "--jmax", "1e-300"],
            "error: --jmax '1e-300' is below 1e-06 m/s^3 (expected at least 1e-06 m/s^3: a jerk "
            "from 1 um/s^3 to 1e9 m/s^3)",
        ),
        (
            ["--vmax", "1e300m/s"],
            "error: --vmax '1e300m/s' is above 1000 m/s (expected at most 1000 m/s: a path speed "
            "from 1 nm/s to 1 km/s (no manipulator moves a tool faster))",
        ),
    ],
    ids=["tol", "period", "jmax", "vmax"],
)
def test_values_far_outside_physical_ranges_are_exit_2(curve, args, message):
    proc = nurbs(["interpolate", curve, *args])  # internal errors before
    assert proc.returncode == 2
    assert one_error(proc) == message


def test_job_keys_share_the_ranges(tmp_path):
    job = tmp_path / "job.yaml"
    job.write_text(f"waypoints: {ROOT / 'samples/square.csv'}\nunits: mm\ntol: 1.0e-300\n")
    proc = nurbs(["run", job, "-o", tmp_path / "out", "--no-plots"])
    assert proc.returncode == 2
    assert one_error(proc).startswith(f"error: {job}:3: key 'tol' 1e-300 is below 1e-12 m")


def test_the_ranges_hold_what_the_tool_ships():
    assert set(RANGES) == {"period", "tol", "vmax", "amax", "jmax", "vstep", "wmax", "alphamax"}
    limits = parse_limits(
        period="2ms", tol="2um", vmax="500mm/s", amax="5m/s^2", jmax="200m/s^3", label=str
    )
    assert limits.period == 2e-3
    assert parse_count("2e7", "max_setpoints") == 20_000_000 == parse_count(20_000_000, "n")
    assert planner_settings(None) is DEFAULT_PLANNER
    assert planner_settings("5").max_setpoints == 5


def test_the_estimates_are_lower_bounds_of_what_the_planner_does():
    limits = Limits(period=2e-3, tol=2e-6, vmax=0.5, amax=5.0, jmax=200.0)
    duration, field = shortest_duration(DEMO_LENGTH, limits)
    assert field == "vmax" and duration == pytest.approx(DEMO_LENGTH / 0.5)
    assert duration < 1.880  # the demo's planned duration
    count, _ = setpoint_estimate(DEMO_LENGTH, limits)
    assert count < 941  # its setpoints
    slow = replace(limits, amax=1e-3)  # 2 sqrt(L/amax) = 58.8 s
    assert shortest_duration(DEMO_LENGTH, slow)[1] == "amax"
    jerky = replace(limits, jmax=1e-4)  # (32 L / jmax)^(1/3) = 65.2 s
    assert shortest_duration(DEMO_LENGTH, jerky)[1] == "jmax"
    assert node_estimate(DEMO_LENGTH, limits) == 800  # 400 a path at least, twice for the bound
    fine = replace(limits, vmax=1e-3)  # a node every 8 servo steps, twice as fine for the bound
    assert node_estimate(DEMO_LENGTH, fine) == pytest.approx(2 * DEMO_LENGTH / (8 * 1e-3 * 2e-3))
    with pytest.raises(ScheduleTooLarge, match="setpoints"):
        check_schedule(DEMO_LENGTH, limits, replace(DEFAULT_PLANNER, max_setpoints=100))


def test_the_paper_scheduler_always_moves_on():
    # vstep = vmax/3 less a hair: three decrements leave the feed at ~3e-12 m/s,
    # and on this 1 mm circle the estimate never fits, so without a slowest
    # feed the loop would take about 1e12 cycles
    limits = Limits(period=2e-3, tol=2e-6, vmax=0.5)
    vstep = 0.5 / 3 - 1e-12
    sp = interpolate_paper(circle_curve(1e-3), limits, vstep=vstep)
    assert sp.feed.min() == pytest.approx(vstep / 2)
    assert len(sp.t) < 100
    with pytest.raises(ScheduleTooLarge, match="the paper scheduler needs more than 10 setpoints"):
        interpolate_paper(
            circle_curve(1e-3),
            limits,
            vstep=vstep,
            settings=replace(DEFAULT_PLANNER, max_setpoints=10),
        )
    assert np.all(np.diff(sp.u) > 0)
