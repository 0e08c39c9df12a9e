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
second.
"""

from __future__ import annotations

import json
from itertools import chain, repeat

import numpy as np

from nurbscli.errors import InputError
from nurbscli.io.numformat import format_table
from nurbscli.plan.setpoints import Setpoints

POSITION = ("fixed", 11)
RATE = ("sig", 9)
WHOLE = ("fixed", 0)  # integers (below 2^53, exact)
NANOSECONDS = 1_000_000_000


def time_from_start(n: int, period: float) -> tuple[np.ndarray, np.ndarray]:
    """sec and nanosec (N,) int64 of t_k = k T, k = 0..n-1, from the integer k T in ns
    (exact when T is a whole number of nanoseconds, else rounded per point)."""
    k = np.arange(n, dtype=np.int64)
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


def _fields(sp: Setpoints, period: float) -> list[list[bytes]]:
    """The formatted fields of every point: positions, velocities,
    accelerations, sec, nanosec (each a list of N byte strings)."""
    if sp.q is None:
        raise InputError(
            "a JointTrajectory without joints",
            expected="{robot} ROBOT.yaml: the ROS 2 formats hold the joints",
            fields="robot",
        )
    sec, nsec = time_from_start(sp.count, period)
    return [
        _rows(sp.q, POSITION),
        _rows(sp.dq, RATE),
        _rows(sp.ddq, RATE),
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


def trajectory_yaml(sp: Setpoints, period: float) -> list[bytes]:
    """The JointTrajectory as YAML, in consecutive pieces of UTF-8."""
    names = ", ".join(json.dumps(n) for n in sp.joint_names)
    head = (
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n"
        f"joint_names: [{names}]\npoints:\n"
    )
    return [head.encode("utf-8"), b"".join(_interleave(_YAML_POINT, _fields(sp, period)))]


def trajectory_json(sp: Setpoints, period: float) -> list[bytes]:
    """The JointTrajectory as JSON (one point per line), in consecutive pieces of UTF-8."""
    names = ", ".join(json.dumps(n) for n in sp.joint_names)
    head = (
        '{"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},\n'
        f' "joint_names": [{names}],\n "points": [\n'
    )
    points = _interleave(_JSON_POINT, _fields(sp, period))
    points[-1] = b"}}\n"  # no comma after the last point
    return [head.encode("utf-8"), b"".join(points), b"]}\n"]
