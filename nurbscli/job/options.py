"""Option and job-file values to core values, through the one unit parser.

Errors name the field (``{vmax}``); the shell renders it as the option or the
job-file key that gave it.
"""

from __future__ import annotations

import math
from dataclasses import replace

from nurbscli.errors import InputError, warn
from nurbscli.plan.angular_limits import AngularLimits
from nurbscli.plan.limits import Limits
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings
from nurbscli.units import QUANTITY_FIELDS, implausible_bare_number, parse_quantity, si_name

# The physical range of each limit (SI), with the reason for its bounds: a value
# outside is a typo or a unit mix-up, not a job, and is refused (exit 2) before
# any work rather than ending in round-off, overflow or a schedule of ages.
# Options and job keys share them (both go through parse_value).
RANGES = {
    "period": (1e-6, 10.0, "a servo period from 1 us to 10 s"),
    "tol": (1e-12, None, "below 1e-12 m a chord error is round-off of the coordinates"),
    "vmax": (1e-9, 1e3, "a path speed from 1 nm/s to 1 km/s (no manipulator moves a tool faster)"),
    "amax": (1e-6, 1e6, "an acceleration from 1 um/s^2 to 1e6 m/s^2 (100,000 g)"),
    "jmax": (1e-6, 1e9, "a jerk from 1 um/s^3 to 1e9 m/s^3"),
    "vstep": (1e-12, 1e3, "a velocity step from 1e-12 m/s to 1 km/s"),
    "wmax": (1e-6, 1e4, "an angular speed from 1e-6 rad/s to 1e4 rad/s"),
    "alphamax": (1e-6, 1e7, "an angular acceleration from 1e-6 rad/s^2 to 1e7 rad/s^2"),
}


def check_range(si: float, raw, field: str) -> None:
    """Refuse a value outside its field's physical range (exit 2, naming the bound)."""
    if field not in RANGES:
        return
    lo, hi, reason = RANGES[field]
    unit = si_name(QUANTITY_FIELDS[field])
    if si < lo:
        raise InputError(
            f"{{{field}}} {raw!r} is below {lo:g} {unit}",
            expected=f"at least {lo:g} {unit}: {reason}",
            fields=field,
        )
    if hi is not None and si > hi:
        raise InputError(
            f"{{{field}}} {raw!r} is above {hi:g} {unit}",
            expected=f"at most {hi:g} {unit}: {reason}",
            fields=field,
        )


def parse_value(raw, kind: str, field: str, label) -> float | None:
    """One positive quantity in SI (None stays None), inside its physical range
    (:data:`RANGES`); a bare number implausibly large for its kind (vmax 500)
    gets a warning, since it is probably in another unit. ``label`` spells the
    field in messages."""
    if raw is None:
        return None
    try:
        si = parse_quantity(raw, kind, what="{" + field + "}", positive=True)
    except InputError as exc:
        exc.fields = (field, *exc.fields)
        raise
    check_range(si, raw, field)
    note = implausible_bare_number(raw, kind, si, label(field))
    if note:
        warn(note)
    return si


def parse_limits(*, period, tol, vmax, amax=None, jmax=None, label) -> Limits:
    """The Cartesian limits from option (or job-file) values."""
    if jmax is not None and amax is None:
        raise InputError(
            "{jmax} given without {amax}",
            expected="an acceleration bound as well: the jerk-limited profile needs one",
            fields=("jmax", "amax"),
        )
    raw = {"period": period, "tol": tol, "vmax": vmax, "amax": amax, "jmax": jmax}
    return Limits(**{k: parse_value(v, QUANTITY_FIELDS[k], k, label) for k, v in raw.items()})


def parse_angular(*, wmax=None, alphamax=None, label) -> AngularLimits:
    """The tool's angular limits from option (or job-file) values, e.g. 60deg/s, 300deg/s^2."""
    return AngularLimits(
        wmax=parse_value(wmax, QUANTITY_FIELDS["wmax"], "wmax", label),
        alphamax=parse_value(alphamax, QUANTITY_FIELDS["alphamax"], "alphamax", label),
    )


def parse_count(raw, field: str) -> int | None:
    """A whole number >= 1 (None stays None), written as digits or as 2e7."""
    if raw is None:
        return None
    value = None
    if isinstance(raw, int) and not isinstance(raw, bool):
        value = raw
    elif isinstance(raw, float | str):
        try:
            number = float(raw)
        except ValueError:
            number = math.nan
        if math.isfinite(number) and number == int(number):
            value = int(number)
    if value is None or value < 1:
        raise InputError(
            f"{{{field}}} {raw!r} is not a whole number >= 1",
            expected="a count, e.g. 20000000 or 2e7",
            fields=field,
        )
    return value


def planner_settings(max_setpoints=None) -> PlannerSettings:
    """The planner's settings with the option (or job key) ``max_setpoints`` applied."""
    count = parse_count(max_setpoints, "max_setpoints")
    return DEFAULT_PLANNER if count is None else replace(DEFAULT_PLANNER, max_setpoints=count)
