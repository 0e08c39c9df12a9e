"""Waypoint files (YAML and CSV) and the safe YAML reader."""

from __future__ import annotations

import io
import sys
import time

import numpy as np
import pytest

from nurbscli.errors import InputError
from nurbscli.io import check_keys, load_waypoints, load_yaml

SQUARE_MM = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [0, 100, 50]], dtype=float) * 1e-3


def write(tmp_path, name: str, text: str | bytes):
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return str(path)


def feed_stdin(monkeypatch, data: bytes) -> None:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data), encoding="utf-8"))


# -- YAML ------------------------------------------------------------------------
def test_yaml_in_mm_with_unit_strings(tmp_path):
    path = write(
        tmp_path,
        "pts.yaml",
        "format: nurbs-waypoints/1\nname: demo\nunits: mm\npoints:\n  - [0, 0, 0]\n  - [100, 0, 0]\n  - ['0.1 m', 100, 0]\n  - [0, 100mm, 5 cm]\n",
    )
    pts, name = load_waypoints(path)
    assert name == path
    np.testing.assert_allclose(pts, SQUARE_MM, rtol=1e-15, atol=0)


def test_yaml_default_units_are_metres(tmp_path):
    path = write(tmp_path, "pts.yml", "points: [[0, 0, 0], [1, 0, 0], [1, 2, 0.5]]\n")
    np.testing.assert_array_equal(load_waypoints(path)[0], [[0, 0, 0], [1, 0, 0], [1, 2, 0.5]])


def test_units_option_and_yaml_units(tmp_path):
    plain = write(tmp_path, "plain.yaml", "points: [[0, 0, 0], [100, 0, 0], [100, 100, 0]]\n")
    # A file without `units` takes --units.
    np.testing.assert_allclose(load_waypoints(plain, "mm")[0][1], [0.1, 0, 0], rtol=1e-15)
    with_units = write(
        tmp_path, "mm.yaml", "units: mm\npoints: [[0, 0, 0], [100, 0, 0], [100, 100, 0]]\n"
    )
    np.testing.assert_allclose(load_waypoints(with_units, "mm")[0][1], [0.1, 0, 0], rtol=1e-15)
    with pytest.raises(InputError, match="disagrees") as info:
        load_waypoints(with_units, "m")
    assert info.value.file == with_units
    with pytest.raises(InputError, match="--units"):
        load_waypoints(plain, "s")


def test_units_key_is_validated(tmp_path):
    for units, match in [
        ("furlong", "unknown unit"),
        ("s", "not a length unit"),
        ("5", "not a unit"),
        ("[mm]", "not a unit name"),
    ]:
        path = write(tmp_path, "u.yaml", f"units: {units}\npoints: [[0, 0, 0], [1, 0, 0]]\n")
        with pytest.raises(InputError, match=match) as info:
            load_waypoints(path)
        assert info.value.file == path


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("- [0, 0, 0]\n- [1, 0, 0]\n", "document is a list"),
        ("points: 5\n", "not a list"),
        ("units: mm\n", "missing or not a list"),
        ("points: [[0, 0, 0]]\n", "1 point"),
        ("points: [[0, 0, 0], [1, 0]]\n", r"points\[1\]"),
        ("points: [[0, 0, 0], {x: 1, y: 0, z: 0}]\n", r"waypoint 2: has no position 'p'"),
        ("points: [[0, 0, 0], [1, .nan, 0]]\n", "not finite"),
        ("points: [[0, 0, 0], [1, .inf, 0]]\n", "not finite"),
        ("points: [[0, 0, 0], [1, abc, 0]]\n", r"points\[1\]\[1\]"),
        ("points: [[0, 0, 0], [1, 2 s, 0]]\n", "wrong kind"),
        ("points: [[0, 0, 0], [1, true, 0]]\n", r"points\[1\]\[1\]"),
        ("points: [[0, 0, 1e308], [0, 0, -1e308]]\n", "waypoint #1 is 1e\\+308 m out"),
        ("format: nurbs-curve/1\npoints: [[0, 0, 0], [1, 0, 0]]\n", "format"),
        ("points: [[0, 0, 0], [1, 0, 0]\n", "malformed YAML"),
    ],
)
def test_bad_yaml_waypoints(tmp_path, text, match):
    path = write(tmp_path, "bad.yaml", text)
    with pytest.raises(InputError, match=match) as info:
        load_waypoints(path)
    assert info.value.file == path
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("units: mm\npoints:\n  - [0, 0, 0]\n  - [1, two, 0]\n", 4),
        ("points:\n  - [0, 0, 0]\n  - [1, 0]\n", 3),
        ("points:\n  - [0, 0, 0]\n  - [1, .nan, 0]\n", 3),
        ("points: [[0, 0, 0],\n  [1, abc, 0]]\n", 2),
    ],
)
def test_bad_yaml_waypoint_names_its_line(tmp_path, text, line):
    path = write(tmp_path, "bad.yaml", text)
    with pytest.raises(InputError) as info:
        load_waypoints(path)
    assert info.value.line == line
    assert str(info.value).startswith(f"{path}:{line}: ")


