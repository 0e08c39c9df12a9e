"""The output folder of `nurbs run`: curve, setpoints, summary and plots, replaced as a whole."""

from __future__ import annotations

import json
from contextlib import contextmanager
from pathlib import Path

from nurbscli.errors import InputError, NurbsError
from nurbscli.io.atomic import write_bytes
from nurbscli.io.folder_swap import folder_replacement, recover_folder

RUN_FOLDER_ENTRIES = {"curve.yaml", "setpoints.csv", "summary.json", "plots"}
# the setpoint file in the other formats (formats-2 section 5)
RUN_FOLDER_ENTRIES |= {"setpoints.npz", "setpoints.yaml", "setpoints.json"}


def check_run_folder(target) -> None:
    """The output folder of a run must be new, or one a previous run wrote.

    A run replaces its folder as a whole; anything else at that path (a
    file, a device, a folder with other files) is refused rather than lost.
    First it repairs what an interrupted earlier run left beside the folder
    (:func:`~nurbscli.io.folder_swap.recover_folder`).
    """
    target = Path(target)
    recover_folder(target)
    if not target.exists() and not target.is_symlink():
        return
    if target.is_symlink() or not target.is_dir():
        raise InputError(
            "exists and is not a folder",
            expected="a new folder, or one written by nurbs run",
            file=str(target),
        )
    try:
        names = [p.name for p in target.iterdir()]
    except OSError as exc:
        raise InputError(
            f"cannot read: {exc.strerror}", expected="a readable folder", file=str(target)
        ) from None
    extra = sorted(name for name in names if name not in RUN_FOLDER_ENTRIES)
    if extra:
        raise InputError(
            f"exists and holds other files ({', '.join(extra[:3])}{', ...' if len(extra) > 3 else ''})",
            expected="a new folder, or one written by nurbs run (curve.yaml, setpoints.csv, summary.json, plots/)",
            file=str(target),
        )


def write_run_folder(result, out_dir, *, plots: bool = True, fmt: str = "png", dpi: int = 100):
    """Write a :class:`~nurbscli.job.RunResult` into ``out_dir``.

    Everything is built in a temporary folder beside it and swapped into
    place at the end (:mod:`nurbscli.io.folder_swap`), so a failure or a
    signal at any stage leaves no output folder (and an earlier one
    untouched), and DIR is the old or the new folder throughout the swap.
    """
    from nurbscli.io.curve_file import write_curve
    from nurbscli.io.setpoint_output import run_setpoints_name, write_setpoint_file

    target = Path(out_dir)
    check_run_folder(target)
    with folder_replacement(target) as tmp, _named_as(tmp, target):
        interp = result.interpolation
        write_curve(result.fit, str(tmp / "curve.yaml"))
        kind = result.job.setpoint_format
        write_setpoint_file(str(tmp / run_setpoints_name(kind)), kind, interp.rows, interp.meta)
        text = json.dumps(result.summary.to_dict(), indent=2) + "\n"
        write_bytes(tmp / "summary.json", text.encode("utf-8"))
        if plots:
            from nurbscli.plotting import render_plots

            render_plots(  # the rows chunk by chunk: a long run is not joined
                interp.rows,
                interp.meta,
                tmp / "plots",
                fmt=fmt,
                dpi=dpi,
                comparison=result.constant_feed,
                job=result.job.name,
            )
        check_run_folder(target)


@contextmanager
def _named_as(tmp: Path, target: Path):
    """Errors about a file in the temporary folder name it as it will be named in ``target``."""
    try:
        yield
    except NurbsError as exc:
        if exc.file is not None and str(exc.file).startswith(str(tmp)):
            exc.file = str(target) + str(exc.file)[len(str(tmp)) :]
        raise
