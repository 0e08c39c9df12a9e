"""A previous run's ``summary.json``, read for where the robot ended (``end_q``).

``--start-from SUMMARY.json`` (job key ``start_from``) starts a job where an
earlier one ended (formats-2 section 6); a missing or malformed file is an
InputError about that field (exit 2).
"""

from __future__ import annotations

import json
import math

from nurbscli.errors import InputError
from nurbscli.io.atomic import read_text

_EXPECTED = "a summary.json with end_q, from nurbs run or interpolate --summary with a robot"


def _finite(v: int | float) -> bool:
    """A finite number that converts to a float (an int of 400 digits does not)."""
    return abs(v) < 1e300 if isinstance(v, int) else math.isfinite(v)


def read_end_q(path: str) -> list[float]:
    """``end_q`` of a summary file: the joints [rad or m] at its last setpoint.

    Raises
    ------
    InputError (fields ``start_from``)
        The file is missing or unreadable, not JSON, or has no list of
        finite numbers ``end_q``; the message names the file.
    """
    try:
        text, name = read_text(path)
    except InputError as exc:
        raise InputError(
            f"{{start_from}} {path}: {exc.what}", expected=_EXPECTED, fields="start_from"
        ) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{{start_from}} {name}: not JSON (line {exc.lineno}: {exc.msg})",
            expected=_EXPECTED,
            fields="start_from",
        ) from None
    except (ValueError, RecursionError) as exc:  # a 5,000-digit integer, nesting too deep
        reason = "nested too deeply" if isinstance(exc, RecursionError) else str(exc).split(";")[0]
        raise InputError(
            f"{{start_from}} {name}: not JSON ({reason})", expected=_EXPECTED, fields="start_from"
        ) from None
    end_q = doc.get("end_q") if isinstance(doc, dict) else None
    if end_q is None:
        raise InputError(
            f"{{start_from}} {name} has no end_q", expected=_EXPECTED, fields="start_from"
        )
    if (
        not isinstance(end_q, list)
        or not end_q
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and _finite(v) for v in end_q
        )
    ):
        raise InputError(
            f"{{start_from}} {name}: end_q = {json.dumps(end_q)[:80]} is not a list of numbers",
            expected=_EXPECTED,
            fields="start_from",
        )
    return [float(v) for v in end_q]