# -- CSV ---------------------------------------------------------------------------
def test_sample_square_csv(repo):
    pts, _ = load_waypoints(str(repo / "samples" / "square.csv"), "mm")
    np.testing.assert_allclose(pts, SQUARE_MM, rtol=1e-15)


def test_csv_header_any_order_extra_columns_comments_bom(tmp_path):
    text = (
        "\ufeff# taught on 2024-06-11\n\nT, Z,Y,X\n0, 0,0,0\n# a comment\n1, 0,0,0.1\n2,0,0.1,0.1\n"
    )
    path = write(tmp_path, "pts.csv", text)
    pts, _ = load_waypoints(path)
    np.testing.assert_array_equal(pts, [[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0]])
    np.testing.assert_allclose(load_waypoints(path, "mm")[0], pts * 1e-3, rtol=1e-15)


@pytest.mark.parametrize(
    ("text", "match", "line"),
    [
        ("", "no header", None),
        ("x,y,z\n", "0 point", None),
        ("x,y,z\n0,0,0\n", "1 point", None),
        ("0,0,0\n1,0,0\n", "lacks column", 1),
        ("x,y\n0,0\n1,0\n", "lacks column\\(s\\) z", 1),
        ("x,y,z\n0,0,0\n1,0\n", "2 cells", 3),
        ("x,y,z\n0,0,0\n1,0,0,4\n", "4 cells", 3),
        ("x,y,z\n0,0,0\n1,zero,0\n", "y = 'zero'", 3),
        ("x,y,z\n0,0,0\n1,nan,0\n", "not finite", 3),
        ("x,y,z\n0,0,0\n1,0,-inf\n", "not finite", 3),
        ("x,y,z\n0,0,0\n1,0,1e400\n", "not finite", 3),
        ("x,y,z\n1e308,0,0\n-1e308,0,0\n", "waypoint #1 is 1e\\+308 m out", 2),
        ("x,y,z\n0,0,0\n1,2mm,0\n", "not a number", 3),
    ],
)
def test_bad_csv_waypoints(tmp_path, text, match, line):
    path = write(tmp_path, "bad.csv", text)
    with pytest.raises(InputError, match=match) as info:
        load_waypoints(path)
    assert info.value.file == path
    assert info.value.line == line


def test_csv_units_option_is_checked(tmp_path):
    path = write(tmp_path, "pts.csv", "x,y,z\n0,0,0\n1,0,0\n")
    with pytest.raises(InputError, match="--units") as info:
        load_waypoints(path, "ms")
    assert info.value.file == path


# -- stdin: the format is told by the content --------------------------------------------------
def test_stdin_csv_and_yaml(monkeypatch):
    feed_stdin(monkeypatch, b"# mm\nx,y,z\n0,0,0\n100,0,0\n100,100,0\n")
    pts, name = load_waypoints("-", "mm")
    assert name == "<stdin>"
    np.testing.assert_allclose(pts, SQUARE_MM[:3], rtol=1e-15)
    feed_stdin(
        monkeypatch, b"# taught\nunits: mm\npoints: [[0, 0, 0], [100, 0, 0], [100, 100, 0]]\n"
    )
    pts, name = load_waypoints("-")
    np.testing.assert_allclose(pts, SQUARE_MM[:3], rtol=1e-15)


