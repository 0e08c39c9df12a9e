"""Curve files: bitwise round trips, validation naming the file, atomic writes."""

from __future__ import annotations

import json
import os
import stat
import threading

import numpy as np
import pytest
import yaml
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from nurbscli.curve import Fit, NurbsCurve, fit_waypoints
from nurbscli.errors import InputError
from nurbscli.io import (
    atomic,
    curve_document,
    curve_from_document,
    dump_curve,
    load_curve,
    write_curve,
)

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


def random_fit(seed: int, m: int = 8, end: str = "natural") -> Fit:
    rng = np.random.default_rng(seed)
    q = np.cumsum(rng.normal(scale=0.1, size=(m, 3)), axis=0)
    return fit_waypoints(q, param="centripetal", end=end)


def awkward_fit() -> Fit:
    """Floats whose text forms are easy to get wrong: tiny, large, -0.0, 1e-05 (YAML 1.1 needs
    '1.0e-05'), within what a curve file may hold (coordinates up to 1e6 m, weights' ratio 1e4;
    any float at all round-trips through the document: the property test below)."""
    cps = np.array(
        [
            [5e-324, -0.0, 1e-05],
            [999999.9999999999, 0.1 + 0.2, -2.5e-17],
            [1e5, 123456.12345678901, 2.2250738585072014e-308],
            [1.0, 2.0, 3.0],
        ]
    )
    curve = NurbsCurve(
        degree=2,
        knots=[0, 0, 0, 1 / 3, 1, 1, 1],
        control_points=cps,
        weights=[1.0, 1 / 3, 7e-3, 1e1],
    )
    return Fit(
        curve=curve,
        waypoints=cps[[0, -1]],
        params=np.array([0.0, 1.0]),
        parametrization="uniform",
        end="tangent",
    )


def assert_bitwise_equal(a: Fit, b: Fit) -> None:
    assert a.curve.degree == b.curve.degree
    for x, y in [
        (a.curve.knots, b.curve.knots),
        (a.curve.control_points, b.curve.control_points),
        (a.curve.weights, b.curve.weights),
        (a.waypoints, b.waypoints),
        (a.params, b.params),
    ]:
        assert x.shape == y.shape and x.dtype == y.dtype == np.float64
        assert x.tobytes() == y.tobytes()
    assert (a.parametrization, a.end) == (b.parametrization, b.end)


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
@pytest.mark.parametrize("which", ["random", "tangent", "awkward", "line"])
def test_round_trip_is_bitwise(tmp_path, suffix, which):
    fit = {
        "random": lambda: random_fit(1),
        "tangent": lambda: random_fit(2, m=5, end="tangent"),
        "awkward": awkward_fit,
        "line": lambda: fit_waypoints([[0, 0, 0], [0.1, 0.2, 0.3]]),
    }[which]()
    path = tmp_path / f"curve{suffix}"
    write_curve(fit, str(path))
    back = load_curve(str(path))
    assert_bitwise_equal(fit, back)
    assert os.listdir(tmp_path) == [path.name]  # no temporary file left beside it


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=30, deadline=None)
@given(
    cps=hnp.arrays(np.float64, (5, 3), elements=finite),
    knots=hnp.arrays(np.float64, 9, elements=st.floats(-1e6, 1e6), unique=True),
    weights=hnp.arrays(np.float64, 5, elements=st.floats(1e-300, 1e300)),
    as_json=st.booleans(),
)
def test_property_any_floats_round_trip_bitwise(cps, knots, weights, as_json):
    knots = np.sort(knots)
    # a domain so short that normalizing its knots overflows is refused (exit 2), tested apart
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # the test's own check
        assume(np.all(np.abs(knots) / (knots[5] - knots[3]) < 1e300))
    curve = NurbsCurve(degree=3, knots=knots, control_points=cps, weights=weights)
    fit = Fit(
        curve=curve,
        waypoints=cps,
        params=np.linspace(0, 1, 5),
        parametrization="chord",
        end="natural",
    )
    text = dump_curve(fit, as_json=as_json)
    doc = json.loads(text) if as_json else yaml.safe_load(text)
    back = curve_from_document(doc, "mem")
    # the knots come back normalized to [0, 1]: the same curve, an affine change of parameter
    lo, hi = curve.domain
    normalized = (curve.knots - lo) / (hi - lo)
    normalized[3], normalized[-4] = 0.0, 1.0
    assert back.curve.knots.tobytes() == normalized.tobytes()
    assert back.curve.domain == (0.0, 1.0)
    same = Fit(**{**vars(fit), "curve": NurbsCurve(**{**vars(curve), "knots": normalized})})
    same = Fit(**{**vars(same), "params": (fit.params - lo) / (hi - lo)})
    assert_bitwise_equal(same, back)


