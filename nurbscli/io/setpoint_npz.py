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
import zipfile

import numpy as np

from nurbscli.errors import InputError
from nurbscli.io.setpoint_csv import (
    check_setpoint_format,
    check_setpoint_values,
    metadata_document,
)
from nurbscli.plan.setpoints import SetpointMeta, Setpoints

METADATA_KEY = "metadata"
NPZ_MAGIC = b"PK\x03\x04"  # a zip archive's first bytes
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # the zip format's earliest date: reproducible bytes


def npz_bytes(sp: Setpoints, meta: SetpointMeta | dict) -> bytes:
    """The ``.npz`` archive of the setpoints and their metadata (uncompressed).

    Written as ``np.savez`` writes it (a zip of ``<name>.npy`` members in the
    ``.npy`` format) but with a fixed member date, so that the same setpoints
    give the same bytes.
    """
    arrays = {
        name: np.ascontiguousarray(col, dtype=np.float64) for name, col in sp.columns().items()
    }
    doc = json.dumps(metadata_document(sp, meta), separators=(",", ":"))
    arrays[METADATA_KEY] = np.array(doc)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, arr in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            with zf.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, arr, allow_pickle=False)
    return buf.getvalue()


def parse_npz(data: bytes, name: str) -> tuple[dict[str, np.ndarray], dict]:
    """Read a setpoint ``.npz``: ({column: (N,) array}, metadata), as the CSV reader's."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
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
