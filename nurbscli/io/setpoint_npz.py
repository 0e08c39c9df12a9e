"""Setpoints as a numpy ``.npz``: one float64 array per CSV column, unrounded.

The archive holds an (N,) float64 array for each column of the setpoint CSV,
under the column's name and in its order (``t``, ``u``, ``s``, ``x``, ...,
``q1``.. ``ddqn``), with the values as computed (not rounded to the CSV's
digits), and ``metadata``: a 0-d str array holding the CSV's ``#`` lines as
one JSON object (``format`` first). Nothing in it needs pickle::

    with np.load("sp.npz", allow_pickle=False) as z:
        meta = json.loads(z["metadata"][()])
        t, q1 = z["t"], z["q1"]
"""

from __future__ import annotations

import io
import json
import tempfile
import zipfile
from collections.abc import Iterator
from itertools import chain

import numpy as np

from nurbscli.errors import InputError
from nurbscli.io.setpoint_csv import (
    check_setpoint_format,
    check_setpoint_values,
    metadata_document,
)
from nurbscli.plan.setpoints import SetpointMeta

METADATA_KEY = "metadata"
NPZ_MAGIC = b"PK\x03\x04"  # a zip archive's first bytes
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # the zip format's earliest date: reproducible bytes
# The columns after the first wait in spooled temporary files while the first
# is written: in memory up to this many bytes in all (a 64 MB budget shared by
# the columns, ~1e5 rows of a UR5 run), on disk beyond, so a run of any length
# writes in bounded memory.
SPOOL_BYTES = 64 * 2**20
# A spooled column is copied into the archive in blocks of this size (1 MB:
# large enough that the per-write overhead vanishes, small against the budget).
BLOCK_BYTES = 2**20
_DTYPE = np.dtype("<f8")  # every column: little-endian float64, as np.savez writes it


def npz_bytes(sp, meta: SetpointMeta | dict) -> bytes:
    """The whole ``.npz`` archive of :func:`npz_pieces` as one byte string."""
    return b"".join(npz_pieces(sp, meta))


