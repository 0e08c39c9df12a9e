"""The one unit parser: CLI options and every value in every file go through it.

A bare number is SI. A string may carry a unit: ``2ms``, ``2 um``,
``500mm/s``, ``5 m/s^2``, ``5 m/s2``, ``90deg``, ``20deg/s``. No eval.
"""

from __future__ import annotations

import math
import re

from nurbscli.errors import InputError

# Dimensions are exponents of (length, time, angle).
_LENGTH = {
    "m": 1.0,
    "mm": 1e-3,
    "cm": 1e-2,
    "dm": 1e-1,
    "km": 1e3,
    "um": 1e-6,
    "µm": 1e-6,
    "μm": 1e-6,
    "micron": 1e-6,
    "nm": 1e-9,
    "in": 0.0254,
    "inch": 0.0254,
    "ft": 0.3048,
}
_TIME = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "μs": 1e-6, "min": 60.0}
_ANGLE = {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180.0, "°": math.pi / 180.0}

KINDS: dict[str, tuple[int, int, int]] = {
    "length": (1, 0, 0),
    "time": (0, 1, 0),
    "speed": (1, -1, 0),
    "accel": (1, -2, 0),
    "jerk": (1, -3, 0),
    "angle": (0, 0, 1),
    "angular_speed": (0, -1, 1),
    "angular_accel": (0, -2, 1),
    "angular_jerk": (0, -3, 1),
    "dimensionless": (0, 0, 0),
}

_SI_NAMES = {
    "length": "m",
    "time": "s",
    "speed": "m/s",
    "accel": "m/s^2",
    "jerk": "m/s^3",
    "angle": "rad",
    "angular_speed": "rad/s",
    "angular_accel": "rad/s^2",
    "angular_jerk": "rad/s^3",
    "dimensionless": "a plain number",
}

_ARTICLE_NAMES = {
    "length": "a length",
    "time": "a time",
    "speed": "a speed",
    "accel": "an acceleration",
    "jerk": "a jerk",
    "angle": "an angle",
    "angular_speed": "an angular speed",
    "angular_accel": "an angular acceleration",
    "angular_jerk": "an angular jerk",
    "dimensionless": "a plain number",
}

_EXAMPLES = {
    "length": "e.g. 2um, 431.8 mm, 0.1",
    "time": "e.g. 2ms, 0.002",
    "speed": "e.g. 500mm/s, 0.5 m/s",
    "accel": "e.g. 5m/s^2, 5 m/s2",
    "jerk": "e.g. 200m/s^3",
    "angle": "e.g. 90deg, 1.2rad",
    "angular_speed": "e.g. 20deg/s",
    "angular_accel": "e.g. 200deg/s^2",
    "angular_jerk": "e.g. 5000deg/s^3",
    "dimensionless": "e.g. 0.5",
}

_NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
# The longest text a quantity may be ("-1.2345678901234567e-300 mm/s^2" is 31).
MAX_QUANTITY_CHARS = 100
_QUANTITY = re.compile(rf"^\s*({_NUMBER})\s*(.*?)\s*$")
_UNIT = re.compile(r"^([^\s/^]+)(?:\s*/\s*([^\s/^]+?)\s*(?:\^?\s*([23]))?)?$")


def _base_unit(name: str) -> tuple[float, tuple[int, int, int]] | None:
    if name in _LENGTH:
        return _LENGTH[name], (1, 0, 0)
    if name in _TIME:
        return _TIME[name], (0, 1, 0)
    if name in _ANGLE:
        return _ANGLE[name], (0, 0, 1)
    return None


def unit_scale(unit: str) -> tuple[float, tuple[int, int, int]]:
    """Scale to SI and dimension of a unit string such as ``mm/s^2``.

    Raises
    ------
    InputError
        For an unknown unit.
    """
    text = unit.strip().replace("²", "^2").replace("³", "^3")
    m = _UNIT.match(text)
    if not m:
        raise InputError(
            f"unknown unit {unit!r}", expected="a unit such as mm, ms, deg, mm/s, m/s^2"
        )
    num, den, power = m.group(1), m.group(2), m.group(3)
    base = _base_unit(num)
    if base is None:
        where = "" if num == text else f" in {unit!r}"
        raise InputError(
            f"unknown unit {num!r}{where}",
            expected="a length (m, mm, um, in), time (s, ms), angle (rad, deg) or their rates (mm/s, m/s^2, deg/s)",
        )
    scale, dim = base
    if den is not None:
        if den not in _TIME:
            raise InputError(
                f"unknown unit {den!r} after '/' in {unit!r}",
                expected="a time unit: s, ms, us, min",
            )
        p = int(power) if power else 1
        scale /= _TIME[den] ** p
        dim = (dim[0], dim[1] - p, dim[2])
    return scale, dim


