"""Issue 18: a long run read chunk by chunk gives the bytes and the summary of one chunk.

A job with stops, a dwell, the approach move and a UR5 is interpolated with
tiny chunks (a handful of rows, so every boundary case is crossed: chunks
of one row, pieces and dwells across chunks) and with one chunk; every
output format and the summary must be identical, byte for byte. So must
the oriented pick-and-place (taught orientation, stops, the angular limits
checked per chunk, the approach rows with their orientation), and a
rest-to-rest reorientation at a stop (the turn's rows after the stop, with
their orientation and joints, across chunks).
"""

from __future__ import annotations

import json
import tracemalloc
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from nurbscli.curve import FitOptions, fit_waypoints
from nurbscli.io import load_robot, setpoint_file_pieces
from nurbscli.job import fit_file, interpolate, resolve_start
from nurbscli.modes import SetpointFormat
from nurbscli.plan import DEFAULT_PLANNER, AngularLimits, Limits, SetpointRows, Setpoints
from nurbscli.robot import tool_positions

ROOT = Path(__file__).resolve().parents[1]
LIMITS = Limits(period=0.002, tol=2e-6, vmax=0.25, amax=2.0, jmax=50.0)


def _run(chunk: int, **kw):
    rng = np.random.default_rng(18)
    fit = fit_file(str(ROOT / "samples" / "taught_program.yaml"), FitOptions())
    robot = load_robot(str(ROOT / "configs" / "robots" / "ur5.yaml"))
    q0 = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0]) + rng.uniform(-0.05, 0.05, 6)
    start = resolve_start(robot, start_q=list(q0), approach=True)
    # tiny chunks spill their pieces to the temporary file beyond 4 chunks
    settings = replace(DEFAULT_PLANNER, chunk_rows=chunk, memory_rows=min(4 * chunk, 2**19))
    return interpolate(fit, LIMITS, robot=robot, start=start, settings=settings, **kw)


def _oriented(chunk: int):
    """The shipped oriented pick-and-place (its job's limits), from a start with the approach."""
    path = ROOT / "samples" / "ur5_pick_place_oriented.csv"
    fit = fit_file(str(path), FitOptions(), units="mm", angle_units="deg")
    robot = load_robot(str(ROOT / "configs" / "robots" / "ur5.yaml"))
    start = resolve_start(robot, start_q=[0.1, -1.6, 1.5, -1.5, -1.6, 0.2], approach=True)
    angular = AngularLimits(wmax=np.radians(60.0), alphamax=np.radians(300.0))
    settings = replace(DEFAULT_PLANNER, chunk_rows=chunk)
    return interpolate(
        fit,
        LIMITS,
        robot=robot,
        start=start,
        settings=settings,
        orientation="taught",
        angular=angular,
    )


def _bytes(result, fmt) -> bytes:
    return b"".join(setpoint_file_pieces(fmt, result.rows, result.meta))


@pytest.fixture(scope="module")
def runs():
    return _run(2**20), _run(5)


@pytest.mark.parametrize("fmt", list(SetpointFormat))
def test_tiny_chunks_write_the_bytes_of_one_chunk(runs, fmt):
    whole, chunked = runs
    assert whole.meta.stops and whole.summary.dwell_total > 0 and whole.meta.approach_rows
    assert _bytes(chunked, fmt) == _bytes(whole, fmt)


def test_tiny_chunks_give_the_summary_of_one_chunk(runs):
    whole, chunked = runs
    doc = json.dumps(whole.summary.to_dict(), indent=2)
    assert json.dumps(chunked.summary.to_dict(), indent=2) == doc
    assert chunked.rows.count == whole.rows.count == whole.setpoints.count


@pytest.fixture(scope="module")
def oriented():
    return _oriented(2**20), _oriented(5)


@pytest.mark.parametrize("fmt", list(SetpointFormat))
def test_an_oriented_run_in_tiny_chunks_writes_the_bytes_of_one_chunk(oriented, fmt):
    whole, chunked = oriented
    assert whole.meta.stops and whole.meta.approach_rows and whole.setpoints.quat is not None
    assert _bytes(chunked, fmt) == _bytes(whole, fmt)


def test_an_oriented_run_in_tiny_chunks_gives_the_summary_of_one_chunk(oriented):
    whole, chunked = oriented
    doc = whole.summary.to_dict()
    assert doc["max_orientation_residual"] is not None and doc["fd_omega_max"] > 0
    assert {"wmax", "alphamax"} <= set(doc["binding_share"])
    assert json.dumps(chunked.summary.to_dict(), indent=2) == json.dumps(doc, indent=2)


