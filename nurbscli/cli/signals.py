"""Signals (formats-2 section 8): SIGINT, SIGTERM and SIGHUP end any command cleanly.

The handler removes every live temporary file and folder (the registry of
:mod:`nurbscli.io.atomic`), prints one ``error:`` line and exits with
128 + the signal's number: 130, 143, 129. It ends the process at once
(``os._exit``), so no half-done step runs on after it. A run folder's swap
is never split: renameat2 exchanges it in one call, and a signal between the
fallback's two renames is held back until both are done (``deferred_signals``).

SIGPIPE stays ignored, as Python sets it: a write to a closed pipe raises
BrokenPipeError, which the writers and :func:`nurbscli.cli.main.main` turn
into a quiet exit 0.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

_WHAT = {"SIGINT": "interrupted", "SIGTERM": "terminated", "SIGHUP": "hung up"}
HANDLED = {getattr(signal, name): what for name, what in _WHAT.items() if hasattr(signal, name)}


def exit_code(signum: int) -> int:
    """The shell's exit status of a command ended by this signal: 128 + its number."""
    return 128 + int(signum)


def _handler(owner: int):
    def handle(signum, frame) -> None:
        if os.getpid() != owner:  # a forked helper (the CSV formatter): just go
            os._exit(exit_code(signum))
        atomic = _atomic()
        if atomic is not None and atomic.hold_signal(signum):
            return  # in the middle of a swap: handled again once it is done
        if atomic is not None:
            atomic.remove_temporaries()
        try:
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        try:
            os.write(2, f"error: {HANDLED[signum]}\n".encode())
        except OSError:
            pass
        os._exit(exit_code(signum))

    return handle


def _atomic():
    # Only the writers of nurbscli.io.atomic make temporaries and hold signals
    # back: if it was never imported (nurbs --help) there is nothing to do.
    # Looked up rather than imported, so that the handler never imports (and
    # --help stays free of the io stack).
    return sys.modules.get("nurbscli.io.atomic")


@contextmanager
def handled_signals():
    """SIGINT, SIGTERM and SIGHUP handled for the block; the previous handlers after it.

    A signal that was ignored when the command started (``nohup``, a
    background job's SIGINT) stays ignored. Only the main thread can install
    handlers; elsewhere (an embedding program's thread) the block runs with
    the handlers it has.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handle = _handler(os.getpid())
    previous = {}
    for sig in HANDLED:
        old = signal.getsignal(sig)
        if old is not signal.SIG_IGN and old is not None:
            previous[sig] = signal.signal(sig, handle)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