def test_reading_normalizes_the_knots_to_the_unit_interval(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(
        "degree: 3\nknots: [2, 2, 2, 2, 3, 6, 6, 6, 6]\n"
        "control_points: [[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0], [2, 2, 1]]\n"
        "waypoints: [[0, 0, 0], [2, 2, 1]]\nwaypoint_params: [2, 6]\n"
    )
    fit = load_curve(str(path))
    np.testing.assert_array_equal(fit.curve.knots, [0, 0, 0, 0, 0.25, 1, 1, 1, 1])
    np.testing.assert_array_equal(fit.params, [0.0, 1.0])
    ref = NurbsCurve(
        degree=3,
        knots=[2, 2, 2, 2, 3, 6, 6, 6, 6],
        control_points=fit.curve.control_points,
        weights=np.ones(5),
    )
    u = np.linspace(0, 1, 11)
    np.testing.assert_allclose(fit.curve(u), ref(2 + 4 * u), rtol=0, atol=1e-15)


def test_json_output_is_json_and_yaml_output_is_yaml(tmp_path):
    fit = random_fit(3)
    write_curve(fit, str(tmp_path / "c.json"))
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc == curve_document(fit)
    write_curve(fit, str(tmp_path / "c.yaml"))
    text = (tmp_path / "c.yaml").read_text()
    assert text.startswith("format: nurbs-curve/1\n")
    assert yaml.safe_load(text) == curve_document(fit)
    with pytest.raises(json.JSONDecodeError):
        json.loads(text)


def test_document_keys_and_values():
    fit = random_fit(4, m=6)
    doc = curve_document(fit)
    assert list(doc) == [
        "format",
        "units",
        "degree",
        "knots",
        "control_points",
        "weights",
        "waypoints",
        "waypoint_params",
        "parametrization",
        "end",
    ]
    assert doc["format"] == "nurbs-curve/1" and doc["units"] == "m" and doc["degree"] == 3
    assert len(doc["knots"]) == 12 and len(doc["control_points"]) == 8 and len(doc["weights"]) == 8
    assert doc["waypoint_params"][0] == 0.0 and doc["waypoint_params"][-1] == 1.0


def test_stdout_for_dash(capsys):
    fit = random_fit(5)
    write_curve(fit, "-")
    out = capsys.readouterr().out
    assert out == dump_curve(fit)


def test_curve_file_in_mm(tmp_path):
    path = tmp_path / "mm.yaml"
    path.write_text(
        "units: mm\ndegree: 1\nknots: [0, 0, 1, 1]\ncontrol_points: [[0, 0, 0], [100, 0, 0]]\nwaypoints: [[0, 0, 0], [100, 0, 0]]\nwaypoint_params: [0, 1]\n"
    )
    fit = load_curve(str(path))
    np.testing.assert_allclose(fit.curve.control_points, [[0, 0, 0], [0.1, 0, 0]], rtol=1e-15)
    np.testing.assert_allclose(fit.waypoints, [[0, 0, 0], [0.1, 0, 0]], rtol=1e-15)
    np.testing.assert_array_equal(fit.curve.weights, [1, 1])
    assert fit.curve.length == pytest.approx(0.1, rel=1e-14)
    assert (fit.parametrization, fit.end) == ("chord", "natural")


GOOD = {
    "degree": 2,
    "knots": [0, 0, 0, 1, 1, 1],
    "control_points": [[1, 0, 0], [1, 1, 0], [0, 1, 0]],
    "weights": [1, 0.7, 1],
}


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"knots": [0, 0, 0, 1, 1]}, "knots"),
        ({"knots": [0, 0, 1, 0.5, 1, 1]}, "non-decreasing"),
        ({"knots": [0, 0, 0, ".nan", 1, 1]}, "not finite"),
        ({"knots": "0 0 0 1 1 1"}, "knots"),
        ({"weights": [1, 0, 1]}, "weights"),
        ({"weights": [1, -1, 1]}, "weights"),
        ({"weights": [1, 1]}, "weights"),
        ({"weights": [1, "heavy", 1]}, "numeric"),
        ({"degree": 2.5}, "degree"),
        ({"degree": "two"}, "degree"),
        ({"control_points": [[1, 0], [1, 1], [0, 1]]}, "columns"),
        ({"control_points": [[1, 0, 0], [1, 1], [0, 1, 0]]}, "malformed|numeric"),
        ({"control_points": [[1, 0, 0], [1, ".inf", 0], [0, 1, 0]]}, "not finite"),
        ({"units": "s"}, "length unit"),
        ({"format": "nurbs-curve/2"}, "format"),
        ({"parametrization": "foley"}, "parametrization"),
        ({"end": "clamped"}, "end"),
        ({"waypoints": [[0, 0, 0]], "waypoint_params": [0, 1]}, "waypoint_params"),
        ({"waypoints": [[0, 0, ".nan"]], "waypoint_params": [0]}, "not finite"),
        ({"knots": None}, "missing key 'knots'|knots"),
    ],
)
def test_bad_curve_files_name_the_file(tmp_path, change, match):
    doc = {**GOOD, **change}
    doc = {k: v for k, v in doc.items() if v is not None}
    text = yaml.safe_dump(doc).replace("'.nan'", ".nan").replace("'.inf'", ".inf")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError, match=match) as info:
        load_curve(str(path))
    assert info.value.file == str(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("name", "text", "match"),
    [
        ("list.yaml", "- 1\n- 2\n", "document is a list"),
        (
            "nodeg.yaml",
            "knots: [0, 0, 1, 1]\ncontrol_points: [[0, 0, 0], [1, 0, 0]]\n",
            "missing key 'degree'",
        ),
        ("broken.json", '{"degree": 1,\n "knots": [0, 0, 1, 1]\n', "malformed JSON"),
        ("deep.json", "[" * 100000 + "]" * 100000, "nested too deeply"),
        ("tag.yaml", "degree: !!python/object/apply:os.system ['true']\n", "tag not allowed"),
    ],
)
def test_malformed_curve_files(tmp_path, name, text, match):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError, match=match) as info:
        load_curve(str(path))
    assert info.value.file == str(path)