# tests/test_reorientation.py's MERGED: two waypoints 0.1 um apart taught 90 deg
# apart about the vertical, merged into one stop with a turn.
MERGED = """# format: nurbs-waypoints/2
x,y,z,roll,pitch,yaw
-450,-300,350,180,0,90
-450,-300,250,180,0,90
-450,-200,250,180,0,90
-450,-199.9999999,250,180,0,180
-450,-100,250,180,0,180
-450,-100,350,180,0,180
"""


def _turning(tmp: Path, chunk: int):
    """tests/test_reorientation.py's merged waypoints: a 90 deg turn at the stop,
    under wmax/alphamax and the UR5's joints, from a start with the approach."""
    path = tmp / "merged.csv"
    path.write_text(MERGED)
    fit = fit_file(str(path), FitOptions(), units="mm", angle_units="deg")
    robot = load_robot(str(ROOT / "configs" / "robots" / "ur5.yaml"))
    start = resolve_start(robot, start_q=[0.1, -1.6, 1.5, -1.5, -1.6, 0.2], approach=True)
    angular = AngularLimits(wmax=np.radians(60.0), alphamax=np.radians(300.0))
    settings = replace(DEFAULT_PLANNER, chunk_rows=chunk)
    limits = Limits(period=0.002, tol=2e-6, vmax=0.25, amax=2.0)
    return interpolate(fit, limits, robot=robot, start=start, settings=settings, angular=angular)


@pytest.fixture(scope="module")
def turning(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("turning")
    return _turning(tmp, 2**20), _turning(tmp, 5)


@pytest.mark.parametrize("fmt", list(SetpointFormat))
def test_a_turn_at_a_stop_in_tiny_chunks_writes_the_bytes_of_one_chunk(turning, fmt):
    whole, chunked = turning
    (rows,) = whole.plan.turn_rows
    assert len(rows) > 10 and whole.meta.stops and whole.meta.approach_rows
    assert [r.tolist() for r in chunked.plan.turn_rows] == [rows.tolist()]
    assert _bytes(chunked, fmt) == _bytes(whole, fmt)


def test_a_turn_at_a_stop_in_tiny_chunks_gives_the_summary_of_one_chunk(turning):
    whole, chunked = turning
    doc = whole.summary.to_dict()
    assert doc["fd_omega_max"] > 0 and doc["time_optimal_bound"] > 0
    assert json.dumps(chunked.summary.to_dict(), indent=2) == json.dumps(doc, indent=2)
    sp = whole.setpoints
    turn = whole.plan.turn_rows[0] + whole.meta.approach_rows
    assert np.all(sp.feed[turn] == 0) and np.all(sp.omega[turn[1:-1]] > 0)
    assert np.all(np.abs(np.diff(sp.q[turn], axis=0)).max(axis=0) > 0)


def test_a_chunked_plan_spills_and_reads_back_the_same_rows(runs):
    whole, chunked = runs
    assert len(list(chunked.rows.chunks())) > 100
    a, b = whole.setpoints, chunked.setpoints
    for name, col in a.columns().items():
        np.testing.assert_array_equal(b.columns()[name], col, err_msg=name)


def test_rows_stay_in_memory_up_to_their_budget_then_spill_all_of_them():
    rng = np.random.default_rng(31)
    parts = [_random_setpoints(rng, n) for n in (3, 4, 5, 2)]
    rows = SetpointRows(keep_rows=7)
    rows.append((parts[0], None))
    rows.append((parts[1], None))
    assert not rows.spilled and rows.count == 7
    rows.append((parts[2], None))
    rows.append((parts[3], None))
    assert rows.spilled and rows.count == 14
    for _ in range(2):  # read back as often as asked
        back = list(rows.chunks())
        assert [b.count for b in back] == [3, 4, 5, 2]
        for got, want in zip(back, parts, strict=True):
            for name, col in want.columns().items():
                np.testing.assert_array_equal(got.columns()[name], col, err_msg=name)
    rows.close()


def _random_setpoints(rng, n: int) -> Setpoints:
    one = {k: rng.standard_normal(n) for k in ("t", "u", "s", "feed", "accel", "jerk")}
    return Setpoints(
        **one, xyz=rng.standard_normal((n, 3)), accel_normal=np.ones(n), chord_error=np.zeros(n)
    )


def _peak(length: float, chunk: int) -> int:
    """tracemalloc's peak [bytes] while a line of ``length`` [m] is interpolated and written."""
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, length, 6)
    points = np.column_stack([x, 0.01 * rng.standard_normal(6), np.zeros(6)])
    fit = fit_waypoints(points)
    limits = Limits(period=0.002, tol=2e-6, vmax=0.5)
    settings = replace(DEFAULT_PLANNER, chunk_rows=chunk)
    tracemalloc.start()
    try:
        result = interpolate(fit, limits, settings=settings, bound=False)
        for _ in setpoint_file_pieces(SetpointFormat.CSV, result.rows, result.meta):
            pass
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_memory_does_not_grow_with_the_rows():
    """2e5 setpoints and 4 times as many, chunks of 2^14 rows: only the plan
    grows with the path (its grid has a node per 8 rows: ~60 bytes a row
    measured), not the rows (their columns alone are 88 bytes a row, the
    whole run in memory some 700)."""
    small = _peak(200.0, 2**14)  # 2e5 rows at 0.5 m/s, 2 ms
    large = _peak(800.0, 2**14)
    rows = 6e5  # the rows the large one has more
    assert (large - small) / rows < 120, (small, large)


