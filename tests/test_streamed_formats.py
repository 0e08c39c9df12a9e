"""Issue 18: the npz and the ROS 2 files are written chunk by chunk, in bounded memory.

The same rows give the same bytes however they are chunked (a row at a
time, uneven chunks, one chunk), the ROS 2 text is the text of the
implementation that formatted the whole run at once (kept here as a tiny
reference), the npz's members are the ``.npy`` files ``np.savez`` writes
(the zip framing is the streaming form: sizes and CRC after each member),
and writing a long run does not hold it.
"""

from __future__ import annotations

import io
import json
import tracemalloc
import zipfile

import numpy as np
import pytest
from stream_helpers import Stream

from nurbscli.io import npz_pieces, parse_npz, setpoint_file_pieces
from nurbscli.modes import SetpointFormat
from nurbscli.plan import Setpoints

PERIOD = 0.6  # [s] a long period: three points carry into time_from_start.sec

# What the whole-run writers (before the streaming ones) wrote for _reference().
REFERENCE_YAML = (
    "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n"
    'joint_names: ["a", "b"]\npoints:\n'
    "- positions: [1.43348924476,-1.12851677588]\n"
    "  velocities: [1.64217885e-01,5.98184288e-01]\n"
    "  accelerations: [-9.72389951e+02,1.34514513e+03]\n"
    "  effort: []\n  time_from_start:\n    sec: 0\n    nanosec: 0\n"
    "- positions: [2.03615097767,2.10288784556]\n"
    "  velocities: [4.51793173e-01,8.17955279e-01]\n"
    "  accelerations: [1.06014077e+03,-2.78034129e+01]\n"
    "  effort: []\n  time_from_start:\n    sec: 0\n    nanosec: 600000000\n"
    "- positions: [-0.16674643708,0.86846262293]\n"
    "  velocities: [2.50822475e-01,1.51873341e+00]\n"
    "  accelerations: [-6.96578011e+02,-1.37658365e+03]\n"
    "  effort: []\n  time_from_start:\n    sec: 1\n    nanosec: 200000000\n"
)
REFERENCE_JSON = (
    '{"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},\n'
    ' "joint_names": ["a", "b"],\n "points": [\n'
    '    {"positions": [1.43348924476,-1.12851677588], "velocities": '
    '[1.64217885e-01,5.98184288e-01], "accelerations": [-9.72389951e+02,1.34514513e+03], '
    '"effort": [], "time_from_start": {"sec": 0, "nanosec": 0}},\n'
    '    {"positions": [2.03615097767,2.10288784556], "velocities": '
    '[4.51793173e-01,8.17955279e-01], "accelerations": [1.06014077e+03,-2.78034129e+01], '
    '"effort": [], "time_from_start": {"sec": 0, "nanosec": 600000000}},\n'
    '    {"positions": [-0.16674643708,0.86846262293], "velocities": '
    '[2.50822475e-01,1.51873341e+00], "accelerations": [-6.96578011e+02,-1.37658365e+03], '
    '"effort": [], "time_from_start": {"sec": 1, "nanosec": 200000000}}\n'
    "]}\n"
)
META = {"name": "stream", "period": PERIOD, "stops": [[0.6, 0.5]]}


def _setpoints(rng, n: int, joints: int = 2, scale: float = 1e3) -> Setpoints:
    one = {k: rng.standard_normal(n) for k in ("u", "s", "feed", "accel", "jerk")}
    return Setpoints(
        t=np.arange(n) * PERIOD,
        **one,
        xyz=rng.standard_normal((n, 3)),
        accel_normal=np.ones(n),
        chord_error=np.zeros(n),
        q=rng.standard_normal((n, joints)),
        dq=rng.standard_normal((n, joints)),
        ddq=rng.standard_normal((n, joints)) * scale,
        joint_names=tuple("ab"[:joints]) if joints <= 2 else tuple(f"j{i}" for i in range(joints)),
        joint_units=("rad",) * joints,
    )


def _reference() -> Setpoints:
    return _setpoints(np.random.default_rng(180), 3)


def _bytes(fmt, sp, meta=META) -> bytes:
    return b"".join(setpoint_file_pieces(fmt, sp, meta))


@pytest.mark.parametrize("cuts", [(), (1,), (1, 2), (2,)])
def test_the_ros2_files_are_the_whole_run_writers_text(cuts):
    stream = Stream(_reference(), cuts)
    assert _bytes(SetpointFormat.ROS2_YAML, stream).decode() == REFERENCE_YAML
    assert _bytes(SetpointFormat.ROS2_JSON, stream).decode() == REFERENCE_JSON
    assert len(json.loads(REFERENCE_JSON)["points"]) == 3


