"""Joint setpoints as a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, in YAML or JSON.

The message (formats-2 section 5)::

    header: {stamp: {sec: 0, nanosec: 0}, frame_id: ''}
    joint_names: [the robot's joint names]
    points:                    # one JointTrajectoryPoint per setpoint
    - positions: [q1, ..., qn]           # rad or m, 11 decimals (as the CSV)
      velocities: [dq1, ..., dqn]        # 9 significant digits (as the CSV)
      accelerations: [ddq1, ..., ddqn]
      effort: []
      time_from_start: {sec: S, nanosec: NS}   # k T in integer nanoseconds

YAML and JSON hold the same structure (``yaml.safe_load`` and ``json.load``
give equal objects). The numbers are formatted in bulk by
:mod:`nurbscli.io.numformat`, the points assembled by joining byte strings
(no per-point formatting in Python), so 1e5 points take a fraction of a
second. The setpoints may come chunk by chunk (an object with ``chunks()``,
e.g. :class:`nurbscli.job.path_stream.SetpointStream`): the file is then
produced one chunk at a time, with the bytes of the whole run's (a point's
text depends only on its row and its index k).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from itertools import chain, repeat

import numpy as np

from nurbscli.errors import InputError
from nurbscli.io.numformat import format_table
from nurbscli.plan.setpoints import Setpoints

POSITION = ("fixed", 11)
RATE = ("sig", 9)
WHOLE = ("fixed", 0)  # integers (below 2^53, exact)
NANOSECONDS = 1_000_000_000
# Points formatted at once: a point's text passes through ~1 KB of byte
# strings and lists on its way, so a planner chunk (2^17 rows) at once held
# 300 MB; 2^13 rows hold ~10 MB and are still formatted in bulk.
BLOCK_ROWS = 2**13


def time_from_start(n: int, period: float, start: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """sec and nanosec (N,) int64 of t_k = k T, k = start..start+n-1, from the
    integer k T in ns (exact when T is a whole number of nanoseconds, else
    rounded per point)."""
    k = np.arange(start, start + n, dtype=np.int64)
    t_ns = period * 1e9
    step = round(t_ns)
    if abs(t_ns - step) <= 1e-6:  # a whole number of nanoseconds (to round-off)
        ns = k * np.int64(step)
    else:
        ns = np.rint(k * t_ns).astype(np.int64)
    return ns // NANOSECONDS, ns % NANOSECONDS


def _rows(values: np.ndarray, style: tuple) -> list[bytes]:
    """Each row of values (N, m) as 'a,b,c' bytes (-0.0 printed as 0.0)."""
    data = np.asarray(values, dtype=float) + 0.0
    return format_table(data, [style] * data.shape[1]).split(b"\n")[:-1]


def _chunks(sp) -> Iterator[Setpoints]:
    """The setpoints' chunks (``sp.chunks()``), or ``sp`` as one."""
    return iter(sp.chunks()) if hasattr(sp, "chunks") else iter([sp])


def _check_joints(sp: Setpoints) -> None:
    """A JointTrajectory holds joints: setpoints without them are exit 2."""
    if sp.q is None:
        raise InputError(
            "a JointTrajectory without joints",
            expected="{robot} ROBOT.yaml: the ROS 2 formats hold the joints",
            fields="robot",
        )


def _fields(sp: Setpoints, period: float, start: int, rows: slice) -> list[list[bytes]]:
    """The formatted fields of the points of ``sp``'s ``rows`` (N of them),
    k = start..start+N-1: positions, velocities, accelerations, sec, nanosec
    (each a list of N byte strings)."""
    _check_joints(sp)
    q, dq, ddq = sp.q[rows], sp.dq[rows], sp.ddq[rows]
    sec, nsec = time_from_start(len(q), period, start)
    return [
        _rows(q, POSITION),
        _rows(dq, RATE),
        _rows(ddq, RATE),
        _rows(sec[:, None], WHOLE),
        _rows(nsec[:, None], WHOLE),
    ]


def _interleave(templates: list[bytes], fields: list[list[bytes]]) -> list[bytes]:
    """templates[0] f0 templates[1] f1 ... templates[-1], for every point."""
    n = len(fields[0])
    columns = [repeat(templates[0], n)]
    for tail, field in zip(templates[1:], fields, strict=True):
        columns += [iter(field), repeat(tail, n)]
    return list(chain.from_iterable(zip(*columns, strict=False)))


_YAML_POINT = [
    b"- positions: [",
    b"]\n  velocities: [",
    b"]\n  accelerations: [",
    b"]\n  effort: []\n  time_from_start:\n    sec: ",
    b"\n    nanosec: ",
    b"\n",
]
_JSON_POINT = [
    b'    {"positions": [',
    b'], "velocities": [',
    b'], "accelerations": [',
    b'], "effort": [], "time_from_start": {"sec": ',
    b', "nanosec": ',
    b"}},\n",
]


def _points(
    chunks: Iterator[Setpoints], period: float, template: list[bytes]
) -> Iterator[list[bytes]]:
    """The points as byte strings (``template`` interleaved with their
    fields), :data:`BLOCK_ROWS` at a time, k counted over the whole run."""
    start = 0
    for chunk in chunks:
        for lo in range(0, chunk.count, BLOCK_ROWS):
            rows = slice(lo, min(lo + BLOCK_ROWS, chunk.count))
            yield _interleave(template, _fields(chunk, period, start + lo, rows))
        start += chunk.count


def _head(sp, json_head: bool) -> tuple[bytes, Iterator[Setpoints]]:
    """The document's head (names from the first chunk) and all the chunks."""
    chunks = _chunks(sp)
    first = next(chunks)
    _check_joints(first)
    names = ", ".join(json.dumps(n) for n in first.joint_names)
    if json_head:
        head = (
            '{"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},\n'
            f' "joint_names": [{names}],\n "points": [\n'
        )
    else:
        head = (
            "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n"
            f"joint_names: [{names}]\npoints:\n"
        )
    return head.encode("utf-8"), chain([first], chunks)


def trajectory_yaml(sp, period: float) -> Iterator[bytes]:
    """The JointTrajectory as YAML, in consecutive pieces of UTF-8 (one per block of rows).

    Parameters
    ----------
    sp : Setpoints with joints, or their rows chunk by chunk (``chunks()``)
    period : float [s], the servo period T (time_from_start = k T)
    """
    head, chunks = _head(sp, json_head=False)
    yield head
    for points in _points(chunks, period, _YAML_POINT):
        yield b"".join(points)


def trajectory_json(sp, period: float) -> Iterator[bytes]:
    """The JointTrajectory as JSON (one point per line), in consecutive pieces
    of UTF-8 (one per block of rows); parameters as :func:`trajectory_yaml`'s."""
    head, chunks = _head(sp, json_head=True)
    yield head
    pending = None  # the previous chunk's points: the last one's comma waits
    for points in _points(chunks, period, _JSON_POINT):
        if pending is not None:
            yield b"".join(pending)
        pending = points
    pending[-1] = b"}}\n"  # no comma after the last point
    yield b"".join(pending)
    yield b"]}\n"
