"""Test-only fault injection: environment variables read at named points of the writers.

Never set them outside the tests. ``NURBS_TEST_CRASH_AT=rename|swap`` ends
the process there with ``os._exit(99)`` (as a crash or kill -9 would);
``NURBS_TEST_PAUSE_AT=rename|swap`` sleeps there (``NURBS_TEST_PAUSE_SECONDS``,
default 30) after creating the file ``NURBS_TEST_PAUSE_MARK`` if set, so a
test can signal the process meanwhile; ``NURBS_TEST_EIO_AT=swap`` makes the
folder swap's rename fail with EIO; ``NURBS_TEST_NO_EXCHANGE=1`` swaps
folders with two renames instead of renameat2 (read by
:mod:`nurbscli.io.folder_swap`). ``rename`` is a file's finished temporary
just before its rename, ``swap`` the middle of a run folder's swap.
"""

from __future__ import annotations

import errno
import os
import time
from pathlib import Path


def fault_point(point: str) -> None:
    """Test-only: crash or pause here when the environment asks (see the module docstring)."""
    env = os.environ
    if env.get("NURBS_TEST_CRASH_AT") == point:
        os._exit(99)
    if env.get("NURBS_TEST_PAUSE_AT") == point:
        mark = env.get("NURBS_TEST_PAUSE_MARK")
        if mark:
            Path(mark).touch()
        time.sleep(float(env.get("NURBS_TEST_PAUSE_SECONDS", "30")))


def injected_eio(point: str) -> None:
    """Test-only: fail with EIO here when ``NURBS_TEST_EIO_AT`` names the point."""
    if os.environ.get("NURBS_TEST_EIO_AT") == point:
        raise OSError(errno.EIO, os.strerror(errno.EIO))