def parse_unit(unit: str, kind: str, *, what: str = "unit") -> float:
    """Scale factor to SI of a unit name of the given kind (``mm`` -> 1e-3)."""
    if not isinstance(unit, str):
        raise InputError(
            f"{what} {unit!r} is not a unit name",
            expected=f"a {kind} unit such as {_SI_NAMES[kind]}",
        )
    try:
        scale, dim = unit_scale(unit)
    except InputError as exc:  # name what was asked for, not every kind of unit
        raise InputError(
            f"{what}: {exc.what}", expected=f"{_ARTICLE_NAMES[kind]} unit such as {_SI_NAMES[kind]}"
        ) from None
    if dim != KINDS[kind]:
        raise InputError(
            f"{what} {unit!r} is not {_ARTICLE_NAMES[kind]} unit",
            expected=f"a unit like {_SI_NAMES[kind]}",
        )
    return scale


def _short_text(value: str, kind: str, what: str) -> str:
    """``value`` if short enough to be a quantity (the pattern would backtrack for long)."""
    if len(value) > MAX_QUANTITY_CHARS:
        raise InputError(
            f"{what} is a text of {len(value)} characters",
            expected=f"{_ARTICLE_NAMES[kind]} ({_EXAMPLES[kind]})",
        )
    return value


def parse_quantity(
    value: object,
    kind: str,
    *,
    what: str = "value",
    default_unit: str | None = None,
    positive: bool = False,
    nonnegative: bool = False,
) -> float:
    """Parse a number or a string with a unit into SI.

    Parameters
    ----------
    value
        A number (SI, or in ``default_unit``) or a string such as ``"500mm/s"``.
    kind
        One of :data:`KINDS`.
    what
        The quantity's name, for messages (``"--period"``, ``"joint 2 vmax"``).
    default_unit
        The unit of a bare number (waypoint coordinates); SI when None.
    positive, nonnegative
        Require a value > 0 or >= 0.

    Returns
    -------
    float
        The value in SI units.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown quantity kind {kind!r}")
    bare_scale = 1.0 if default_unit is None else parse_unit(default_unit, kind)
    if isinstance(value, bool) or value is None:
        raise InputError(
            f"{what} is {value!r}", expected=f"{_ARTICLE_NAMES[kind]} ({_EXAMPLES[kind]})"
        )
    if isinstance(value, int | float):
        try:
            result = float(value) * bare_scale
        except OverflowError:  # an int beyond the float range (YAML reads digits as int)
            raise InputError(f"{what} is too large", expected="a finite number") from None
    elif isinstance(value, str):
        m = _QUANTITY.match(_short_text(value, kind, what))
        if not m:
            raise InputError(
                f"{what} {value!r} is not a number with an optional unit", expected=_EXAMPLES[kind]
            )
        number, unit = float(m.group(1)), m.group(2)
        if unit:
            try:
                scale, dim = unit_scale(unit)
            except InputError as exc:
                raise InputError(
                    f"{what} {value!r}: {exc.what}",
                    expected=f"{_ARTICLE_NAMES[kind]} ({_EXAMPLES[kind]})",
                ) from None
            if dim != KINDS[kind]:
                raise InputError(
                    f"{what} {value!r} has a unit of the wrong kind",
                    expected=f"{_ARTICLE_NAMES[kind]} ({_EXAMPLES[kind]})",
                )
            result = number * scale
        else:
            result = number * bare_scale
    else:
        raise InputError(
            f"{what} {value!r} is not a number",
            expected=f"{_ARTICLE_NAMES[kind]} ({_EXAMPLES[kind]})",
        )
    if not math.isfinite(result):
        raise InputError(f"{what} {value!r} is not finite", expected="a finite number")
    if positive and not result > 0:
        raise InputError(f"{what} {value!r} is not positive", expected="a value > 0")
    if nonnegative and result < 0:
        raise InputError(f"{what} {value!r} is negative", expected="a value >= 0")
    return result


# The kind of every named quantity that options and job files share.
QUANTITY_FIELDS = {
    "period": "time",
    "tol": "length",
    "vmax": "speed",
    "amax": "accel",
    "jmax": "jerk",
    "vstep": "speed",
    "blend": "length",
    "corner_angle": "angle",
    "fit_tol": "length",
    "wmax": "angular_speed",
    "alphamax": "angular_accel",
}


def si_name(kind: str) -> str:
    """The SI unit written in files and messages for a kind."""
    return _SI_NAMES[kind]


# Bare numbers above these (SI) are probably in another unit: 500 meant as
# mm/s, 2 meant as um. A warning, not an error: the value is legal.
_PLAUSIBLE_MAX = {"speed": 10.0, "length": 1e-2, "time": 1.0, "accel": 500.0, "jerk": 1e5}
_LIKELY_UNIT = {"speed": "mm/s", "length": "um", "time": "ms", "accel": "mm/s^2", "jerk": "mm/s^3"}


def implausible_bare_number(value: object, kind: str, si_value: float, what: str) -> str | None:
    """A warning text when a unit-less value is suspiciously large for its kind, else None."""
    bare = isinstance(value, int | float) or (
        isinstance(value, str) and _QUANTITY.match(value) and not _QUANTITY.match(value).group(2)
    )
    limit = _PLAUSIBLE_MAX.get(kind)
    if not bare or limit is None or not si_value > limit:
        return None
    return (
        f"{what} {value} is read as {si_value:g} {_SI_NAMES[kind]} (a bare number is SI); "
        f"if you meant {value}{_LIKELY_UNIT[kind]}, write the unit"
    )