def test_stdin_not_utf8_is_an_input_error(monkeypatch):
    feed_stdin(monkeypatch, b"\xff\xfe\x00\x81binary")
    with pytest.raises(InputError, match="not UTF-8") as info:
        load_waypoints("-")
    assert info.value.file == "<stdin>"


def test_file_not_utf8_directory_and_missing(tmp_path):
    path = write(tmp_path, "bin.csv", b"x,y,z\n\x80\x81\x82,0,0\n")
    with pytest.raises(InputError, match="not UTF-8"):
        load_waypoints(path)
    with pytest.raises(InputError, match="directory"):
        load_waypoints(str(tmp_path))
    with pytest.raises(InputError, match="no such file"):
        load_waypoints(str(tmp_path / "absent.yaml"))


# -- the safe YAML reader --------------------------------------------------------------------------
def billion_laughs(levels: int = 9) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_rejected_quickly():
    start = time.perf_counter()
    with pytest.raises(InputError, match="alias bomb") as info:
        load_yaml(billion_laughs(), "bomb.yaml")
    assert time.perf_counter() - start < 1.0
    assert info.value.file == "bomb.yaml"


def test_shared_aliases_below_the_limit_are_fine():
    doc = load_yaml(billion_laughs(3), "ok.yaml")
    assert len(doc["a3"]) == 9 and doc["a3"][8][8][8][8] == "lol"


def test_recursive_alias_and_deep_nesting_are_rejected():
    with pytest.raises(InputError, match="recursive"):
        load_yaml("a: &a [1, *a]\n", "r.yaml")
    with pytest.raises(InputError, match="nested too deeply"):
        load_yaml("points: " + "[" * 600 + "]" * 600 + "\n", "deep.yaml")


def test_python_tags_never_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for tag in (
        "!!python/object/apply:os.system",
        "!!python/object/new:os.system",
        "!!python/name:os.system",
    ):
        text = f"points: {tag} ['touch marker']\n"
        with pytest.raises(InputError, match="tag not allowed") as info:
            load_yaml(text, "evil.yaml")
        assert info.value.line == 1
    assert not (tmp_path / "marker").exists()


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("a: [1, 2\n", "malformed YAML"),
        ("a: 1\n a: 2\n  b\n", "malformed YAML"),
        ("a: 1\n---\nb: 2\n", "malformed YAML"),
        ("{[1]: 2}\n", "unhashable"),
        ("a: \x01\n", "malformed YAML"),
        ("name: 2001-13-45\n", "month"),
        ("big: " + "9" * 5000 + "\n", "malformed YAML value"),
    ],
)
def test_malformed_yaml_is_one_line_input_error(text, match):
    with pytest.raises(InputError, match=match) as info:
        load_yaml(text, "x.yaml")
    assert info.value.file == "x.yaml"
    assert "\n" not in str(info.value)
    assert "tag not allowed" not in str(info.value)


def test_unknown_keys_warn_and_go_on(capsys):
    check_keys({"points": [], "colour": "red"}, {"points"}, "pts.yaml")
    err = capsys.readouterr().err
    assert err == "warning: pts.yaml: unknown key 'colour' ignored\n"


def test_unknown_waypoint_keys_warn_and_the_points_load(tmp_path, capsys):
    path = write(
        tmp_path, "pts.yaml", "units: mm\ntaught_by: anna\npoints: [[0, 0, 0], [1, 0, 0]]\n"
    )
    pts, _ = load_waypoints(path)
    np.testing.assert_array_equal(pts, [[0, 0, 0], [1e-3, 0, 0]])
    assert capsys.readouterr().err == f"warning: {path}: unknown key 'taught_by' ignored\n"
