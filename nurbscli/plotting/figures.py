"""The five figures: path, chord error, feedrate, joints, joint velocity."""

from __future__ import annotations

import numpy as np

from nurbscli.plotting.metadata import (
    approach_rows,
    finite_or_none,
    meta_list,
    meta_points,
    positive_limit,
    setpoint_counts,
)
from nurbscli.plotting.style import (
    COLORS,
    JOINT_COLORS,
    JOINT_SCALE,
    PATH_MAX_POINTS,
    Q_COLUMN,
    add_legend,
    draw_limits,
    draw_line,
    fmt_g,
    new_figure,
    shade_approach,
)


def path_figure(cols: dict, meta: dict, job: str):
    fig = new_figure()
    ax = fig.add_subplot(projection="3d")
    ax.computed_zorder = False  # markers stay on top of the line they sit on
    xyz = np.column_stack([cols["x"], cols["y"], cols["z"]]) * 1e3
    extent = [xyz]
    rows = approach_rows(meta, len(xyz))
    total, approach = setpoint_counts(meta, len(xyz), rows)
    if rows:  # the tool point during the approach, then the path from its end
        label = f"approach (joint space, {approach} setpoints)"
        ax.plot(*xyz[: rows + 1].T, color=COLORS["approach"], ls=":", lw=1.6, label=label)
        start, xyz = xyz[0], xyz[rows:]
    n = len(xyz)
    drawn = xyz
    if n > PATH_MAX_POINTS:
        idx = np.unique(
            np.append(np.linspace(0, n - 1, PATH_MAX_POINTS).round().astype(int), n - 1)
        )
        drawn = xyz[idx]
    label = f"interpolated path ({total - approach} setpoints)"
    ax.plot(*drawn.T, color=COLORS["main"], lw=1.8, zorder=2, label=label)
    ctrl = meta_points(meta, "control_points")
    if ctrl is not None:
        ctrl = ctrl * 1e3
        ax.plot(
            *ctrl.T,
            color=COLORS["polygon"],
            ls="--",
            lw=0.9,
            marker="s",
            ms=4,
            zorder=1,
            label=f"control polygon ({len(ctrl)} points)",
        )
        extent.append(ctrl)
    wp = meta_points(meta, "waypoints")
    if wp is not None:
        wp = wp * 1e3
        ax.scatter(
            *wp.T,
            color=COLORS["points"],
            s=30,
            depthshade=False,
            zorder=3,
            label=f"waypoints ({len(wp)})",
        )
        extent.append(wp)
    ax.scatter(
        *(start if rows else xyz[0]),
        facecolor="none",
        edgecolor=COLORS["start"],
        linewidth=2.0,
        marker="o",
        s=150,
        depthshade=False,
        zorder=4,
        label="start",
    )
    ax.scatter(
        *xyz[-1], color=COLORS["end"], marker="X", s=80, depthshade=False, zorder=4, label="end"
    )
    _equal_scale_3d(ax, np.vstack(extent))
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    length = cols["s"][-1] - cols["s"][0]
    fig.suptitle(f"{job}: path through the waypoints (length {fmt_g(length * 1e3)} mm)")
    fig.legend(loc="outside right center")
    return fig


