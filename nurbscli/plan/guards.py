"""Resource guards: the size of a schedule, estimated before any of it is allocated.

Every scheduler writes one setpoint a servo period, and the look-ahead plans
on a grid of a node every few servo steps (twice as fine for the summary's
lower bound). Both counts follow from the path length, the limits and the
period alone: no schedule traverses the path faster than

    L / vmax,  2 sqrt(L / amax) (at rest at both ends),  (32 L / jmax)^(1/3)
    (and at zero acceleration there: the pure-jerk rest-to-rest minimum),

so a job that would run for hours or fill the memory (``vmax`` 1e-6 m/s, a
tiny period on a long path) is refused at once, with exit 1, naming the
estimate and what to change, instead of failing late. The estimates are
lower bounds: what they refuse could not have been done within the limit.
The paper scheduler has the same guard, a slowest feed (half its velocity
decrement: a cycle always moves on) and a cap on its cycles.
"""

from __future__ import annotations

import math

from nurbscli.errors import InfeasibleError
from nurbscli.plan.limits import Limits
from nurbscli.plan.settings import DEFAULT_PLANNER, PlannerSettings

# The paper's search lowers the feed by vstep until its estimate fits, up to
# vmax/vstep times every servo cycle; more decrements than this a cycle is a
# velocity resolution no servo has, and hours of the per-cycle loop.
PAPER_MAX_DECREMENTS = 10_000


class ScheduleTooLarge(InfeasibleError):
    """A schedule refused for its size (exit 1); its fields are the limits to change."""


def shortest_duration(length: float, limits: Limits) -> tuple[float, str]:
    """A lower bound on any schedule's time over a path of ``length`` [s], and the
    limit that sets it (``vmax``, ``amax`` or ``jmax``)."""
    times = {"vmax": length / limits.vmax}
    if limits.amax is not None:  # from rest, accelerate half way and brake the rest
        times["amax"] = 2.0 * math.sqrt(length / limits.amax)
    if limits.jmax is not None:  # jerk +j, -j, -j, +j: at rest, acceleration 0 at both ends
        times["jmax"] = (32.0 * length / limits.jmax) ** (1.0 / 3.0)
    field = max(times, key=times.get)
    return times[field], field


def setpoint_estimate(length: float, limits: Limits) -> tuple[float, str]:
    """At least this many setpoints, and the limit that sets the count."""
    duration, field = shortest_duration(length, limits)
    return duration / limits.period + 1.0, field


def node_estimate(
    length: float, limits: Limits, settings: PlannerSettings = DEFAULT_PLANNER, *, bound=True
) -> float:
    """At least this many nodes on the finest planning grid (the lower bound's, with ``bound``)."""
    spacing = min(
        settings.grid_steps_per_node * limits.vmax * limits.period,
        length / settings.grid_min_nodes,
    )
    refine = settings.bound_grid_refine if bound else 1.0
    return refine * length / spacing


def _count(n: float) -> str:
    return f"{math.ceil(n)}" if n < 1e9 else f"{n:.3g}"


def _at(length: float, limits: Limits, field: str) -> str:
    value = getattr(limits, field)
    unit = {"vmax": "m/s", "amax": "m/s^2", "jmax": "m/s^3"}[field]
    rest = " from rest to rest" if field != "vmax" else ""
    return (
        f"{length * 1e3:.1f} mm{rest} at {{{field}}} {value:g} {unit}, "
        f"{{period}} {limits.period:g} s"
    )


def check_schedule(
    length: float,
    limits: Limits,
    settings: PlannerSettings = DEFAULT_PLANNER,
    *,
    grid: bool = True,
    bound: bool = True,
) -> None:
    """Refuse (exit 1) a schedule whose setpoints or planning nodes would pass the limits.

    ``grid``: the scheduler plans on a grid (the look-ahead; with ``bound`` also
    the summary's finer one); the paper's does not.
    """
    count, field = setpoint_estimate(length, limits)
    if count > settings.max_setpoints:
        raise ScheduleTooLarge(
            f"the path needs at least {_count(count)} setpoints ({_at(length, limits, field)})",
            expected=f"at most {settings.max_setpoints} setpoints: a larger {{{field}}} or "
            "{period}, a shorter path, or {max_setpoints} N",
            fields=(field, "period", "max_setpoints"),
        )
    nodes = node_estimate(length, limits, settings, bound=bound) if grid else 0.0
    if nodes > settings.grid_max_nodes:
        raise ScheduleTooLarge(
            f"the path needs at least {_count(nodes)} planning nodes "
            f"({_at(length, limits, 'vmax')}: a node every "
            f"{settings.grid_steps_per_node:g} servo steps"
            + (
                f", {settings.bound_grid_refine:g} times finer for the lower bound)"
                if bound
                else ")"
            ),
            expected=f"at most {settings.grid_max_nodes}: a larger {{vmax}} or {{period}}, "
            "or a shorter path",
            fields=("vmax", "period"),
        )


def check_paper(
    length: float, limits: Limits, vstep: float, adapt: bool, settings=DEFAULT_PLANNER
) -> None:
    """The paper scheduler's guard: its setpoints, and (adapting) the decrements of its search."""
    check_schedule(length, limits, settings, grid=False)
    steps = limits.vmax / vstep
    if not adapt:
        return
    if steps > PAPER_MAX_DECREMENTS:
        raise ScheduleTooLarge(
            f"{{vstep}} {vstep:g} m/s lowers the feed in up to {_count(steps)} steps "
            "every servo cycle",
            expected=f"at most {PAPER_MAX_DECREMENTS}: a {{vstep}} of at least "
            f"{limits.vmax / PAPER_MAX_DECREMENTS:g} m/s ({{vmax}}/{PAPER_MAX_DECREMENTS})",
            fields=("vstep", "vmax"),
        )


def paper_min_speed(vmax: float, vstep: float) -> float:
    """The paper scheduler's slowest feed [m/s]: half a decrement. The last
    decrement may leave the feed anywhere in (0, vstep]; below this a cycle
    would barely move and the loop would creep on for ever."""
    return 0.5 * min(vstep, vmax)


def too_many_setpoints(limits: Limits, settings: PlannerSettings, what: str) -> ScheduleTooLarge:
    """The error of a schedule found, while it is made, to pass the setpoint limit."""
    return ScheduleTooLarge(
        f"{what} needs more than {settings.max_setpoints} setpoints "
        f"({{vmax}} {limits.vmax:g} m/s, {{period}} {limits.period:g} s)",
        expected="a larger {period}, larger limits, a smoother path, or {max_setpoints} N",
        fields=("period", "vmax", "max_setpoints"),
    )


def check_setpoints(duration: float, limits: Limits, settings: PlannerSettings, what: str) -> None:
    """Refuse a planned profile of ``duration`` [s] before its samples are allocated."""
    if duration / limits.period + 1.0 > settings.max_setpoints:
        raise too_many_setpoints(limits, settings, what)
