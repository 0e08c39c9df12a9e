"""Work split between this process and a forked child, for the two cores of a bulk format.

The child inherits the data (nothing is pickled on the way in) and sends its
bytes back through a pipe while this process does its own share. Without
``fork``, a second core or a pipe, everything is done here; so is the child's
share when the child fails.
"""

from __future__ import annotations

import os
from collections.abc import Callable


def in_two(first: Callable[[], list[bytes]], second: Callable[[], list[bytes]]) -> list[bytes]:
    """``first() + second()``, with ``second`` run in a forked child when it can be.

    The child's pieces come back joined as one bytes object.
    """
    if (os.cpu_count() or 1) < 2 or not hasattr(os, "fork"):
        return first() + second()
    try:
        read_end, write_end = os.pipe()
    except OSError:
        return first() + second()
    try:
        pid = os.fork()
    except OSError:  # no fork here: do it all in this process
        os.close(read_end)
        os.close(write_end)
        return first() + second()
    if pid == 0:  # the child: work, send, and leave without any cleanup of the parent's
        status = 1
        try:
            os.close(read_end)
            with os.fdopen(write_end, "wb") as out:
                for piece in second():
                    out.write(piece)
            status = 0
        finally:
            os._exit(status)
    os.close(write_end)
    inp = os.fdopen(read_end, "rb")
    try:
        mine = first()
        theirs = inp.read()
    finally:  # also when this share fails: never leave the child blocked on the pipe
        inp.close()
        _, status = os.waitpid(pid, 0)
    if status != 0:  # the child failed: do its share here
        return mine + second()
    return [*mine, theirs]