def _equal_scale_3d(ax, pts: np.ndarray) -> None:
    """Limits and box aspect so that a millimetre is as long on every axis."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = hi - lo
    biggest = float(span.max()) or 1.0
    span = np.maximum(span, 0.25 * biggest)  # a flat path keeps a visible depth
    mid = 0.5 * (lo + hi)
    half = 0.5 * span * 1.05
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
    ax.set_zlim(mid[2] - half[2], mid[2] + half[2])
    # below 1: the box keeps clear of the axes edges (the legend sits outside right)
    ax.set_box_aspect(tuple(span), zoom=0.92)
    from matplotlib.ticker import MaxNLocator

    for axis, extent in zip((ax.xaxis, ax.yaxis, ax.zaxis), span, strict=True):
        # ticks in proportion to the axis' length: a short axis is not crowded
        axis.set_major_locator(MaxNLocator(nbins=max(2, round(8 * extent / biggest))))


def chord_error_figure(cols: dict, meta: dict, comp: dict | None, job: str, n_columns: int):
    fig = new_figure()
    tol = positive_limit(meta, "tol")
    tol_um = None if tol is None else tol * 1e6
    scheduler = meta.get("scheduler") if isinstance(meta.get("scheduler"), str) else None
    adaptive = "adaptive feedrate" + (f" ({scheduler})" if scheduler else "")
    s_mm = cols["s"] * 1e3
    err_um = cols["chord_error"] * 1e6
    peak = f"max {fmt_g(float(err_um.max()))} µm"
    if comp is None:
        ax = fig.add_subplot()
        draw_line(ax, s_mm, err_um, n_columns, color=COLORS["main"], label=f"{adaptive}, {peak}")
        draw_limits(ax, tol_um, "tolerance {v} µm", symmetric=False)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("path length s [mm]")
        ax.set_ylabel("true chord error [µm]")
        add_legend(ax)
    else:
        top, bottom = fig.subplots(2, 1, sharex=True)
        cs_mm, cerr_um = comp["s"] * 1e3, comp["chord_error"] * 1e6
        comp_label = f"constant feed (no adaptation), max {fmt_g(float(cerr_um.max()))} µm"
        draw_line(top, cs_mm, cerr_um, n_columns, color=COLORS["compare"], label=comp_label)
        draw_line(top, s_mm, err_um, n_columns, color=COLORS["main"], label=f"{adaptive}, {peak}")
        draw_limits(top, tol_um, "tolerance {v} µm", symmetric=False)
        top.set_ylim(bottom=0)
        top.set_ylabel("chord error [µm]")
        top.set_title("adaptive against constant feed", loc="left")
        add_legend(top)
        draw_line(
            bottom, s_mm, err_um, n_columns, color=COLORS["main"], label=f"{adaptive}, {peak}"
        )
        draw_limits(bottom, tol_um, "tolerance {v} µm", symmetric=False)
        bottom.set_ylim(bottom=0)
        bottom.set_ylabel("chord error [µm]")
        bottom.set_title("adaptive run, to scale with the tolerance", loc="left")
        bottom.set_xlabel("path length s [mm]")
        add_legend(bottom)
    fig.suptitle(f"{job}: true chord error along the path")
    return fig


def feedrate_figure(cols: dict, meta: dict, job: str, n_columns: int):
    fig = new_figure()
    panels = [k for k in ("feed", "accel", "jerk") if k in cols]
    axes = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True))
    t = cols["t"]
    for ax, key in zip(axes, panels, strict=True):
        if key == "feed":
            v = cols["feed"] * 1e3
            draw_line(
                ax,
                t,
                v,
                n_columns,
                color=COLORS["main"],
                label=f"feed, max {fmt_g(float(v.max()))} mm/s",
            )
            vmax = positive_limit(meta, "vmax")
            draw_limits(ax, None if vmax is None else vmax * 1e3, "vmax {v} mm/s", symmetric=False)
            ax.set_ylim(bottom=0)
            ax.set_ylabel("feed [mm/s]")
        elif key == "accel":
            a = cols["accel"]
            draw_line(
                ax,
                t,
                a,
                n_columns,
                color=COLORS["main"],
                label=f"tangential, max |a| {fmt_g(float(np.abs(a).max()))} m/s²",
            )
            if "accel_normal" in cols:
                draw_line(
                    ax,
                    t,
                    cols["accel_normal"],
                    n_columns,
                    color=COLORS["second"],
                    lw=1.0,
                    label="normal (centripetal)",
                )
            amax = positive_limit(meta, "amax")
            draw_limits(ax, amax, "±amax {v} m/s²", symmetric=True)
            ax.set_ylabel("acceleration [m/s²]")
        else:
            j = cols["jerk"]
            draw_line(
                ax,
                t,
                j,
                n_columns,
                color=COLORS["main"],
                label=f"tangential jerk, max |j| {fmt_g(float(np.abs(j).max()))} m/s³",
            )
            jmax = positive_limit(meta, "jmax")
            draw_limits(ax, jmax, "±jmax {v} m/s³", symmetric=True)
            ax.set_ylabel("jerk [m/s³]")
        shade_approach(ax, t, approach_rows(meta, len(t)))
        add_legend(ax)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].set_xlim(t[0], t[-1])
    total = setpoint_counts(meta, len(t), 0)[0]
    fig.suptitle(f"{job}: feedrate, acceleration and jerk ({total} setpoints)")
    return fig


class _Joint:
    """One joint's column index, label, colour and plotting scale."""

    def __init__(self, index: int, name: str, unit: str, color: str) -> None:
        self.index = index
        self.name = name
        self.si_unit = unit
        # Units unknown (no joint_units in the metadata): SI values as they are.
        self.scale, self.unit = JOINT_SCALE.get(unit, (1.0, unit or "rad or m"))
        self.rate_unit = f"{self.unit}/s" if unit else "rad/s or m/s"
        self.color = color


def joint_series(cols: dict, meta: dict) -> list[_Joint]:
    indices = sorted(int(m.group(1)) for key in cols if (m := Q_COLUMN.match(key)))
    if not indices:
        return []
    names = meta_list(meta, "joint_names", len(indices))
    units = meta_list(meta, "joint_units", len(indices))
    joints = []
    for k, index in enumerate(indices):
        label = f"q{index}"
        if names is not None and isinstance(names[k], str) and names[k] and names[k] != label:
            label = f"{label} {names[k]}"
        unit = units[k] if units is not None and isinstance(units[k], str) else ""
        joints.append(_Joint(index, label, unit, JOINT_COLORS[k % len(JOINT_COLORS)]))
    return joints


