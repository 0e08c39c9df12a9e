"""The stages composed: curve -> setpoints (-> joints), with their summary and metadata."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nurbscli.errors import InputError
from nurbscli.feedrate import Limits
from nurbscli.fitting import Fit
from nurbscli.setpoints import Setpoints

SCHEDULERS = ("lookahead", "paper")


@dataclass(frozen=True, kw_only=True, eq=False)
class Interpolation:
    setpoints: Setpoints
    summary: dict
    meta: dict
    plan: object | None = None
    extra: dict = field(default_factory=dict)


def check_scheduler_options(scheduler: str, limits: Limits, *, adapt: bool, vstep: float | None) -> None:
    """Reject option combinations that do not belong together (exit 2)."""
    if scheduler not in SCHEDULERS:
        raise InputError(f"--scheduler {scheduler!r}", expected="lookahead or paper")
    if scheduler == "paper":
        if limits.amax is not None or limits.jmax is not None:
            raise InputError("--scheduler paper takes no --amax or --jmax", expected="the paper's limits only: period, tol, vmax")
        if vstep is not None and not vstep > 0:
            raise InputError(f"--vstep {vstep!r}", expected="a speed > 0")
    else:
        if not adapt:
            raise InputError("--no-adapt belongs to --scheduler paper", expected="--scheduler paper --no-adapt")
        if vstep is not None:
            raise InputError("--vstep belongs to --scheduler paper", expected="--scheduler paper --vstep V")


def interpolate(
    fit: Fit,
    limits: Limits,
    *,
    scheduler: str = "lookahead",
    adapt: bool = True,
    vstep: float | None = None,
    source: str | None = None,
    name: str | None = None,
    robot=None,
    joint_limits: str = "slow",
    bound: bool = True,
) -> Interpolation:
    """Run the interpolation stage, and IK when a robot is given."""
    from nurbscli.sampling import feed_fluctuation, segment_arc_lengths
    from nurbscli.summary import binding_shares, summarize

    check_scheduler_options(scheduler, limits, adapt=adapt, vstep=vstep)
    curve = fit.curve
    joint_ctx = None
    if robot is not None:
        from nurbscli.joints import JointContext

        joint_ctx = JointContext(robot=robot, curve=curve, limits=limits, mode=joint_limits)
    extra = joint_ctx.constraints if (joint_ctx is not None and joint_limits == "slow") else None
    plan = None
    if scheduler == "paper":
        from nurbscli.paper import interpolate_paper

        sp = interpolate_paper(curve, limits, adapt=adapt, vstep=vstep)
        scheduled = sp.feed[1:] * limits.period
        arc = segment_arc_lengths(curve, sp.u)
        # the final step is cut short to land on the end; it has no schedule
        fluct = feed_fluctuation(arc[:-1], scheduled[:-1], limits.vmax * limits.period)
        shares = binding_shares(sp, limits)
        label = "paper" if adapt else "paper (no adaptation)"
    else:
        from nurbscli.interpolation import interpolate_lookahead

        plan = interpolate_lookahead(curve, limits, extra_constraints=extra)
        sp = plan.setpoints
        arc = segment_arc_lengths(curve, sp.u)
        fluct = feed_fluctuation(arc, np.diff(sp.s), limits.vmax * limits.period)
        shares = binding_shares(sp, limits, plan.extra["sources"], plan.grid.s)
        label = "lookahead"
    lower = None
    if bound:
        from nurbscli.interpolation import time_optimal_bound

        lower = time_optimal_bound(curve, limits, extra_constraints=extra)
    summary = summarize(sp, limits, scheduler=label, fluctuation=fluct, lower_bound=lower, shares=shares)
    if joint_ctx is not None:
        sp, joint_summary = joint_ctx.attach(sp, plan)
        summary.update(joint_summary)
    meta = {
        "name": name,
        "period": limits.period,
        "tol": limits.tol,
        "vmax": limits.vmax,
        "amax": limits.amax,
        "jmax": limits.jmax,
        "scheduler": label,
        "curve": source,
        "waypoints": fit.waypoints.tolist(),
        "control_points": curve.control_points.tolist(),
    }
    if joint_ctx is not None:
        meta.update(joint_ctx.meta())
    return Interpolation(setpoints=sp, summary=summary, meta=meta, plan=plan)
