"""The stages composed: curve -> setpoints (-> joints), with their summary and metadata."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from nurbscli.plan.constraints import Limits
from nurbscli.errors import InputError
from nurbscli.curve.fitting import Fit
from nurbscli.plan.setpoints import Setpoints

SCHEDULERS = ("lookahead", "paper")


@dataclass(frozen=True, kw_only=True, eq=False)
class Interpolation:
    setpoints: Setpoints
    summary: dict
    meta: dict
    plan: object | None = None
    extra: dict = field(default_factory=dict)


def parse_limits(*, period, tol, vmax, amax=None, jmax=None, label=lambda name: f"--{name}"):
    """The Cartesian limits from option (or job-file) values, through the one unit parser.

    A bare number is SI; one that is implausibly large for its kind (--vmax 500)
    gets a warning line, since it is probably in another unit.
    """
    from nurbscli.errors import warn
    from nurbscli.units import implausible_bare_number, parse_quantity

    def value(raw, kind, name):
        if raw is None:
            return None
        si = parse_quantity(raw, kind, what=label(name), positive=True)
        note = implausible_bare_number(raw, kind, si, label(name))
        if note:
            warn(note)
        return si

    if jmax is not None and amax is None:
        raise InputError(
            f"{label('jmax')} given without {label('amax')}",
            expected="an acceleration bound as well: the jerk-limited profile needs one",
        )
    return Limits(
        period=value(period, "time", "period"),
        tol=value(tol, "length", "tol"),
        vmax=value(vmax, "speed", "vmax"),
        amax=value(amax, "accel", "amax"),
        jmax=value(jmax, "jerk", "jmax"),
    )


def check_scheduler_options(
    scheduler: str,
    limits: Limits,
    *,
    adapt: bool,
    vstep: float | None,
    label=lambda name: f"--{name.replace('_', '-')}",
) -> None:
    """Reject option combinations that do not belong together (exit 2)."""
    if scheduler not in SCHEDULERS:
        raise InputError(f"{label('scheduler')} {scheduler!r}", expected="lookahead or paper")
    if scheduler == "paper":
        if limits.amax is not None or limits.jmax is not None:
            raise InputError(
                f"{label('scheduler')} paper takes no {label('amax')} or {label('jmax')}",
                expected="the paper's limits only: period, tol, vmax",
            )
        if vstep is not None and not vstep > 0:
            raise InputError(f"{label('vstep')} {vstep!r}", expected="a speed > 0")
    else:
        if not adapt:
            raise InputError(
                "--no-adapt belongs to --scheduler paper", expected="--scheduler paper --no-adapt"
            )
        if vstep is not None:
            raise InputError(
                f"{label('vstep')} belongs to {label('scheduler')} paper",
                expected="the paper scheduler with vstep, or no vstep",
            )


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
    from nurbscli.curve.chord import feed_fluctuation, segment_arc_lengths
    from nurbscli.job.summary import binding_masks, binding_shares, binding_spans, summarize

    check_scheduler_options(scheduler, limits, adapt=adapt, vstep=vstep)
    curve = fit.curve
    joint_ctx = None
    if robot is not None:
        from nurbscli.robot.joint_limits import JointContext

        joint_ctx = JointContext(robot=robot, curve=curve, limits=limits, mode=joint_limits)
    extra = joint_ctx.constraints if (joint_ctx is not None and joint_limits == "slow") else None
    plan = None
    if scheduler == "paper":
        from nurbscli.plan.paper import interpolate_paper

        sp = interpolate_paper(curve, limits, adapt=adapt, vstep=vstep)
        scheduled = sp.feed[1:] * limits.period
        arc = segment_arc_lengths(curve, sp.u)
        # the final step is cut short to land on the end; it has no schedule
        fluct = feed_fluctuation(arc[:-1], scheduled[:-1], limits.vmax * limits.period)
        masks = binding_masks(sp, limits)
        label = "paper" if adapt else "paper (no adaptation)"
    else:
        from nurbscli.plan.lookahead import interpolate_lookahead

        plan = interpolate_lookahead(
            curve,
            limits,
            extra_constraints=extra,
            verify=joint_ctx.violations if extra is not None else None,
        )
        sp = plan.setpoints
        arc = segment_arc_lengths(curve, sp.u)
        fluct = feed_fluctuation(arc, np.diff(sp.s), limits.vmax * limits.period)
        masks = binding_masks(sp, limits, plan.extra["sources"], plan.grid.s)
        label = "lookahead"
    lower = None
    if bound:
        from nurbscli.plan.lookahead import time_optimal_bound

        lower = time_optimal_bound(curve, limits, extra_constraints=extra)
    summary = summarize(
        sp,
        limits,
        scheduler=label,
        fluctuation=fluct,
        lower_bound=lower,
        shares=binding_shares(masks),
    )
    summary["binding_spans"] = binding_spans(sp.t, masks)
    if joint_ctx is not None:
        sp, joint_summary = joint_ctx.attach(sp, plan)
        summary["binding_spans"].update(joint_summary.pop("joint_binding_spans"))
        summary["binding_share"].update(joint_summary["joint_binding_share"])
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


def run_job(job, out_dir: str, *, plots: bool = True, fmt: str = "png", dpi: int = 100) -> dict:
    """fit -> interpolate (-> IK) -> constant-feed comparison -> plots, into out_dir.

    Everything is built in a temporary folder beside out_dir and renamed
    into place at the end, so a failure at any stage leaves no output folder.
    """
    import json
    import shutil
    import tempfile
    from pathlib import Path

    from nurbscli.curve.fitting import fit_waypoints
    from nurbscli.io.curve_file import write_curve
    from nurbscli.io.setpoint_csv import (
        format_setpoints,
        parse_setpoints,
        read_setpoints,
        write_setpoints,
    )
    from nurbscli.io.waypoint_file import load_waypoints
    from nurbscli.units import parse_quantity

    check_run_folder(out_dir)  # before any work: refuse to clobber what is there

    def q(key, kind, optional=False):
        value = getattr(job, key)
        if value is None and optional:
            return None
        return parse_quantity(value, kind, what=job.label(key), positive=True)

    try:
        limits = parse_limits(
            period=job.period,
            tol=job.tol,
            vmax=job.vmax,
            amax=job.amax,
            jmax=job.jmax,
            label=job.label,
        )
        vstep = q("vstep", "speed", True)
        check_scheduler_options(job.scheduler, limits, adapt=True, vstep=vstep, label=job.label)
    except InputError as exc:
        raise job.locate(exc) from None
    points, wp_name = load_waypoints(job.waypoints, job.units)
    try:
        fit = fit_waypoints(
            points,
            param=job.param,
            end=job.end,
            start_tangent=job.start_tangent,
            end_tangent=job.end_tangent,
        )
    except InputError as exc:
        raise exc.located(file=wp_name) from None
    from dataclasses import replace

    fit = replace(fit, name=job.name)
    robot = None
    if job.robot is not None:
        from nurbscli.io.robot_file import load_robot

        robot = load_robot(job.robot)
    result = interpolate(
        fit,
        limits,
        scheduler=job.scheduler,
        vstep=vstep,
        source="curve.yaml",
        name=job.name,
        robot=robot,
        joint_limits=job.joint_limits,
    )
    # the paper's Fig. 7 comparison: the same path at constant feed vmax
    from nurbscli.plan.paper import interpolate_paper

    constant = interpolate_paper(
        fit.curve, Limits(period=limits.period, tol=limits.tol, vmax=limits.vmax), adapt=False
    )
    summary = dict(result.summary)
    summary["name"] = job.name
    summary["constant_feed"] = {
        "max_chord_error": float(constant.chord_error.max()),
        "time_of_max_chord_error": float(constant.t[int(np.argmax(constant.chord_error))]),
        "s_of_max_chord_error": float(constant.s[int(np.argmax(constant.chord_error))]),
        "duration": float(constant.t[-1]),
        "chord_error_over_tol": int(np.count_nonzero(constant.chord_error > limits.tol)),
    }
    sp = result.setpoints

    target = Path(out_dir)
    check_run_folder(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; a result is not
        write_curve(fit, str(tmp / "curve.yaml"))
        write_setpoints(str(tmp / "setpoints.csv"), sp, result.meta)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if plots:
            from nurbscli.plotting import render_plots

            columns, meta = read_setpoints(str(tmp / "setpoints.csv"))
            comp_meta = dict(result.meta, scheduler="constant feed")
            text = format_setpoints(constant, comp_meta).decode("utf-8")
            comparison, _ = parse_setpoints(text, "constant feed")
            render_plots(
                columns, meta, tmp / "plots", fmt=fmt, dpi=dpi, comparison=comparison, job=job.name
            )
        _replace_folder(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary


RUN_FOLDER_ENTRIES = {"curve.yaml", "setpoints.csv", "summary.json", "plots"}


def check_run_folder(target) -> None:
    """The output folder of a run must be new, or one a previous run wrote.

    A run replaces its folder as a whole; anything else at that path (a
    file, a device, a folder with other files) is refused rather than lost.
    """
    from pathlib import Path

    target = Path(target)
    if not target.exists() and not target.is_symlink():
        return
    if target.is_symlink() or not target.is_dir():
        raise InputError(
            "exists and is not a folder",
            expected="a new folder, or one written by nurbs run",
            file=str(target),
        )
    extra = sorted(p.name for p in target.iterdir() if p.name not in RUN_FOLDER_ENTRIES)
    if extra:
        raise InputError(
            f"exists and holds other files ({', '.join(extra[:3])}{', ...' if len(extra) > 3 else ''})",
            expected="a new folder, or one written by nurbs run (curve.yaml, setpoints.csv, summary.json, plots/)",
            file=str(target),
        )


def _replace_folder(tmp, target) -> None:
    """Move the finished folder into place, replacing a previous run's."""
    import shutil
    import tempfile
    from pathlib import Path

    check_run_folder(target)
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
        target.rename(old / target.name)
    tmp.rename(target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def run_line(summary: dict) -> str:
    """The short human summary of `nurbs run`."""
    spans = summary.get("binding_spans", {})

    def stretch(a: float, b: float) -> str:
        first, last = f"{a:.2f}", f"{b:.2f}"
        return f"{first} s" if first == last else f"{first}-{last} s"

    where = (
        "; ".join(f"{k} at " + ", ".join(stretch(a, b) for a, b in v) for k, v in spans.items())
        or "no limit binds"
    )
    cf = summary.get("constant_feed", {})
    text = (
        f"{summary['name']}: {summary['duration']:.3f} s, {summary['setpoints']} setpoints, "
        f"max chord error {summary['max_chord_error'] * 1e6:.3f} um (tol {summary['tol'] * 1e6:.3g} um"
    )
    if cf:
        text += f"; constant feed: {cf['max_chord_error'] * 1e6:.3f} um at {cf['time_of_max_chord_error']:.3f} s"
    text += f"); binds (longest stretches): {where}"
    from nurbscli.job.summary import start_note

    return text + start_note(summary)
