"""The orientation figure: roll, pitch, yaw in degrees and the angular speed with its limit."""

from __future__ import annotations

import numpy as np

from nurbscli.plotting.metadata import approach_rows, positive_limit
from nurbscli.plotting.reduce import RPY_KEYS
from nurbscli.plotting.style import COLORS, add_legend, draw_limits, draw_line, fmt_g, new_figure

_RPY_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c")


def rpy_radians(quat: np.ndarray) -> np.ndarray:
    """(N, 3) [rad] roll, pitch, yaw of R = Rz(yaw) Ry(pitch) Rx(roll) from
    [w, x, y, z] rows (N, 4), each in (-pi, pi]."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_euler("xyz")


def rpy_degrees(quat: np.ndarray) -> np.ndarray:
    """(N, 3) [deg] roll, pitch, yaw of [w, x, y, z] rows (N, 4), each unwrapped
    along the run (no 360 deg jumps)."""
    return np.degrees(np.unwrap(rpy_radians(quat), axis=0))


def orientation_figure(cols: dict, meta: dict, job: str, n_columns: int):
    """Roll, pitch and yaw [deg] against time; omega [deg/s] with wmax."""
    fig = new_figure()
    top, bottom = fig.subplots(2, 1, sharex=True)
    t = cols["t"]
    if all(k in cols for k in RPY_KEYS):  # a long run's plot rows: unwrapped over the run
        rpy = np.column_stack([cols[k] for k in RPY_KEYS])
    else:
        rpy = rpy_degrees(np.column_stack([cols[f"quat_{c}"] for c in "wxyz"]))
    for k, (name, color) in enumerate(zip(("roll", "pitch", "yaw"), _RPY_COLORS, strict=True)):
        draw_line(top, t, rpy[:, k], n_columns, color=color, label=name)
    top.set_ylabel("angle [deg]")
    omega = np.degrees(cols["omega"])
    draw_line(
        bottom,
        t,
        omega,
        n_columns,
        color=COLORS["main"],
        label=f"ω, max {fmt_g(float(omega.max()))} deg/s",
    )
    wmax = positive_limit(meta, "wmax")
    draw_limits(
        bottom, None if wmax is None else np.degrees(wmax), "wmax {v} deg/s", symmetric=False
    )
    bottom.set_ylim(bottom=0)
    bottom.set_ylabel("angular speed [deg/s]")
    for ax in (top, bottom):
        from nurbscli.plotting.style import shade_approach

        shade_approach(ax, t, approach_rows(meta, len(t)))
        add_legend(ax)
    bottom.set_xlabel("time t [s]")
    bottom.set_xlim(t[0], t[-1])
    mode = meta.get("orientation") or "orientation"
    fig.suptitle(f"{job}: tool orientation ({mode}), roll-pitch-yaw (URDF) and ω")
    return fig
