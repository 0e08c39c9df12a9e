"""Output that cannot lie: every byte checked, every temporary known, nothing half-written left.

* Files (:func:`write_bytes`) are built in a temporary file beside the target,
  flushed and fsynced, then renamed over it: a failure leaves the earlier file
  untouched. ``-`` (or None) is stdout (:func:`write_output`), written to its
  file descriptor with every byte checked.
* A short write or ENOSPC/EFBIG/EIO/EDQUOT is an :class:`OutputError` (exit 1,
  ``FILE: could not write: no space left on device`` or the OS's reason;
  stdout is named ``<stdout>``). A broken pipe on stdout stays a
  BrokenPipeError: the reader went away, and ``cli.main`` ends the command
  quietly (exit 0).
* Temporaries are named ``.NAME.nurbs-PID-HOST-XXXXXXXX.tmp`` (``.old`` for a
  folder being replaced; HOST a hash of this machine's name) and registered
  while they live (:func:`track`): the signal handler removes them
  (:func:`remove_temporaries`), and a later write beside them removes those
  of this machine whose process is gone (:func:`remove_leftovers`), as after
  a kill -9. Another machine's (a shared folder) are left alone: whether
  their process lives cannot be told from here.

Test-only fault injection: :mod:`nurbscli.io.faults` (``fault_point`` at a
file's finished temporary, just before its rename).
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import signal
import stat
import sys
import zlib
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path

from nurbscli.errors import InputError, NurbsError
from nurbscli.io.faults import fault_point

STDOUT_NAME = "<stdout>"
# The errors of an output that ran out of room or broke: exit 1, not bad usage.
FULL = frozenset(
    e for e in (errno.ENOSPC, errno.EFBIG, errno.EIO, getattr(errno, "EDQUOT", None)) if e
)
TEMP_NAME = re.compile(
    r"^\.(?P<name>.+)\.nurbs-(?P<pid>\d+)-(?P<host>[0-9a-f]{8})-[0-9a-f]{8}\.(?P<kind>tmp|old)$"
)
_NODE = os.uname().nodename if hasattr(os, "uname") else os.environ.get("COMPUTERNAME", "")
HOST = f"{zlib.crc32(_NODE.encode()):08x}"  # whose temporaries this process may judge


class OutputError(NurbsError):
    """An output that could not be written whole (disk full, file too large, I/O error): exit 1."""

    exit_code = 1


def is_stdio(path: str | os.PathLike | None) -> bool:
    return path is None or str(path) == "-"


def write_error(exc: OSError, name: str, expected: str = "a writable file") -> NurbsError:
    """The error of a failed write: a full disk or I/O error is exit 1, the rest exit 2."""
    if exc.errno in FULL:
        reason = os.strerror(exc.errno)
        return OutputError(f"could not write: {reason[:1].lower()}{reason[1:]}", file=name)
    return InputError(f"cannot write: {exc.strerror}", expected=expected, file=name)


# --- the registry of live temporaries -------------------------------------------------

_LIVE: dict[Path, int] = {}  # temporary -> the pid that made it (a forked child is not it)


def track(path: Path) -> None:
    """Register a temporary file or folder until :func:`untrack`."""
    _LIVE[Path(path)] = os.getpid()


def untrack(path: Path) -> None:
    _LIVE.pop(Path(path), None)


def discard(path: Path) -> None:
    """Remove a file or a folder tree, whatever is (still) there."""
    path = Path(path)
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    except OSError:
        pass


def remove_temporaries() -> None:
    """Remove every live temporary of this process (the signal handler's cleanup)."""
    me = os.getpid()
    for path, owner in list(_LIVE.items()):
        if owner == me:
            discard(path)
            _LIVE.pop(path, None)


_HELD: dict = {"depth": 0, "pending": None}  # signals held back by deferred_signals


@contextmanager
def deferred_signals():
    """Hold SIGINT, SIGTERM and SIGHUP back for a few system calls that must not be split.

    The handler asks :func:`hold_signal` first; a signal that came meanwhile is
    raised again when the block ends. (Blocking the signal in this thread would
    not do: another thread, e.g. a BLAS worker, would take it and Python would
    run the handler here all the same.)
    """
    _HELD["depth"] += 1
    try:
        yield
    finally:
        _HELD["depth"] -= 1
        pending = _HELD["pending"]
        if _HELD["depth"] == 0 and pending is not None:
            _HELD["pending"] = None
            signal.raise_signal(pending)


def hold_signal(signum: int) -> bool:
    """For the signal handler: True (and the signal kept for later) inside deferred_signals."""
    if _HELD["depth"] > 0:
        _HELD["pending"] = signum
        return True
    return False


def temp_path(target: Path, kind: str = "tmp") -> Path:
    """A fresh temporary name beside ``target`` that a later run recognizes."""
    target = Path(target)
    token = os.urandom(4).hex()
    return target.parent / f".{target.name}.nurbs-{os.getpid()}-{HOST}-{token}.{kind}"


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    if os.name != "posix":  # no safe probe: keep everything
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):  # another user's process, or not a pid: keep it
        return True
    return True


