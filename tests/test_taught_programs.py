"""Taught programs end to end: waypoint format 2, the preprocessing's warnings, curve format 2."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from nurbscli.errors import InputError, WaypointError
from nurbscli.io import curve_from_document, dump_curve, load_curve, load_program

MM = 1e-3
BAD = Path(__file__).resolve().parent / "data" / "bad"

PROGRAM = """\
format: nurbs-waypoints/2
name: cell_3
units: mm
points:
  - [400, 0, 300]
  - {p: [500, 0, 300], stop: true, name: corner}
  - {p: [500, 100, 300], dwell: 0.5s}
  - {p: [420, 120, 310], feed: 100mm/s}
  - {p: [400, 200, 300], feed: 50}
  - {p: [300, 200, 300], blend: 2}
  - [300, 300, 300]
"""


def write(tmp_path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def fit_to(run_nurbs, tmp_path, src, *args, name="c.yaml"):
    out = tmp_path / name
    code, _, err = run_nurbs(["fit", src, "-o", out, *args])
    assert code == 0, err
    return out, err


# -- waypoint format 2 ----------------------------------------------------------------------
def test_yaml_format_2_reads_every_attribute_in_si_with_its_line(tmp_path):
    loaded = load_program(write(tmp_path, "p.yaml", PROGRAM))
    p = loaded.program
    assert loaded.version == 2 and loaded.lines.tolist() == [5, 6, 7, 8, 9, 10, 11]
    np.testing.assert_allclose(p.points[1], [0.5, 0, 0.3], rtol=1e-15)
    assert p.stop.tolist()[:2] == [pytest.approx(np.nan, nan_ok=True), 1.0]
    assert p.dwell[2] == 0.5 and np.isnan(p.dwell[[0, 1, 3]]).all()
    np.testing.assert_allclose(p.feed[[3, 4]], [0.1, 0.05], rtol=1e-15)  # bare: file units per s
    assert p.blend[5] == pytest.approx(2 * MM, rel=1e-15)  # bare: file units
    assert p.names[1] == "corner" and p.orientation is None


def test_csv_format_line_enables_the_attribute_columns(tmp_path):
    text = "# format: nurbs-waypoints/2\nx,y,z,stop,dwell,feed,blend\n0,0,0,,,,\n100,0,0,1,,,\n100,100,0,,0.25,,\n0,100,0,,,20,\n0,200,0,0,,,3\n0,300,0,,,,\n"
    loaded = load_program(write(tmp_path, "p.csv", text), "mm")
    p = loaded.program
    assert loaded.version == 2 and loaded.lines.tolist() == [3, 4, 5, 6, 7, 8]
    assert p.stop[1] == 1.0 and p.stop[4] == 0.0 and np.isnan(p.stop[[0, 2, 3, 5]]).all()
    assert p.dwell[2] == 0.25
    assert p.feed[3] == pytest.approx(0.02, rel=1e-15)  # mm/s
    assert p.blend[4] == pytest.approx(3 * MM, rel=1e-15)


def test_csv_attribute_columns_without_the_format_line_are_ignored(tmp_path):
    # a setpoint CSV fed back as waypoints: its feed column is not read as feeds
    text = "# format: nurbs-setpoints/1\nt,x,y,z,feed,stop\n0,0,0,0,-3,maybe\n1,0.1,0,0,0,2\n"
    loaded = load_program(write(tmp_path, "sp.csv", text))
    assert loaded.version == 1 and np.isnan(loaded.program.feed).all()
    assert np.isnan(loaded.program.stop).all()


def test_csv_orientation_columns_in_degrees_are_read_and_kept(tmp_path):
    text = "# format: nurbs-waypoints/2\nx,y,z,roll,pitch,yaw\n0,0,0,,,\n1,0,0,0,90,0\n2,0,0,,,\n"
    program = load_program(write(tmp_path, "o.csv", text), angle_units="deg").program
    np.testing.assert_allclose(program.orientation[1], [np.sqrt(0.5), 0, np.sqrt(0.5), 0])
    assert program.oriented.tolist() == [1]


def test_an_oriented_waypoint_makes_the_fit_taught(tmp_path, run_nurbs):
    """Orientations are fitted (issue 14): the curve holds the mode and one
    scalar-first quaternion per waypoint, the gaps filled from the given one."""
    out = tmp_path / "c.yaml"
    code, _, err = run_nurbs(["fit", BAD.parent / "orientation.yaml", "-o", out])
    assert code == 0, err
    doc = yaml.safe_load(out.read_text())
    assert doc["orientation"] == "taught"
    q = np.array(doc["orientations"])
    assert q.shape == (3, 4)
    s = np.sqrt(0.5)
    np.testing.assert_allclose(q, [[s, 0, s, 0]] * 3, atol=1e-15)  # rpy [0, 90deg, 0]


@pytest.mark.parametrize(
    ("case", "line", "waypoint", "key"),
    [
        ("dwell_unit.yaml", 5, 2, "dwell"),
        ("stop_maybe.yaml", 5, 2, "stop"),
        ("zero_dwell.yaml", 4, 2, "dwell"),
        ("negative_feed.yaml", 4, 2, "feed"),
        ("zero_blend.yaml", 4, 2, "blend"),
        ("negative_feed.csv", 4, 2, "feed"),
        ("dwell_text.csv", 4, 2, "dwell"),
        ("stop_yes.csv", 4, 2, "stop"),
    ],
)
def test_bad_attributes_exit_2_naming_the_waypoint_and_key(run_nurbs, case, line, waypoint, key):
    code, out, err = run_nurbs(["fit", BAD / case, "--units", "mm"])
    assert code == 2 and out == ""
    prefix = f"error: {BAD / case}:{line}: waypoint {waypoint}: {key} "
    assert err.startswith(prefix) and err.count("\n") == 1, err


@pytest.mark.parametrize(
    ("point", "text"),
    [
        ("{p: [100, 0, 0], dwell: -1s}", "waypoint 2: dwell '-1s' is not positive"),
        ("{p: [100, 0, 0], dwell: 5mm}", "waypoint 2: dwell '5mm' has a unit of the wrong kind"),
        ("{p: [100, 0, 0], feed: 0}", "waypoint 2: feed 0 is not positive"),
        ("{p: [100, 0, 0], feed: 2s}", "waypoint 2: feed '2s' has a unit of the wrong kind"),
        ("{p: [100, 0, 0], blend: -1mm}", "waypoint 2: blend '-1mm' is not positive"),
        ("{p: [100, 0, 0], stop: 1}", "waypoint 2: stop is 1 (expected true or false)"),
        ("{p: [100, 0, 0], stop: false, dwell: 1s}", "waypoint 2: dwell 1 s with stop: false"),
        ("{p: [100, 0, 0], stop: true, blend: 1mm}", "waypoint 2: blend with a stop"),
        ("{p: [100, 0, 0], name: 7}", "waypoint 2: name is 7 (expected a string)"),
        ("{p: [100, 0]}", "waypoint 2: p is [100, 0]"),
        ("{stop: true}", "waypoint 2: has no position 'p'"),
        ("{p: [100, 0, 0], rpy: [0, 0]}", "waypoint 2: rpy is [0, 0]"),
        (
            "{p: [100, 0, 0], quat: [2, 0, 0, 0]}",
            "waypoint 2: the orientation's quaternion has norm 2",
        ),
        (
            "{p: [100, 0, 0], rpy: [0, 0, 0], quat: [1, 0, 0, 0]}",
            "waypoint 2: has both rpy and quat",
        ),
    ],
)
def test_bad_yaml_attributes(tmp_path, point, text):
    path = write(
        tmp_path, "bad.yaml", f"units: mm\npoints:\n  - [0, 0, 0]\n  - {point}\n  - [0, 100, 0]\n"
    )
    with pytest.raises(WaypointError) as err:
        load_program(path)
    assert str(err.value).startswith(f"{path}:4: {text}"), str(err.value)


def test_feed_on_the_first_waypoint_is_an_error(tmp_path):
    path = write(tmp_path, "f.yaml", "points:\n  - {p: [0, 0, 0], feed: 1}\n  - [1, 0, 0]\n")
    with pytest.raises(WaypointError, match=r"f\.yaml:2: waypoint 1: feed on the first waypoint"):
        load_program(path)


def test_unknown_waypoint_keys_warn_with_their_line(tmp_path, capsys):
    path = write(tmp_path, "u.yaml", "points:\n  - [0, 0, 0]\n  - {p: [1, 0, 0], dwel: 1s}\n")
    load_program(path)
    assert f"warning: {path}:3: unknown waypoint key 'dwel' ignored (did you mean 'dwell'?)" in (
        capsys.readouterr().err
    )


def test_a_big_csv_is_read_in_bulk_with_the_same_values(tmp_path):
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(20_000, 3)) * 300
    rows = "\n".join(f"{a!r},{b:.3f}, {c:.6e}" for a, b, c in pts.tolist())
    path = write(tmp_path, "big.csv", "# mm\nx,y,z\n" + rows + "\n")
    got = load_program(path, "mm").program.points
    ref = np.array([[float(v) for v in r.split(",")] for r in rows.splitlines()]) * 1e-3
    assert got.tobytes() == ref.tobytes()


# -- the preprocessing's warnings (spec section 9) --------------------------------------------
def test_vertical_reversal_warns_and_stops_exactly_at_160mm(tmp_path, run_nurbs):
    src = write(
        tmp_path,
        "v.yaml",
        "units: mm\npoints:\n  - [450, 0, 220]\n  - [450, 0, 180]\n  - [450, 0, 160]\n  - [450, 0, 200]\n",
    )
    out, err = fit_to(run_nurbs, tmp_path, src)
    assert err == (
        f"warning: {src}:5: waypoint 3 reverses the path (turn 180.0 deg): "
        "made a stop point (stop: false keeps it smooth)\n"
    )
    fit = load_curve(str(out))
    (stop,) = fit.stops
    assert stop.dwell == 0.0
    np.testing.assert_array_equal(fit.curve([stop.u])[0], [0.45, 0, 0.16])
    assert np.count_nonzero(fit.curve.knots == stop.u) == 3
    doc = yaml.safe_load(out.read_text())
    assert doc["format"] == "nurbs-curve/2"
    assert doc["stops"] == [
        {"u": 0.0, "dwell": 0.0},
        {"u": stop.u, "dwell": 0.0},
        {"u": 1.0, "dwell": 0.0},
    ]
    assert doc["fit"]["stops"] == [{"waypoint": 3, "u": stop.u, "dwell": 0.0, "reason": "reversal"}]
    assert doc["source"] == src and doc["waypoint_lines"] == [3, 4, 5, 6]
    # stop: false keeps it smooth and silent, and the file format 1
    smooth = src.replace("v.yaml", "s.yaml")
    Path(smooth).write_text(
        Path(src).read_text().replace("[450, 0, 160]", "{p: [450, 0, 160], stop: false}")
    )
    out, err = fit_to(run_nurbs, tmp_path, smooth, name="s_curve.yaml")
    assert "reverses" not in err and yaml.safe_load(out.read_text())["format"] == "nurbs-curve/1"


def test_doubled_weld_seam_point_is_merged_with_its_line_and_the_seam_stays_straight(
    tmp_path, run_nurbs
):
    x = np.arange(11) * 20.0
    rows = [f"{400 + v:.4f},-100,250" for v in x]
    rows.insert(6, f"{400 + x[5] + 0.06:.4f},-100,250")  # taught twice, 0.06 mm apart
    src = write(tmp_path, "seam.csv", "# weld seam, mm\nx,y,z\n" + "\n".join(rows) + "\n")
    out, err = fit_to(run_nurbs, tmp_path, src, "--units", "mm")
    assert err == f"warning: {src}:9: waypoint 7 merged into waypoint 6 (0.060 mm apart)\n"
    fit = load_curve(str(out))
    assert len(fit.waypoints) == 11
    c = fit.curve(np.linspace(0, 1, 20001))
    assert np.abs(c[:, 1:] - [-0.1, 0.25]).max() <= 1e-12
    assert yaml.safe_load(out.read_text())["format"] == "nurbs-curve/1"  # a merge alone: format 1


def test_straying_span_and_reduced_blend_warnings(tmp_path, run_nurbs):
    src = write(
        tmp_path,
        "z.yaml",
        "units: mm\npoints:\n  - [0, 0, 0]\n  - [40, 0, 0]\n  - [45, 30, 0]\n  - [50, 0, 0]\n  - [90, 0, 0]\n",
    )
    _, err = fit_to(run_nurbs, tmp_path, src)
    strays = [line for line in err.splitlines() if "strays" in line]
    assert strays and all(
        re.fullmatch(
            rf"warning: {re.escape(src)}:\d+: waypoints \d+-\d+: the curve strays \d+\.\d{{3}} mm "
            r"from the straight line between them",
            line,
        )
        for line in strays
    )
    short = write(
        tmp_path,
        "b.yaml",
        "units: mm\npoints:\n  - [0, 0, 0]\n  - {p: [50, 0, 0], blend: 1mm}\n  - [50, 2, 0]\n  - [80, 2, 0]\n",
    )
    _, err = fit_to(run_nurbs, tmp_path, short, name="b.yaml")
    assert (
        f"warning: {short}:4: waypoint 2: blend reduced from 1.000 mm to 0.292 mm "
        "(the corner's zone would pass half a neighbouring segment)"
    ) in err


def test_format_1_files_merge_and_reverse_too(tmp_path, run_nurbs):
    code, out, err = run_nurbs(["fit", Path(__file__).parent / "data" / "doubled_points.yaml"])
    assert code == 0 and "waypoint 3 merged into waypoint 2 (0.000 mm apart)" in err
    assert yaml.safe_load(out)["format"] == "nurbs-curve/1"


# -- program options --------------------------------------------------------------------------
def test_rectangle_with_corner_stops_through_the_cli(tmp_path, run_nurbs, repo):
    out, _ = fit_to(run_nurbs, tmp_path, repo / "samples/rectangle.yaml", "--corners", "stop")
    fit = load_curve(str(out))
    corners = np.array([[400, -50, 300], [500, -50, 300], [500, 150, 300], [400, 150, 300]]) * MM
    assert len(fit.stops) == 3
    np.testing.assert_array_equal(fit.curve([s.u for s in fit.stops]), corners[1:])


def test_fit_tol_and_blend_write_format_2_with_the_fit_block(tmp_path, run_nurbs, repo):
    out, _ = fit_to(
        run_nurbs, tmp_path, repo / "samples/rectangle.yaml", "--corners", "blend", "--blend", "1mm"
    )
    doc = yaml.safe_load(out.read_text())
    assert doc["format"] == "nurbs-curve/2" and len(doc["fit"]["blends"]) == 3
    assert list(doc["fit"]) == [
        "polyline_deviation",
        "waypoint_deviation",
        "n_control_points",
        "merged",
        "stops",
        "blends",
    ]
    assert doc["fit"]["polyline_deviation"] == pytest.approx(1e-3 / np.sqrt(2), rel=1e-9)
    out, _ = fit_to(
        run_nurbs,
        tmp_path,
        repo / "samples/square.csv",
        "--units",
        "mm",
        "--fit-tol",
        "1mm",
        name="t.json",
    )
    doc = json.loads(out.read_text())
    assert doc["format"] == "nurbs-curve/2" and doc["stops"][1:-1] == [] and doc["feeds"] == []
    assert doc["fit"]["waypoint_deviation"] <= 1e-3


def test_blend_without_corners_blend_warns(tmp_path, run_nurbs, repo):
    _, err = fit_to(run_nurbs, tmp_path, repo / "samples/rectangle.yaml", "--blend", "2mm")
    assert "warning: --blend is the tolerance of --corners blend" in err


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (
            ["--corners", "round"],
            "error: --corners is 'round', not a corner mode (expected smooth, stop or blend)",
        ),
        (["--blend", "1s"], "error: --blend '1s' has a unit of the wrong kind"),
        (["--corner-angle", "200deg"], "error: --corner-angle is 200 deg"),
        (["--fit-tol", "-1mm"], "error: --fit-tol '-1mm' is not positive"),
        (["--angle-units", "grad"], "error: --angle-units is 'grad', not an angle unit"),
    ],
)
def test_bad_fit_options_name_the_option(run_nurbs, repo, args, text):
    code, _, err = run_nurbs(["fit", repo / "samples/rectangle.yaml", *args])
    assert code == 2 and err.startswith(text), err


# -- curve format 2 -----------------------------------------------------------------------------
def program_document(run_nurbs, tmp_path) -> dict:
    src = write(tmp_path, "p.yaml", PROGRAM)
    out, _ = fit_to(run_nurbs, tmp_path, src, "--corners", "blend")
    return yaml.safe_load(out.read_text())


def test_curve_format_2_keys_and_values(tmp_path, run_nurbs):
    doc = program_document(run_nurbs, tmp_path)
    assert list(doc)[:10] == [
        "format", "units", "degree", "knots", "control_points", "weights",
        "waypoints", "waypoint_params", "parametrization", "end",
    ]  # fmt: skip
    assert list(doc)[-5:] == ["stops", "feeds", "fit", "source", "waypoint_lines"]
    u = doc["waypoint_params"]
    assert [s["u"] for s in doc["stops"]] == [0.0, u[1], u[2], 1.0]
    assert [s["dwell"] for s in doc["stops"]] == [0.0, 0.0, 0.5, 0.0]
    assert doc["feeds"] == [
        {"u0": u[2], "u1": u[3], "vmax": pytest.approx(0.1)},
        {"u0": u[3], "u1": u[4], "vmax": pytest.approx(0.05)},
    ]
    assert [b["waypoint"] for b in doc["fit"]["blends"]] == [4, 5, 6]
    assert doc["waypoint_lines"] == [5, 6, 7, 8, 9, 10, 11]


def test_curve_format_2_round_trips_bitwise_in_yaml_and_json(tmp_path, run_nurbs):
    doc = program_document(run_nurbs, tmp_path)
    fit = curve_from_document(doc, "mem")
    assert [s.waypoint for s in fit.stops] == [2, 3] and [f.waypoint for f in fit.feeds] == [4, 5]
    assert fit.source.endswith("p.yaml") and fit.waypoint_lines == (5, 6, 7, 8, 9, 10, 11)
    for as_json in (False, True):
        text = dump_curve(fit, as_json)
        back = json.loads(text) if as_json else yaml.safe_load(text)
        assert back == doc


@pytest.mark.parametrize(
    ("change", "text"),
    [
        (lambda d: d.update(colour="teal"), "unknown key 'colour' in a nurbs-curve/2 file"),
        (lambda d: d.pop("stops"), "format nurbs-curve/2 without key 'stops'"),
        (lambda d: d["stops"][1].update(u=0.3), "stops[1].u = 0.3 is not a knot of multiplicity 3"),
        (lambda d: d["stops"].pop(0), "stops do not start and end at the curve's ends"),
        (lambda d: d["stops"][2].update(dwell=-1), "stops[2].dwell is -1"),
        (lambda d: d["stops"][1].update(when=2), "stops[1] is"),
        (lambda d: d["feeds"][0].update(vmax=0), "feeds[0].vmax is 0"),
        (lambda d: d["feeds"][0].update(u1=-0.5), "feeds[0] spans"),
        (lambda d: d["fit"].pop("blends"), "fit is"),
        (
            lambda d: d["fit"]["merged"].append({"waypoint": 0, "into": 1, "distance": 0}),
            "fit.merged[0].waypoint is 0",
        ),
        (lambda d: d.update(waypoint_lines=[1, 2]), "waypoint_lines is not one line per waypoint"),
        (
            lambda d: d.update(orientation="taught"),
            "orientation taught without key 'orientations'",
        ),
        (lambda d: d.update(format="nurbs-curve/3"), "format 'nurbs-curve/3'"),
    ],
)
def test_the_format_2_reader_is_strict(tmp_path, run_nurbs, change, text):
    doc = program_document(run_nurbs, tmp_path)
    change(doc)
    with pytest.raises(InputError) as err:
        curve_from_document(doc, "c.yaml")
    assert text in str(err.value) and str(err.value).startswith("c.yaml: ")


def test_format_2_knots_normalize_with_stops_and_feeds(tmp_path, run_nurbs):
    doc = program_document(run_nurbs, tmp_path)
    scaled = json.loads(json.dumps(doc))
    scaled["knots"] = [3.0 + 2.0 * k for k in doc["knots"]]
    for s in scaled["stops"]:
        s["u"] = 3.0 + 2.0 * s["u"]
    for f in scaled["feeds"]:
        f["u0"], f["u1"] = 3.0 + 2.0 * f["u0"], 3.0 + 2.0 * f["u1"]
    scaled["waypoint_params"] = [3.0 + 2.0 * u for u in doc["waypoint_params"]]
    a, b = curve_from_document(doc, "a"), curve_from_document(scaled, "b")
    np.testing.assert_allclose(b.curve.knots, a.curve.knots, rtol=0, atol=1e-15)
    np.testing.assert_allclose([s.u for s in b.stops], [s.u for s in a.stops], rtol=0, atol=1e-15)
    np.testing.assert_allclose([f.u1 for f in b.feeds], [f.u1 for f in a.feeds], rtol=0, atol=1e-15)


def test_blended_rectangle_is_faster_than_stopping_at_every_corner(repo):
    from nurbscli.io import load_job
    from nurbscli.job import run_job

    job = load_job(str(repo / "configs/jobs/rectangle.yaml"))
    blended = run_job(job)
    stopped = run_job(job.with_overrides(corners="stop"))
    assert blended.summary.duration < stopped.summary.duration


def test_wider_blends_are_faster_than_stopping_at_every_corner(repo):
    from nurbscli.io import load_job
    from nurbscli.job import run_job

    job = load_job(str(repo / "configs/jobs/rectangle.yaml")).with_overrides(blend="5mm")
    blended = run_job(job)
    stopped = run_job(job.with_overrides(corners="stop"))
    assert blended.summary.interior_stops == 0 and stopped.summary.interior_stops == 3
    assert blended.summary.duration < stopped.summary.duration


def test_progress_shows_on_a_terminal_only_and_after_its_delay(monkeypatch):
    import io
    import time

    from nurbscli.job import fit_progress

    with fit_progress(io.StringIO()) as progress:
        assert progress is None  # not a terminal: silent

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr("nurbscli.job.progress_bar.PROGRESS_DELAY", 0.05)
    with fit_progress(Terminal()) as progress:
        progress("solving", 0, 1)
        time.sleep(0.3)  # the bar appears (rich, on stderr) and follows the stages
        assert progress.progress is not None
        progress("searching", 5, 10)
    assert progress.closed
    with fit_progress(Terminal()) as quick:
        quick("solving", 1, 1)  # a fit shorter than the delay never shows a bar
    assert quick.progress is None
