"""The setpoint file in any of its formats: chosen, written atomically, read back.

Formats (:class:`~nurbscli.modes.SetpointFormat`, formats-2 section 5): the
CSV (:mod:`~nurbscli.io.setpoint_csv`, the default), the npz
(:mod:`~nurbscli.io.setpoint_npz`) and a ROS 2 JointTrajectory in YAML or
JSON (:mod:`~nurbscli.io.ros_trajectory`, with joints only). Every write goes
through :func:`nurbscli.io.atomic.write_output` (``-``: stdout).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from nurbscli.errors import InputError
from nurbscli.io.atomic import is_stdio, read_text, write_output
from nurbscli.io.ros_trajectory import trajectory_json, trajectory_yaml
from nurbscli.io.setpoint_csv import parse_setpoints, setpoint_pieces
from nurbscli.io.setpoint_npz import NPZ_MAGIC, npz_pieces, parse_npz
from nurbscli.modes import SetpointFormat
from nurbscli.plan.setpoints import SetpointMeta


def format_of_output(path: str | None) -> SetpointFormat | None:
    """The format an output path's extension names: CSV for stdout (``-``), no
    extension and ``/dev/null``; None for any other extension (the caller
    writes CSV and says so)."""
    if is_stdio(path) or os.path.normpath(str(path)) == os.devnull:
        return SetpointFormat.CSV
    suffix = Path(str(path)).suffix
    if not suffix:
        return SetpointFormat.CSV
    return SetpointFormat.of_suffix(suffix)


def check_format_robot(fmt: SetpointFormat, has_robot: bool) -> None:
    """The ROS 2 formats hold joints: without a robot they are exit 2."""
    if fmt.needs_robot and not has_robot:
        raise InputError(
            f"{{setpoint_format}} {fmt.value} needs {{robot}}",
            expected="{robot} ROBOT.yaml: a JointTrajectory holds the joints",
            fields=("setpoint_format", "robot"),
        )


def setpoint_file_pieces(fmt: SetpointFormat, sp, meta: SetpointMeta | dict):
    """The setpoint file's bytes in ``fmt``, as consecutive pieces.

    ``sp``: the Setpoints, or their rows chunk by chunk (``chunks()`` and
    ``count``); every format is produced chunk by chunk as it is written (a
    generator: nothing is computed before the first piece is asked for), in
    memory bounded by the chunk size, with the bytes of the whole run's.
    """
    fmt = SetpointFormat.parse(fmt, "setpoint_format")
    if fmt is SetpointFormat.CSV:
        return setpoint_pieces(sp, meta)
    if fmt is SetpointFormat.NPZ:
        return npz_pieces(sp, meta)
    period = meta.period if isinstance(meta, SetpointMeta) else float(meta["period"])
    if fmt is SetpointFormat.ROS2_YAML:
        return trajectory_yaml(sp, period)
    return trajectory_json(sp, period)


def write_setpoint_file(
    path: str | None, fmt: SetpointFormat, sp, meta: SetpointMeta | dict
) -> None:
    """Write the setpoints in ``fmt`` to ``path`` atomically (``-``/None: stdout)."""
    write_output(path, setpoint_file_pieces(fmt, sp, meta))


def run_setpoints_name(fmt: SetpointFormat) -> str:
    """The setpoint file's name in a run folder: ``setpoints.<csv|npz|yaml|json>``."""
    return "setpoints" + SetpointFormat.parse(fmt, "setpoint_format").suffix


def load_setpoints(path: str) -> tuple[dict, dict]:
    """Read a setpoint CSV or npz (told by its content; ``-`` is stdin):
    ({column: (N,) array}, metadata)."""
    if str(path) == "-":
        buffer = getattr(sys.stdin, "buffer", None)
        if buffer is None:  # a text stream (tests): a CSV
            return parse_setpoints(sys.stdin.read(), "<stdin>")
        data, name = buffer.read(), "<stdin>"
    else:
        p, name = Path(path), str(path)
        if not p.is_file():  # the text reader says what is wrong with it
            return parse_setpoints(*read_text(path))
        try:
            with open(p, "rb") as f:  # (closed here: np.load leaks a path's on a bad zip)
                if f.read(len(NPZ_MAGIC)) == NPZ_MAGIC:  # member by member, not as bytes first
                    f.seek(0)
                    return parse_npz(f, name)
            data = p.read_bytes()
        except OSError as exc:
            raise InputError(
                f"cannot read: {exc.strerror}", expected="a readable file", file=name
            ) from None
    if data.startswith(NPZ_MAGIC):
        return parse_npz(data, name)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"not UTF-8 text (byte {exc.start})", expected="a setpoint CSV or npz", file=name
        ) from None
    return parse_setpoints(text, name)