def npz_pieces(sp, meta: SetpointMeta | dict) -> Iterator[bytes]:
    """The ``.npz`` archive of the setpoints and their metadata (uncompressed),
    as consecutive pieces of bytes, in memory bounded by the chunk size.

    A zip of ``<name>.npy`` members in the ``.npy`` format, as ``np.savez``
    writes it, but with a fixed member date and each member's sizes and CRC
    in a data descriptor after its data (the zip format's streaming form:
    the archive is produced front to back, never seeked). Each member's
    ``.npy`` header holds the total row count, known up front; the first
    column is written as the chunks are read, the others are spooled (in
    memory up to :data:`SPOOL_BYTES`, else on disk) and copied after it.

    Parameters
    ----------
    sp : Setpoints, or their rows chunk by chunk (an object with ``chunks()``
        and ``count``, e.g. :class:`nurbscli.job.path_stream.SetpointStream`);
        the same rows give the same bytes however they are chunked
    meta : SetpointMeta or the metadata mapping
    """
    chunks = iter(sp.chunks()) if hasattr(sp, "chunks") else iter([sp])
    first = next(chunks)
    names = list(first.columns())
    count = sp.count
    doc = json.dumps(metadata_document(first, meta), separators=(",", ":"))
    sink = _Sink()
    spools = [tempfile.SpooledTemporaryFile(SPOOL_BYTES // len(names)) for _ in names[1:]]
    try:
        with zipfile.ZipFile(sink, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
            with _member(zf, names[0], count) as member:
                rows = 0
                for chunk in chain([first], chunks):
                    columns = [_column_bytes(c) for c in chunk.columns().values()]
                    member.write(columns[0])
                    for spool, data in zip(spools, columns[1:], strict=True):
                        spool.write(data)
                    rows += chunk.count
                    yield from sink.take()
            if rows != count:
                raise ValueError(f"npz: the chunks hold {rows} rows, the stream {count}")
            for name, spool in zip(names[1:], spools, strict=True):
                yield from _copy_member(zf, name, count, spool, sink)
            info = zipfile.ZipInfo(f"{METADATA_KEY}.npy", date_time=_ZIP_DATE)
            with zf.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.array(doc), allow_pickle=False)
        yield from sink.take()
    finally:
        for spool in spools:
            spool.close()


class _Sink:
    """A write-only file (no ``tell`` or ``seek``: zipfile streams into it)
    whose written bytes are taken out piece by piece."""

    def __init__(self) -> None:
        self._pieces: list[bytes] = []

    def write(self, data) -> int:
        self._pieces.append(bytes(data))
        return len(self._pieces[-1])

    def flush(self) -> None:
        pass

    def take(self) -> list[bytes]:
        """The bytes written since the last take."""
        pieces, self._pieces = self._pieces, []
        return pieces


def _column_bytes(col: np.ndarray) -> bytes:
    """A column chunk (n,) as little-endian float64 bytes."""
    return np.ascontiguousarray(col, dtype=_DTYPE).tobytes()


def _member(zf: zipfile.ZipFile, name: str, count: int):
    """An open ``<name>.npy`` member with the header of a (count,) float64 array."""
    info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
    member = zf.open(info, "w", force_zip64=True)
    header = {"descr": np.lib.format.dtype_to_descr(_DTYPE), "fortran_order": False}
    np.lib.format.write_array_header_1_0(member, {**header, "shape": (count,)})
    return member


def _copy_member(zf, name: str, count: int, spool, sink: _Sink) -> Iterator[bytes]:
    """The member ``<name>.npy`` from its spooled data, block by block."""
    spool.seek(0)
    with _member(zf, name, count) as member:
        while block := spool.read(BLOCK_BYTES):
            member.write(block)
            yield from sink.take()
    spool.close()  # (its disk space back before the next column)


def parse_npz(data, name: str) -> tuple[dict[str, np.ndarray], dict]:
    """Read a setpoint ``.npz``: ({column: (N,) array}, metadata), as the CSV reader's.

    ``data``: the archive's bytes, or an open binary file (read member by
    member: only the arrays are held, not the file's bytes as well).
    """
    source = io.BytesIO(data) if isinstance(data, bytes | bytearray) else data
    try:
        with np.load(source, allow_pickle=False) as z:
            arrays = {key: z[key] for key in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise InputError(
            f"not a readable npz ({exc})", expected="a setpoint .npz from nurbs", file=name
        ) from None
    raw = arrays.pop(METADATA_KEY, None)
    if raw is None or raw.shape != () or raw.dtype.kind != "U":
        raise InputError("no 'metadata' string", expected="a setpoint .npz from nurbs", file=name)
    try:
        meta = json.loads(str(raw[()]))
    except json.JSONDecodeError:
        meta = None
    if not isinstance(meta, dict):
        raise InputError("its metadata is not a JSON object", expected="a JSON object", file=name)
    check_setpoint_format(meta, name)
    return _columns(arrays, name), meta


def _columns(arrays: dict, name: str) -> dict[str, np.ndarray]:
    for col in ("t", "x", "y", "z"):
        if col not in arrays:
            raise InputError(f"no array {col!r}", expected="t,u,s,x,y,z,feed,... arrays", file=name)
    n = len(arrays["t"])
    for key, arr in arrays.items():
        if arr.shape != (n,) or arr.dtype != np.float64:
            raise InputError(
                f"array {key!r} has shape {arr.shape} and dtype {arr.dtype}",
                expected=f"({n},) float64 like 't'",
                file=name,
            )
        if not np.all(np.isfinite(arr)):
            raise InputError(f"array {key!r} has a value that is not finite", file=name)
    if n < 2:
        raise InputError(f"{n} rows", expected="at least 2", file=name)
    check_setpoint_values(arrays, name)
    return arrays