def test_unknown_keys_warn_and_go_on(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({**GOOD, "colour": "teal", "generator": "v9"}))
    fit = load_curve(str(path))
    np.testing.assert_array_equal(fit.curve.weights, [1, 0.7, 1])
    err = capsys.readouterr().err.splitlines()
    assert f"warning: {path}: unknown key 'colour' ignored" in err
    assert f"warning: {path}: unknown key 'generator' ignored" in err


# -- atomic writes --------------------------------------------------------------------------
def test_written_file_has_the_umask_mode(tmp_path):
    old = os.umask(0o027)
    try:
        atomic.write_text(tmp_path / "a.txt", "hello\n")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o640
    assert (tmp_path / "a.txt").read_text() == "hello\n"


def test_failed_write_leaves_nothing(tmp_path, monkeypatch):
    target = tmp_path / "out.yaml"
    target.write_text("previous\n")

    def boom(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", boom)
    with pytest.raises(
        atomic.OutputError, match="could not write: no space left on device"
    ) as info:
        atomic.write_text(target, "new\n")
    assert info.value.file == str(target) and info.value.exit_code == 1  # a full disk: exit 1
    assert target.read_text() == "previous\n"  # untouched
    assert sorted(os.listdir(tmp_path)) == ["out.yaml"]  # and the temporary file is gone


def test_write_into_a_directory_or_missing_folder_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="is a directory") as info:
        atomic.write_text(tmp_path, "x")
    assert info.value.file == str(tmp_path)
    with pytest.raises(InputError, match="does not exist"):
        atomic.write_text(tmp_path / "nope" / "c.yaml", "x")
    assert os.listdir(tmp_path) == []


