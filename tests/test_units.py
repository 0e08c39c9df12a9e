"""The one unit parser: every documented example, bare numbers, and rejections."""

from __future__ import annotations

import math

import pytest

from nurbscli.errors import InputError
from nurbscli.units import KINDS, parse_quantity, parse_unit, si_name, unit_scale

DEG = math.pi / 180.0

EXAMPLES = [
    ("2ms", "time", 2e-3),
    ("2 um", "length", 2e-6),
    ("500mm/s", "speed", 0.5),
    ("0.5 m/s", "speed", 0.5),
    ("5m/s^2", "accel", 5.0),
    ("5 m/s2", "accel", 5.0),
    ("200m/s^3", "jerk", 200.0),
    ("90deg", "angle", math.pi / 2),
    ("1.2rad", "angle", 1.2),
    ("20deg/s", "angular_speed", 20 * DEG),
    ("200deg/s^2", "angular_accel", 200 * DEG),
    ("431.8 mm", "length", 0.4318),
    ("3 in", "length", 3 * 0.0254),
    ("1e3mm", "length", 1.0),
    ("-2.5 mm", "length", -2.5e-3),
    (".5s", "time", 0.5),
    ("2 µm", "length", 2e-6),
    ("6 m/min", "speed", 0.1),
    ("5 m/s²", "accel", 5.0),
]


@pytest.mark.parametrize(("text", "kind", "si"), EXAMPLES)
def test_examples_parse_to_si(text, kind, si):
    assert parse_quantity(text, kind) == pytest.approx(si, rel=1e-15, abs=0)


@pytest.mark.parametrize(
    ("unit", "kind", "scale"),
    [
        ("in", "length", 0.0254),
        ("mm", "length", 1e-3),
        ("um", "length", 1e-6),
        ("m", "length", 1.0),
        ("ms", "time", 1e-3),
        ("deg", "angle", DEG),
    ],
)
def test_unit_names(unit, kind, scale):
    assert parse_unit(unit, kind) == pytest.approx(scale, rel=1e-15)


def test_unit_scale_dimensions():
    assert unit_scale("mm/s^2") == (pytest.approx(1e-3), KINDS["accel"])
    assert unit_scale("deg/s")[1] == KINDS["angular_speed"]
    assert unit_scale("um")[1] == KINDS["length"]


@pytest.mark.parametrize(
    ("value", "kind"),
    [(0.002, "time"), (7, "length"), ("0.25", "speed"), (-3.5, "angle"), ("1e-6", "length")],
)
def test_bare_number_is_si(value, kind):
    assert parse_quantity(value, kind) == float(value)


def test_bare_number_takes_default_unit_but_explicit_unit_wins():
    assert parse_quantity(431.8, "length", default_unit="mm") == pytest.approx(0.4318, rel=1e-15)
    assert parse_quantity("2", "length", default_unit="in") == pytest.approx(0.0508, rel=1e-15)
    assert parse_quantity("1 m", "length", default_unit="mm") == 1.0


@pytest.mark.parametrize(
    ("value", "kind"),
    [
        ("2mm", "time"),
        ("2ms", "length"),
        ("90deg", "length"),
        ("5 m/s", "accel"),
        ("1 rad/s", "speed"),
        ("3 m/s^2", "jerk"),
    ],
)
def test_wrong_kind_names_value_and_expectation(value, kind):
    with pytest.raises(InputError) as info:
        parse_quantity(value, kind, what="--period")
    msg = str(info.value)
    assert value in msg and "--period" in msg
    assert "wrong kind" in msg
    assert info.value.expected and kind.replace("_", " ") in info.value.expected
    assert "\n" not in msg


@pytest.mark.parametrize("value", ["2 furlong", "5 m/h", "3 mm/s^4", "1 m/mm", "2 MM", "2 m s"])
def test_unknown_units_are_rejected(value):
    with pytest.raises(InputError) as info:
        parse_quantity(value, "length", what="tol")
    msg = str(info.value)
    assert value in msg and "tol" in msg and "(expected " in msg


@pytest.mark.parametrize(
    "value", ["", "   ", "mm", "abc", "nan", "inf", "1,5 mm", "0x10", "1e400", "--1"]
)
def test_not_a_number_is_rejected(value):
    with pytest.raises(InputError) as info:
        parse_quantity(value, "length")
    assert "(expected " in str(info.value)


@pytest.mark.parametrize(
    "value", [None, True, False, [1.0], {"a": 1}, float("nan"), float("inf"), -float("inf")]
)
def test_non_numbers_and_non_finite_are_rejected(value):
    with pytest.raises(InputError):
        parse_quantity(value, "length")


def test_huge_integer_is_an_input_error_not_an_overflow():
    # YAML reads a long run of digits as a Python int; float() of it overflows.
    with pytest.raises(InputError, match="too large"):
        parse_quantity(10**400, "length", what="points[0][0]")


def test_no_eval(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for text in [
        "__import__('os')",
        "__import__('os').system('touch pwned')",
        "1+1",
        "2*3 mm",
        "open('x')",
    ]:
        with pytest.raises(InputError):
            parse_quantity(text, "length")
    assert not (tmp_path / "pwned").exists()


def test_sign_constraints():
    assert parse_quantity("2ms", "time", positive=True) == pytest.approx(2e-3)
    assert parse_quantity(0, "length", nonnegative=True) == 0.0
    with pytest.raises(InputError, match="not positive"):
        parse_quantity("0 ms", "time", what="--period", positive=True)
    with pytest.raises(InputError, match="negative"):
        parse_quantity("-1um", "length", nonnegative=True)


def test_parse_unit_rejects_non_strings_and_wrong_kinds():
    with pytest.raises(InputError):
        parse_unit(5, "length")
    with pytest.raises(InputError, match="not a length unit"):
        parse_unit("s", "length")
    with pytest.raises(InputError):
        parse_unit("parsec", "length")


def test_unknown_kind_is_a_programming_error():
    with pytest.raises(ValueError, match="kind"):
        parse_quantity(1.0, "mass")


def test_si_names():
    assert si_name("length") == "m"
    assert si_name("accel") == "m/s^2"
    assert si_name("angular_speed") == "rad/s"
