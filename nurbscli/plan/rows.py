"""Runs of setpoints in chunks of rows: the bounded-memory form of a long run.

A long program has millions of setpoints; everything per row (the samples,
the joints, the checks, the output) is computed in chunks of
``PlannerSettings.chunk_rows`` rows, and a run that must be read again (the
accepted round of a piece, read back by the job layer and the writers) is
kept in a :class:`SetpointRows`: in memory while it is small, else
spilled to an anonymous temporary file, one chunk at a time. Every helper
here is generic over the dataclass's array fields (``Setpoints`` and its
per-row companions), so a column added to ``Setpoints`` flows through.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Iterable, Iterator

import numpy as np


def row_count(value) -> int:
    """The rows of a per-row dataclass (the length of its first array field)."""
    for f in dataclasses.fields(value):
        arr = getattr(value, f.name)
        if isinstance(arr, np.ndarray) and arr.ndim >= 1:
            return len(arr)
    raise ValueError(f"{type(value).__name__} has no per-row array")


def _row_fields(value, n: int) -> list[str]:
    return [
        f.name
        for f in dataclasses.fields(value)
        if isinstance(getattr(value, f.name), np.ndarray)
        and getattr(value, f.name).ndim >= 1
        and len(getattr(value, f.name)) == n
    ]


def take_rows(value, start: int, stop: int):
    """Rows start..stop-1 of a per-row dataclass (its other fields as they are)."""
    n = row_count(value)
    return dataclasses.replace(
        value, **{k: getattr(value, k)[start:stop] for k in _row_fields(value, n)}
    )


def concat_rows(parts: list):
    """Per-row dataclasses of one type joined row-wise (the other fields the first's)."""
    if len(parts) == 1:
        return parts[0]
    names = _row_fields(parts[0], row_count(parts[0]))
    return dataclasses.replace(
        parts[0], **{k: np.concatenate([getattr(p, k) for p in parts]) for k in names}
    )


def chunk_bounds(n: int, chunk: int) -> list[tuple[int, int]]:
    """(start, stop) of the chunks of n rows, chunk rows each (the last fewer)."""
    return [(lo, min(lo + chunk, n)) for lo in range(0, n, max(int(chunk), 1))]


class SetpointRows:
    """A run kept chunk by chunk: in memory up to ``keep_rows`` rows, then in a temporary file.

    Each item is a tuple of per-row dataclasses of the same rows (the
    setpoints and what the checks computed at them). ``items()`` reads
    them back in order, as often as asked.
    """

    def __init__(self, *, keep_rows: int) -> None:
        self._keep = keep_rows
        self._items: list = []  # in memory: the items; spilled: their skeletons
        self._file = None
        self.count = 0
        self.last = None  # the last row of the setpoints (kept in memory)

    @property
    def spilled(self) -> bool:
        """Whether the rows are in the temporary file."""
        return self._file is not None

    def append(self, item: tuple) -> None:
        n = row_count(item[0])
        self.count += n
        if n:
            self.last = take_rows(item[0], n - 1, n)
        if not self.spilled:
            self._items.append(item)
            if self.count <= self._keep:
                return
            # over the budget: everything so far goes to the file
            self._file = tempfile.TemporaryFile(prefix="nurbs-rows-")
            held, self._items = self._items, []
            for old in held:
                self._items.append(tuple(self._write(v) for v in old))
            return
        self._items.append(tuple(self._write(v) for v in item))

    def _write(self, value):
        if value is None:  # (a check without per-row data)
            return None
        arrays = {}
        for f in dataclasses.fields(value):
            arr = getattr(value, f.name)
            if isinstance(arr, np.ndarray):
                np.lib.format.write_array(self._file, np.ascontiguousarray(arr))
                arrays[f.name] = None
        return (
            type(value),
            {
                f.name: getattr(value, f.name)
                for f in dataclasses.fields(value)
                if f.name not in arrays
            },
            list(arrays),
        )

    def items(self) -> Iterator[tuple]:
        if not self.spilled:
            yield from self._items
            return
        if self._file is None:
            return
        self._file.seek(0)
        for skeleton in list(self._items):
            yield tuple(None if s is None else self._read(*s) for s in skeleton)

    def _read(self, kind, fixed, names):
        values = {k: np.lib.format.read_array(self._file) for k in names}
        return kind(**fixed, **values)

    def chunks(self) -> Iterator:
        """The first member (the setpoints) of each item, in order."""
        for item in self.items():
            yield item[0]

    def joined(self) -> tuple:
        """Everything as one item (the whole run in memory)."""
        items = list(self.items())
        return tuple(
            None if items[0][j] is None else concat_rows([it[j] for it in items])
            for j in range(len(items[0]))
        )

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def rechunk(parts: Iterable, chunk: int) -> Iterator:
    """Per-row dataclasses regrouped into chunks of ``chunk`` rows (the last fewer)."""
    held: list = []
    count = 0
    for part in parts:
        held.append(part)
        count += row_count(part)
        while count >= chunk:
            whole = concat_rows(held)
            yield take_rows(whole, 0, chunk)
            count -= chunk
            held = [take_rows(whole, chunk, chunk + count)] if count else []
    if held:
        yield concat_rows(held)
