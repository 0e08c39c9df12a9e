"""Progress bars for long fits and interpolations, on a terminal only (rich, imported when needed).

The fit reports its stages through a callback; an interpolation its
planning, then the rows written chunk by chunk. The bar appears only when
the work has run for PROGRESS_DELAY seconds and stderr is a terminal, so
short runs, pipes and tests stay silent.
"""

from __future__ import annotations

import sys
import threading
from contextlib import contextmanager

PROGRESS_DELAY = 2.0
"""Seconds a fit runs before its bar shows: a bar that flashes for a short fit is noise."""


class _Bar:
    """The callback of the fit; shows a rich progress bar after PROGRESS_DELAY."""

    def __init__(self, label: str = "fit", stage: str = "fitting") -> None:
        self.label = label
        self.stage, self.done, self.total = stage, 0.0, 1.0
        self.progress = None
        self.closed = False
        self.lock = threading.Lock()
        self.timer = threading.Timer(PROGRESS_DELAY, self.show)
        self.timer.daemon = True
        self.timer.start()

    def __call__(self, stage: str, done: float, total: float) -> None:
        with self.lock:
            self.stage, self.done, self.total = stage, done, max(total, 1e-300)
            if self.progress is not None:
                self.progress.update(self.task, description=stage, completed=done, total=total)

    def show(self) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        with self.lock:
            if self.closed:
                return
            self.progress = Progress(
                TextColumn(self.label + ": {task.description}"),
                BarColumn(),
                TimeElapsedColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self.task = self.progress.add_task(self.stage, total=self.total, completed=self.done)
            self.progress.start()

    def close(self) -> None:
        self.timer.cancel()
        with self.lock:
            self.closed = True
            if self.progress is not None:
                self.progress.stop()


@contextmanager
def fit_progress(stream=None):
    """A ``progress(stage, done, total)`` callback for :func:`~nurbscli.curve.fit_program`:
    a bar on a terminal (after PROGRESS_DELAY s), None when ``stream`` (default
    stderr) is not a terminal."""
    stream = sys.stderr if stream is None else stream
    if not getattr(stream, "isatty", lambda: False)():
        yield None
        return
    bar = _Bar()
    try:
        yield bar
    finally:
        bar.close()


class _Rows:
    """A setpoint stream whose chunks advance the bar as they are read (rows written)."""

    def __init__(self, rows, bar: _Bar) -> None:
        self._rows, self._bar = rows, bar

    def __getattr__(self, name):
        return getattr(self._rows, name)

    def chunks(self):
        done, total = 0, self._rows.count
        self._bar("writing", 0, total)
        for sp in self._rows.chunks():
            yield sp
            done += sp.count
            self._bar("writing", done, total)


class _Silent:
    """No bar: the rows as they are."""

    progress = None

    def __call__(self, stage: str, done: float, total: float) -> None:
        pass

    def rows(self, rows):
        return rows


class _InterpolationBar(_Bar):
    def rows(self, rows):
        """``rows`` (a setpoint stream) reporting the rows written."""
        return _Rows(rows, self)


@contextmanager
def interpolate_progress(stream=None, *, quiet: bool = False):
    """A tracker for a long interpolation: ``tracker(stage, done, total)`` and
    ``tracker.rows(stream)`` (the setpoint stream, its chunks counted as they
    are written); a bar on a terminal after PROGRESS_DELAY s, silent when
    ``stream`` (default stderr) is not a terminal or ``quiet``."""
    stream = sys.stderr if stream is None else stream
    if quiet or not getattr(stream, "isatty", lambda: False)():
        yield _Silent()
        return
    bar = _InterpolationBar("interpolate", "planning")
    try:
        yield bar
    finally:
        bar.close()
