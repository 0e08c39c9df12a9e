"""The Cartesian limits of the tool point, as one validated value."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.errors import InputError


@dataclass(frozen=True, kw_only=True)
class Limits:
    """Cartesian limits of the tool point.

    Attributes
    ----------
    period : float [s]   servo period T
    tol : float [m]      chord tolerance
    vmax : float [m/s]   path speed limit
    amax : float [m/s^2] or None, bound on |tool acceleration| (tangential and centripetal)
    jmax : float [m/s^3] or None, bound on the tangential jerk d3s/dt3
    """

    period: float
    tol: float
    vmax: float
    amax: float | None = None
    jmax: float | None = None

    def __post_init__(self) -> None:
        for name in ("period", "tol", "vmax", "amax", "jmax"):
            value = getattr(self, name)
            if value is None and name in ("amax", "jmax"):
                continue
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                shown = (
                    float(value) if isinstance(value, np.floating) else value
                )  # not np.float64(…)
                raise InputError(
                    f"{{{name}}} is {shown!r}", expected="a finite value > 0", fields=name
                )
        if self.jmax is not None and self.amax is None:
            raise InputError(
                "{jmax} given without {amax}",
                expected="an acceleration bound as well: the jerk-limited profile needs one",
                fields=("jmax", "amax"),
            )