def test_the_interpolation_progress_shows_on_a_terminal_only_and_counts_the_rows(monkeypatch):
    import io
    import time

    from nurbscli.job import interpolate_progress

    result = interpolate(fit_waypoints(np.eye(3)), LIMITS, bound=False)
    with interpolate_progress(io.StringIO()) as progress:
        assert progress.progress is None and progress.rows(result.rows) is result.rows

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    with interpolate_progress(Terminal(), quiet=True) as progress:
        assert progress.rows(result.rows) is result.rows  # --quiet: no bar
    monkeypatch.setattr("nurbscli.job.progress_bar.PROGRESS_DELAY", 0.05)
    with interpolate_progress(Terminal()) as progress:
        # planning past the delay: the bar appears (rich, on stderr; its first
        # import on the timer's thread may take a while on a loaded machine)
        deadline = time.monotonic() + 10.0
        while progress.progress is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert progress.progress is not None
        rows = progress.rows(result.rows)
        assert sum(sp.count for sp in rows.chunks()) == rows.count == result.rows.count
        assert progress.done == progress.total == result.rows.count
    assert progress.closed
    with interpolate_progress(Terminal()) as quick:
        quick("planning", 1, 1)  # shorter than the delay: never a bar
    assert quick.progress is None


def test_a_re_planned_joint_jerk_run_in_tiny_chunks_gives_the_samples_of_one_chunk():
    """A Puma 560 path with joint vmax/amax/jmax and the tangential jerk limit:
    the joint checks re-plan it, and the jerk repair cannot meet the lowered
    limits from the previous plan's borders, so the plan is made afresh (it
    raised before). Tiny chunks give the same samples, within the limits."""
    robot = load_robot(str(ROOT / "configs" / "robots" / "puma560.yaml"))
    tight = {"vmax": np.deg2rad(45), "amax": np.deg2rad(120), "jmax": np.deg2rad(1500)}
    robot = replace(robot, joints=tuple(replace(j, **tight) for j in robot.joints))
    rng = np.random.default_rng(3)
    q = robot.home + rng.normal(0.0, 0.2, (5, robot.n)) * np.array([1, 0.5, 0.5, 1, 0.5, 1])
    fit = fit_waypoints(tool_positions(robot, np.clip(q, robot.lower + 0.2, robot.upper - 0.2)))
    limits = Limits(period=0.002, tol=1e-4, vmax=1.0, amax=5.0, jmax=100.0)
    whole = interpolate(fit, limits, robot=robot)
    tiny = replace(DEFAULT_PLANNER, chunk_rows=7, memory_rows=20)
    chunked = interpolate(fit, limits, robot=robot, settings=tiny)
    assert [p.rounds for p in whole.plan.plans] == [p.rounds for p in chunked.plan.plans]
    assert min(p.rounds for p in whole.plan.plans) > 1
    a, b = whole.setpoints, chunked.setpoints
    for name, col in a.columns().items():
        np.testing.assert_array_equal(b.columns()[name], col, err_msg=name)
    T = limits.period
    assert (np.abs(np.diff(a.q, axis=0)) / T <= 1.01 * robot.vmax).all()
    assert (np.abs(np.diff(a.q, 2, axis=0)) / T**2 <= 1.01 * robot.amax).all()
    assert (np.abs(np.diff(a.q, 3, axis=0)) / T**3 <= 1.01 * robot.jmax).all()