@pytest.mark.parametrize("fmt", list(SetpointFormat))
def test_any_chunking_writes_the_bytes_of_one_chunk(fmt):
    rng = np.random.default_rng(1801)
    sp = _setpoints(rng, 500, joints=6)
    whole = _bytes(fmt, sp)
    for cuts in ([1], [499], sorted(rng.choice(np.arange(1, 500), 40, replace=False))):
        assert _bytes(fmt, Stream(sp, [int(c) for c in cuts])) == whole


def test_npz_members_are_the_npy_files_of_the_whole_columns():
    sp = _setpoints(np.random.default_rng(1802), 300, joints=3)
    data = _bytes(SetpointFormat.NPZ, Stream(sp, [7, 100, 299]))
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        assert zf.testzip() is None
        names = [n.removesuffix(".npy") for n in zf.namelist()]
        assert names == [*sp.columns(), "metadata"]
        for name, col in sp.columns().items():
            npy = io.BytesIO()
            np.lib.format.write_array(npy, np.ascontiguousarray(col, dtype=np.float64))
            assert zf.read(f"{name}.npy") == npy.getvalue(), name
    columns, meta = parse_npz(data, "sp.npz")
    joints = {"joint_names": ["j0", "j1", "j2"], "joint_units": ["rad"] * 3}
    assert meta == {"format": "nurbs-setpoints/2", **META, **joints}
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        assert z["q3"].dtype == np.float64 and np.array_equal(z["q3"], sp.q[:, 2])
        assert json.loads(z["metadata"][()]) == meta


def test_npz_columns_spooled_to_disk_give_the_same_bytes(monkeypatch):
    sp = _setpoints(np.random.default_rng(1803), 2000, joints=6)
    stream = Stream(sp, list(range(100, 2000, 100)))
    whole = b"".join(npz_pieces(sp, META))
    monkeypatch.setattr("nurbscli.io.setpoint_npz.SPOOL_BYTES", 4096)  # every column on disk
    monkeypatch.setattr("nurbscli.io.setpoint_npz.BLOCK_BYTES", 1000)  # blocks across chunks
    assert b"".join(npz_pieces(stream, META)) == whole


def test_a_stream_whose_count_is_wrong_is_an_error():
    stream = Stream(_setpoints(np.random.default_rng(1804), 20), [5])
    stream.count = 21
    with pytest.raises(ValueError, match="20 rows"):
        b"".join(npz_pieces(stream, META))


class LongLine:
    """A straight line at 0.5 m/s with 6 joint columns, ``count`` rows at 2 ms made
    chunk by chunk on demand (the rows are never all in memory)."""

    def __init__(self, count: int, chunk: int) -> None:
        self.count, self.chunk = count, chunk

    def chunks(self):
        for lo in range(0, self.count, self.chunk):
            k = np.arange(lo, min(lo + self.chunk, self.count), dtype=float)
            t, zero = k * 0.002, np.zeros(len(k))
            s = 0.5 * t
            q = np.sin(np.outer(s, np.arange(1.0, 7.0)))
            yield Setpoints(
                t=t, u=s / (0.001 * self.count), s=s, xyz=np.column_stack([s, zero, zero]),
                feed=zero + 0.5, accel=zero, accel_normal=zero, jerk=zero, chord_error=zero,
                q=q, dq=np.cos(q), ddq=-q, joint_names=tuple(f"j{i}" for i in range(6)),
                joint_units=("rad",) * 6,
            )  # fmt: skip


def _write_peak(fmt: SetpointFormat, count: int) -> tuple[int, int]:
    """tracemalloc's peak [bytes] while ``count`` rows are written in ``fmt``, and the bytes."""
    tracemalloc.start()
    try:
        size = sum(len(piece) for piece in setpoint_file_pieces(fmt, LongLine(count, 2**13), META))
        return tracemalloc.get_traced_memory()[1], size
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize(
    "fmt", [SetpointFormat.NPZ, SetpointFormat.ROS2_YAML, SetpointFormat.ROS2_JSON]
)
def test_writing_twice_the_rows_does_not_take_twice_the_memory(monkeypatch, fmt):
    """1e5 rows and 2e5 (29 columns: 23 and 46 MB as float64, 40 and 80 MB as
    ROS 2 text): the peak is a few chunks' (2^13 rows: ~7 MB for the npz, ~25
    for the text formatted in bulk) whatever the length, the npz's spooled
    columns on disk past a 1 MB budget. The run held whole would add at least
    its float64 columns (232 bytes a row) to the peak; measured: under 1."""
    monkeypatch.setattr("nurbscli.io.setpoint_npz.SPOOL_BYTES", 2**20)
    small, small_size = _write_peak(fmt, 100_000)
    large, large_size = _write_peak(fmt, 200_000)
    assert large_size > 1.99 * small_size > 2e7  # the files do double (and are large)
    assert large < 1.2 * small, (small, large)
    assert large - small < 0.01 * (large_size - small_size), (small, large)