def _joint_groups(joints: list[_Joint]) -> list[list[_Joint]]:
    """Joints grouped by plotted unit (revolute deg first, then prismatic mm)."""
    order = {"deg": 0, "mm": 1}
    units = sorted({j.unit for j in joints}, key=lambda u: (order.get(u, 2), u))
    return [[j for j in joints if j.unit == u] for u in units]


# Limits further from the motion than this many of its spans are not drawn
# (they would squash the curves), but their closest margin is in the legend.
JOINT_LIMIT_REACH = 1.5


def joints_figure(
    cols: dict, joints: list[_Joint], job: str, n_columns: int, meta: dict | None = None
):
    fig = new_figure()
    groups = _joint_groups(joints)
    axes = np.atleast_1d(fig.subplots(len(groups), 1, sharex=True))
    t = cols["t"]
    meta = meta or {}
    lower = meta_list(meta, "joint_lower", len(joints))
    upper = meta_list(meta, "joint_upper", len(joints))
    for ax, group in zip(axes, groups, strict=True):
        for j in group:
            q = cols[f"q{j.index}"] * j.scale
            draw_line(ax, t, q, n_columns, color=j.color, label=j.name)
            k = joints.index(j)
            lo = finite_or_none(lower[k]) if lower is not None else None
            hi = finite_or_none(upper[k]) if upper is not None else None
            # limits near the motion are drawn (dotted, in the joint's colour);
            # far ones would squash the curves, so only their margin is given
            span = max(float(np.ptp(q)), 1e-9)
            margins = []
            drawn = False
            for value, below in ((lo, True), (hi, False)):
                if value is None:
                    continue
                v = value * j.scale
                margins.append(q.min() - v if below else v - q.max())
                if abs(v - q.mean()) <= span * JOINT_LIMIT_REACH:
                    ax.axhline(v, color=j.color, ls=":", lw=1.0)
                    drawn = True
            if margins:
                # a dotted sample only when a limit line is on the plot
                ax.plot(
                    [],
                    [],
                    color=j.color,
                    ls=":" if drawn else "none",
                    label=f"{j.name} limits: {fmt_g(min(margins))} {j.unit} away at closest"
                    + ("" if drawn else " (off the plot)"),
                )
        kind = {"deg": "revolute", "mm": "prismatic"}.get(group[0].unit, "joint")
        ax.set_ylabel(f"{kind} position [{group[0].unit}]")
        shade_approach(ax, t, approach_rows(meta, len(t)))
        add_legend(ax)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].set_xlim(t[0], t[-1])
    fig.suptitle(f"{job}: joint positions")
    return fig


def joint_velocity_figure(cols: dict, meta: dict, joints: list[_Joint], job: str, n_columns: int):
    fig = new_figure()
    groups = _joint_groups(joints)
    axes = np.atleast_1d(fig.subplots(len(groups), 1, sharex=True))
    t = cols["t"]
    vmax = meta_list(meta, "joint_vmax", len(joints))
    limit_of = {}
    if vmax is not None:
        for j, value in zip(joints, vmax, strict=True):
            v = positive_limit({"v": value}, "v")
            if v is not None:
                limit_of[j.index] = v * j.scale
    for ax, group in zip(axes, groups, strict=True):
        unit = group[0].rate_unit
        for j in group:
            draw_line(ax, t, cols[f"dq{j.index}"] * j.scale, n_columns, color=j.color, label=j.name)
        # One pair of limit lines per distinct limit: a limit shared by several
        # joints in the limit colour, a joint's own limit in the joint's colour.
        by_value: dict[float, list[_Joint]] = {}
        for j in group:
            if j.index in limit_of:
                by_value.setdefault(round(limit_of[j.index], 9), []).append(j)
        # distinct limits also differ in dash pattern, so shared ones stay apart
        dashes = [(0, (5, 3)), (0, (1.5, 2)), (0, (8, 2, 1.5, 2)), (0, (10, 4))]
        for k, (value, owners) in enumerate(sorted(by_value.items())):
            who = ", ".join(f"q{j.index}" for j in owners)
            color = owners[0].color if len(owners) == 1 else COLORS["limit"]
            draw_limits(
                ax,
                value,
                f"±vmax {who}: {{v}} {unit}",
                symmetric=True,
                color=color,
                ls=dashes[k % len(dashes)],
            )
        kind = {"deg": "revolute", "mm": "prismatic"}.get(group[0].unit, "joint")
        ax.set_ylabel(f"{kind} velocity [{unit}]")
        shade_approach(ax, t, approach_rows(meta, len(t)))
        add_legend(ax)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].set_xlim(t[0], t[-1])
    fig.suptitle(f"{job}: joint velocities" + (" and their limits" if limit_of else ""))
    return fig