def leftovers(folder: Path, kind: str = "tmp", name: str | None = None) -> list[Path]:
    """The temporaries in ``folder`` whose process is gone (of ``kind``, for target ``name``)."""
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return []
    found = []
    for entry in entries:
        m = TEMP_NAME.match(entry.name)
        if not m or m["kind"] != kind or name not in (None, m["name"]) or m["host"] != HOST:
            continue
        if not _alive(int(m["pid"])):
            found.append(Path(folder) / entry.name)
    return found


def remove_leftovers(folder: Path) -> None:
    """Remove the temporaries that dead nurbs processes left in ``folder``.

    A ``.old`` folder is removed only where its target exists again: one whose
    target is missing is a run folder's swap cut short, for
    :func:`nurbscli.io.folder_swap.recover_folder` to put back.
    """
    for path in leftovers(folder, "tmp"):
        discard(path)
    for path in leftovers(folder, "old"):
        target = path.parent / TEMP_NAME.match(path.name)["name"]
        if target.exists() or target.is_symlink():
            discard(path)


# --- writing --------------------------------------------------------------------------


def write_all(fd: int, data: bytes, name: str) -> None:
    """Write every byte of ``data`` to ``fd``; a short write that cannot go on is an error."""
    view = memoryview(data)
    while view:
        try:
            n = os.write(fd, view)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise write_error(exc, name) from None
        if n <= 0:  # nothing went out and no error said why: the device is full
            raise write_error(OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)), name)
        view = view[n:]


def sync(fd: int, name: str) -> None:
    """fsync a regular file: a delayed allocation or I/O error shows here, not later."""
    try:
        if stat.S_ISREG(os.fstat(fd).st_mode):
            os.fsync(fd)
    except OSError as exc:
        raise write_error(exc, name) from None