def test_overwrite_replaces_whole_file(tmp_path):
    target = tmp_path / "c.yaml"
    target.write_text("x" * 10000)
    atomic.write_text(target, "short\n")
    assert target.read_text() == "short\n"


def test_a_pipe_is_written_through_not_replaced(tmp_path):
    # The same path as /dev/null or /dev/stdout: renaming over a device or
    # FIFO would put a regular file in its place (as root, even in /dev).
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    atomic.write_text(fifo, "through the pipe\n")
    reader.join(timeout=10)
    assert got == [b"through the pipe\n"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert os.listdir(tmp_path) == ["pipe"]


def test_a_symlink_keeps_pointing_at_the_new_content(tmp_path):
    real = tmp_path / "real.yaml"
    real.write_text("old\n")
    link = tmp_path / "link.yaml"
    link.symlink_to(real.name)
    atomic.write_text(link, "new\n")
    assert link.is_symlink() and real.read_text() == "new\n"
    assert sorted(os.listdir(tmp_path)) == ["link.yaml", "real.yaml"]


# -- the bulk text of curve files -----------------------------------------------------------
def random_document(rng, n: int) -> dict:
    """A curve-like document with floats that are easy to write wrongly, and other values."""
    vals = rng.normal(size=n) * 10.0 ** rng.integers(-20, 20, size=n)
    vals[: min(n, 9)] = [1e17, 1e-5, -0.0, 0.0, 5e-324, 1e16, 123.0, 1e22, 2.5e-10][: min(n, 9)]
    m = int(rng.integers(0, 6))
    return {
        "format": "nurbs-curve/2",
        "degree": 3,
        "knots": vals,
        "control_points": rng.normal(size=(m, 3)) * 10.0 ** rng.integers(-8, 8, size=(m, 1)),
        "wide": rng.normal(size=(3, int(rng.integers(0, 9)))),
        "weights": np.ones(n),
        "signed_zeros": np.array([0.0, -0.0, 0.0][: int(rng.integers(0, 4))]),
        "lines": np.arange(n, dtype=int) * 7,
        "name": ["yes", "a: b", "1.5", "x"][int(rng.integers(0, 4))],
        "stops": [{"u": 0.0, "dwell": 0.5}, {"u": 1.0, "dwell": 0.0}],
        "fit": {"merged": [{"waypoint": 3, "into": 2, "distance": 6e-05}], "n": 5},
    }


def test_bulk_curve_text_is_the_libraries_text():
    from nurbscli.io import curve_text_json, curve_text_yaml, safe_dump

    rng = np.random.default_rng(8)
    for _ in range(60):
        doc = random_document(rng, int(rng.integers(0, 80)))
        plain = {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in doc.items()}
        assert curve_text_yaml(doc) == safe_dump(plain)
        assert curve_text_json(doc) == json.dumps(plain, indent=1) + "\n"


def test_a_domain_too_short_to_normalize_is_refused():
    knots = np.array([-3, -2, -1, 0, 5e-324, 1.1e-308, 1, 2, 3], float)
    curve = NurbsCurve(degree=3, knots=knots, control_points=np.zeros((5, 3)), weights=np.ones(5))
    fit = Fit(
        curve=curve,
        waypoints=np.zeros((0, 3)),
        params=np.zeros(0),
        parametrization="chord",
        end="natural",
    )
    with pytest.raises(InputError, match="too short"):
        curve_from_document(yaml.safe_load(dump_curve(fit)), "mem")
