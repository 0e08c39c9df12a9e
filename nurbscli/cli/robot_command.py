"""``nurbs robot ...``: inspect robot files.

Registered by :func:`nurbscli.cli.app.build_app` as the group ``robot``.
numpy and the kinematics are imported inside the command, so ``nurbs --help``
does not import them.
"""

from __future__ import annotations

from typing import Annotated

import typer

from nurbscli.cli.app import new_app

robot_app = new_app("robot", "Check a robot file: nurbs robot show ROBOT.")


@robot_app.callback()
def _robot_group() -> None:
    """Inspect robot files (nurbs-robot/1 YAML: D-H table, limits, tool, home)."""


# Random configurations sampled for the reach estimate (seeded: the printout
# of a file is always the same).
_REACH_SAMPLES = 20000


def _fmt(value: float | None, scale: float, digits: int = 4) -> str:
    if value is None:
        return "-"
    return f"{value * scale:.{digits}g}"


def describe_robot(robot) -> str:
    """The text that ``nurbs robot show`` prints for a Robot."""
    import math

    import numpy as np

    from nurbscli.robot.kinematics import fk, tool_positions
    from nurbscli.robot.model import rpy_from_rotation

    deg = 180.0 / math.pi
    width = max(4, *(len(n) for n in robot.joint_names))
    lines = [
        f"robot {robot.name}: {robot.n} joints, {robot.convention} D-H"
        + (
            " (A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha))"
            if robot.convention == "standard"
            else " (A_i = Rx(alpha) Tx(a) Rz(theta) Tz(d), Craig)"
        ),
        "",
        f"  j  {'name':<{width}} type       a [mm]    alpha [deg]  d [mm]     theta [deg]  offset      limits               vmax          amax            jmax",
    ]
    for i, (j, jname) in enumerate(zip(robot.joints, robot.joint_names, strict=True), 1):
        if j.revolute:
            d = f"{j.d * 1e3:<10.6g}"
            th = f"{'q':<12}"
            off = f"{j.offset * deg:.6g} deg"
            lim = f"[{j.limits[0] * deg:.6g}, {j.limits[1] * deg:.6g}] deg"
            vm = "-" if j.vmax is None else f"{j.vmax * deg:.4g} deg/s"
            am = "-" if j.amax is None else f"{j.amax * deg:.4g} deg/s^2"
            jm = "-" if j.jmax is None else f"{j.jmax * deg:.4g} deg/s^3"
        else:
            d = f"{'q':<10}"
            th = f"{j.theta * deg:<12.6g}"
            off = f"{j.offset * 1e3:.6g} mm"
            lim = f"[{j.limits[0] * 1e3:.6g}, {j.limits[1] * 1e3:.6g}] mm"
            vm = "-" if j.vmax is None else f"{j.vmax * 1e3:.4g} mm/s"
            am = "-" if j.amax is None else f"{j.amax * 1e3:.4g} mm/s^2"
            jm = "-" if j.jmax is None else f"{j.jmax * 1e3:.4g} mm/s^3"
        lines.append(
            f"  {i:<2} {jname:<{width}} {j.type:<10} {j.a * 1e3:<9.6g} {j.alpha * deg:<12.6g} {d} {th} {off:<11} {lim:<20} {vm:<13} {am:<15} {jm}"
        )

    def pose(t) -> str:
        # round, then + 0.0 so that -0.000 prints as 0.000
        rpy = np.round(rpy_from_rotation(t[:3, :3]) * deg, 3) + 0.0
        xyz = np.round(t[:3, 3] * 1e3, 3) + 0.0
        return f"xyz [{xyz[0]:.3f}, {xyz[1]:.3f}, {xyz[2]:.3f}] mm, rpy [{rpy[0]:.3f}, {rpy[1]:.3f}, {rpy[2]:.3f}] deg"

    home = ", ".join(
        f"{h * deg:.6g} deg" if j.revolute else f"{h * 1e3:.6g} mm"
        for h, j in zip(robot.home, robot.joints, strict=True)
    )
    t_home = fk(robot, robot.home)
    rng = np.random.default_rng(20240611)
    q = rng.uniform(robot.lower, robot.upper, size=(_REACH_SAMPLES, robot.n))
    p = tool_positions(robot, q) - robot.base[:3, 3]
    reach = float(np.max(np.linalg.norm(p, axis=1)))
    lines += [
        "",
        f"base:  {pose(robot.base)}",
        f"tool:  {pose(robot.tool)}",
        f"home:  [{home}]",
        f"task:  [{', '.join(robot.task)}]",
        f"pose at home (tool): {pose(t_home)}",
        f"reach: ~{reach * 1e3:.1f} mm (max distance of the tool point from the base origin over "
        f"{_REACH_SAMPLES} random configurations within the limits; bound {robot.reach_bound * 1e3:.1f} mm)",
    ]
    return "\n".join(lines) + "\n"


@robot_app.command("show")
def show_command(
    robot: Annotated[str, typer.Argument(metavar="ROBOT", help="Robot file (nurbs-robot/1 YAML).")],
) -> None:
    """Print a robot's D-H table, limits, speed limits, tool, pose at home and reach.

    Example: nurbs robot show configs/robots/ur5.yaml
    """
    from nurbscli.io.robot_file import load_robot

    model = load_robot(robot)
    typer.echo(describe_robot(model), nl=False)