def sync_folder(folder: Path) -> None:
    """fsync a folder, so the renames in it survive a crash (best effort: some
    file systems cannot, and the file is already in place)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_text(path: str | os.PathLike | None, text: str) -> None:
    """Write ``text`` to ``path`` atomically, or to stdout for ``-``/None."""
    write_output(path, text.encode("utf-8"))


def write_output(path: str | os.PathLike | None, data: bytes | Iterable[bytes]) -> None:
    """Write UTF-8 ``data`` (or its consecutive pieces, any iterable: each is
    written as it is produced, and a failure while they are produced leaves
    nothing) to ``path`` atomically, or to stdout for ``-``/None."""
    pieces = [data] if isinstance(data, bytes) else data
    if is_stdio(path):
        _write_stdout(pieces)
        return
    write_bytes(path, pieces)


def _stream_fd(stream) -> int | None:
    try:
        return stream.fileno()
    except (AttributeError, OSError, ValueError):  # no file under it (captured in tests)
        return None


def _write_stdout(pieces: list[bytes]) -> None:
    stream = sys.stdout
    if stream is None:  # started with stdout closed (>&-)
        raise write_error(OSError(errno.EBADF, "stdout is closed"), STDOUT_NAME, "an open stdout")
    fd = _stream_fd(stream)
    try:
        stream.flush()
        if fd is None:
            out = getattr(stream, "buffer", None)
            for piece in pieces:
                if out is None:
                    stream.write(piece.decode("utf-8"))
                else:
                    out.write(piece)
            stream.flush()
            return
        for piece in pieces:
            write_all(fd, piece, STDOUT_NAME)
    except BrokenPipeError:
        raise  # the reader went away: cli.main ends the command quietly
    except OSError as exc:
        raise write_error(exc, STDOUT_NAME) from None
    sync(fd, STDOUT_NAME)


def write_bytes(path: str | os.PathLike, data: bytes | list[bytes]) -> None:
    """Write ``data`` to the file ``path``: a temporary beside it, fsynced, renamed over it."""
    name = str(path)
    pieces = [data] if isinstance(data, bytes) else data
    target = Path(path)
    if target.is_dir():
        raise InputError("is a directory", expected="a file path for the output", file=name)
    if target.exists() and not target.is_file():
        # A device or pipe (/dev/null, /dev/stdout, a FIFO): write through it.
        # Renaming over it would replace e.g. /dev/null with a regular file.
        _write_through(target, pieces, name)
        return
    if target.is_symlink():  # replace the file the link points to, not the link
        target = Path(os.path.realpath(target))
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(
            f"folder {str(folder)!r} does not exist", expected="an existing folder", file=name
        )
    remove_leftovers(folder)
    tmp = temp_path(target)
    track(tmp)
    try:
        _write_new(tmp, pieces, name)
        fault_point("rename")
        os.replace(tmp, target)
    except BaseException as exc:
        discard(tmp)
        if isinstance(exc, OSError):
            raise write_error(exc, name) from None
        raise
    finally:
        untrack(tmp)
    sync_folder(folder)


def _write_new(tmp: Path, pieces: list[bytes], name: str) -> None:
    """Create ``tmp`` (the mode open() would give: 0666 & ~umask) with every byte, fsynced."""
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
    except OSError as exc:
        raise write_error(exc, name, "a writable folder") from None
    try:
        for piece in pieces:
            write_all(fd, piece, name)
        sync(fd, name)
    finally:
        os.close(fd)


def _write_through(target: Path, pieces: list[bytes], name: str) -> None:
    try:
        fd = os.open(target, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise write_error(exc, name, "a writable output") from None
    try:
        for piece in pieces:
            write_all(fd, piece, name)  # a BrokenPipeError (-o /dev/stdout | head) ends quietly
    finally:
        os.close(fd)


# --- reading --------------------------------------------------------------------------


def display_path(path: str) -> str:
    """A path as messages show it: relative to the working folder when inside it
    (a job file's paths are resolved to absolute ones)."""
    p = Path(path)
    if str(path) == "-" or not p.is_absolute():
        return str(path)
    try:
        return str(p.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def read_text(path: str | os.PathLike) -> tuple[str, str]:
    """Read a text input; ``-`` reads stdin. Returns (text, display name)."""
    if str(path) == "-":
        name = "<stdin>"
        buffer = getattr(sys.stdin, "buffer", None)
        if buffer is None:  # a text stream without bytes underneath (tests)
            return sys.stdin.read(), name
        data = buffer.read()
    else:
        name = str(path)
        data = _read_file(Path(path), name)
    try:
        return data.decode("utf-8-sig"), name
    except UnicodeDecodeError as exc:
        raise InputError(
            f"not UTF-8 text (byte {exc.start})", expected="a text file", file=name
        ) from None


def _read_file(p: Path, name: str) -> bytes:
    if p.is_dir():
        raise InputError("is a directory", expected="a file", file=name)
    if not p.exists():
        raise InputError("no such file", expected="an existing file", file=name)
    try:
        return p.read_bytes()
    except OSError as exc:
        raise InputError(
            f"cannot read: {exc.strerror}", expected="a readable file", file=name
        ) from None
