"""Option and job-file values to core values, through the one unit parser.

Errors name the field (``{vmax}``); the shell renders it as the option or the
job-file key that gave it.
"""

from __future__ import annotations

from nurbscli.errors import InputError, warn
from nurbscli.plan.limits import Limits
from nurbscli.units import QUANTITY_FIELDS, implausible_bare_number, parse_quantity


def parse_value(raw, kind: str, field: str, label) -> float | None:
    """One positive quantity in SI (None stays None); a bare number implausibly
    large for its kind (vmax 500) gets a warning, since it is probably in
    another unit. ``label`` spells the field in messages."""
    if raw is None:
        return None
    try:
        si = parse_quantity(raw, kind, what="{" + field + "}", positive=True)
    except InputError as exc:
        exc.fields = (field, *exc.fields)
        raise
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
