"""Figures of merit of a set of setpoints: what binds, how close to optimal."""

from __future__ import annotations

import numpy as np

from nurbscli.constants import BIND_FRACTION, START_DISTANCE_NOTE
from nurbscli.plan.constraints import Limits
from nurbscli.plan.setpoints import Setpoints


def servo_differences(sp: Setpoints, period: float) -> dict:
    """What the servo sees: finite differences of the samples.

    speed |x_{k+1}-x_k|/T, acceleration |second difference of x|/T^2 and
    jerk |third difference of s|/T^3, their maxima.
    """
    x = sp.xyz
    out = {
        "fd_speed_max": float(np.max(np.linalg.norm(np.diff(x, axis=0), axis=1)) / period),
        "fd_accel_max": float(
            np.max(np.linalg.norm(np.diff(x, 2, axis=0), axis=1), initial=0.0) / period**2
        ),
        "fd_jerk_max": float(np.max(np.abs(np.diff(sp.s, 3)), initial=0.0) / period**3),
    }
    return out


def binding_masks(
    sp: Setpoints, limits: Limits, speed_sources: dict | None = None, s_grid=None
) -> dict:
    """Where each limit binds: {name: (N,) bool}, within BIND_FRACTION of it."""
    near = 1.0 - BIND_FRACTION
    masks = {"vmax": sp.feed >= near * limits.vmax}
    if speed_sources is not None and s_grid is not None:
        for name, lim in speed_sources.items():
            if name != "vmax":
                masks[name] = sp.feed >= near * np.interp(sp.s, s_grid, np.minimum(lim, 1e300))
    if limits.amax is not None:
        masks["amax"] = np.hypot(sp.accel, sp.accel_normal) >= near * limits.amax
    if limits.jmax is not None:
        masks["jmax"] = np.abs(sp.jerk) >= near * limits.jmax
    return masks


def binding_shares(masks: dict) -> dict:
    """Share of setpoints at which each limit binds."""
    return {name: float(np.mean(mask)) for name, mask in masks.items()}


def binding_spans(t: np.ndarray, masks: dict, top: int = 3) -> dict:
    """For each limit, its longest binding stretches as [t_start, t_end] [s], in time order."""
    spans = {}
    for name, mask in masks.items():
        if not mask.any():
            continue
        edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
        starts = np.flatnonzero(edges == 1)
        ends = np.flatnonzero(edges == -1) - 1
        order = np.argsort(ends - starts)[::-1][:top]
        spans[name] = [[float(t[starts[i]]), float(t[ends[i]])] for i in sorted(order)]
    return spans


def summarize(
    sp: Setpoints,
    limits: Limits,
    *,
    scheduler: str,
    fluctuation: float,
    lower_bound: float | None,
    shares: dict,
) -> dict:
    """The interpolation summary (JSON-ready, SI units)."""
    amag = np.hypot(sp.accel, sp.accel_normal)
    duration = float(sp.t[-1])
    out = {
        "scheduler": scheduler,
        "duration": duration,
        "setpoints": int(sp.count),
        "path_length": float(sp.s[-1]),
        "period": limits.period,
        "tol": limits.tol,
        "vmax": limits.vmax,
        "amax": limits.amax,
        "jmax": limits.jmax,
        "max_chord_error": float(sp.chord_error.max()),
        "chord_error_over_tol": int(np.count_nonzero(sp.chord_error > limits.tol)),
        "max_feed": float(sp.feed.max()),
        "max_accel": float(amag.max()),
        "max_jerk": float(np.abs(sp.jerk).max()),
        "binding_share": shares,
        "time_optimal_bound": lower_bound,
        "ratio_to_optimum": (duration / lower_bound) if lower_bound else None,
        "feed_fluctuation": fluctuation,
    }
    out.update(servo_differences(sp, limits.period))
    return out


def human_line(summary: dict) -> str:
    """One line for stderr."""
    ratio = summary.get("ratio_to_optimum")
    binds = (
        ", ".join(f"{k} {v:.0%}" for k, v in summary["binding_share"].items() if v > 0) or "none"
    )
    text = (
        f"{summary['scheduler']}: {summary['duration']:.3f} s, {summary['setpoints']} setpoints, "
        f"{summary['path_length'] * 1e3:.1f} mm; max chord error {summary['max_chord_error'] * 1e6:.3f} um "
        f"(tol {summary['tol'] * 1e6:.3g} um); max feed {summary['max_feed'] * 1e3:.1f} mm/s, "
        f"|a| {summary['max_accel']:.3g} m/s^2, jerk {summary['max_jerk']:.3g} m/s^3; binds: {binds}"
    )
    if ratio:
        # the bound has no jerk limit: a jerk-limited run is compared with the
        # acceleration-limited optimum, and says so
        bound = "the no-jerk bound" if summary.get("jmax") else "optimum"
        text += f"; {ratio:.4f}x {bound}"
    text += f"; fluctuation {summary['feed_fluctuation']:.1e}"
    return text + start_note(summary)


def start_note(summary: dict) -> str:
    """'; the robot at home is ... from the first waypoint' when it is far enough to matter."""
    start = summary.get("start_distance")
    if start is None or not start > START_DISTANCE_NOTE:
        return ""
    return (
        f"; the robot at home is {start * 1e3:.1f} mm from the first waypoint: move it there first"
    )
