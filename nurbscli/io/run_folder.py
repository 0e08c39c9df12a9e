"""The output folder of `nurbs run`: curve, setpoints, summary and plots, replaced as a whole."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from nurbscli.errors import InputError
from nurbscli.io.atomic import replace_folder, temp_folder_beside

RUN_FOLDER_ENTRIES = {"curve.yaml", "setpoints.csv", "summary.json", "plots"}
# the setpoint file in the other formats (formats-2 section 5)
RUN_FOLDER_ENTRIES |= {"setpoints.npz", "setpoints.yaml", "setpoints.json"}


def check_run_folder(target) -> None:
    """The output folder of a run must be new, or one a previous run wrote.

    A run replaces its folder as a whole; anything else at that path (a
    file, a device, a folder with other files) is refused rather than lost.
    """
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


def write_run_folder(result, out_dir, *, plots: bool = True, fmt: str = "png", dpi: int = 100):
    """Write a :class:`~nurbscli.job.RunResult` into ``out_dir``.

    Everything is built in a temporary folder beside it and renamed into
    place at the end, so a failure at any stage leaves no output folder (and
    an earlier one untouched).
    """
    from nurbscli.io.curve_file import write_curve
    from nurbscli.io.setpoint_output import run_setpoints_name, write_setpoint_file

    target = Path(out_dir)
    check_run_folder(target)
    tmp = temp_folder_beside(target)
    try:
        interp = result.interpolation
        write_curve(result.fit, str(tmp / "curve.yaml"))
        kind = result.job.setpoint_format
        write_setpoint_file(
            str(tmp / run_setpoints_name(kind)), kind, interp.setpoints, interp.meta
        )
        text = json.dumps(result.summary.to_dict(), indent=2) + "\n"
        (tmp / "summary.json").write_text(text)
        if plots:
            from nurbscli.plotting import render_plots

            render_plots(
                interp.setpoints,
                interp.meta,
                tmp / "plots",
                fmt=fmt,
                dpi=dpi,
                comparison=result.constant_feed,
                job=result.job.name,
            )
        check_run_folder(target)
        replace_folder(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
