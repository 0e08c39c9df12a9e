"""Folders replaced as a whole: built beside the target, swapped in, repaired after a crash.

The swap. On Linux it is one ``renameat2(RENAME_EXCHANGE)`` (through ctypes):
the new folder and the old one trade names in one system call, so DIR is the
old or the new folder at every instant; a crash at any point leaves DIR whole,
and at worst the old folder under its temporary name, which the next run
removes. Where renameat2 is missing or the file system refuses the exchange,
the fallback is two renames, DIR to ``.DIR.nurbs-PID-X.old`` and the new folder
to DIR, with SIGINT/SIGTERM/SIGHUP held back between them. No POSIX call
replaces a non-empty folder, so the fallback cannot keep DIR present for the
instant between the renames; what it keeps is recoverability: a crash in that
instant leaves the old folder whole under its ``.old`` name, and the next run
into DIR (:func:`recover_folder`, called by ``check_run_folder``) renames it
back before anything else. A failed second rename puts the old folder back.
"""

from __future__ import annotations

import errno
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from nurbscli.errors import InputError
from nurbscli.io.atomic import (
    deferred_signals,
    discard,
    leftovers,
    remove_leftovers,
    sync_folder,
    temp_path,
    track,
    untrack,
    write_error,
)
from nurbscli.io.faults import fault_point, injected_eio

AT_FDCWD = -100
RENAME_EXCHANGE = 2
# renameat2 exists but this kernel or file system cannot exchange: use the fallback.
NO_EXCHANGE = frozenset(
    e for e in (errno.ENOSYS, errno.EINVAL, getattr(errno, "ENOTSUP", 0), errno.EOPNOTSUPP) if e
)


def _mkdir(path: Path, name: str) -> None:
    try:
        path.mkdir()  # 0777 & ~umask: the mode mkdir gives
    except OSError as exc:
        raise write_error(exc, name, "a writable folder") from None


def make_folder(path: Path) -> Path | None:
    """Create ``path`` and its missing parents; returns the top-most folder it created
    (None when ``path`` was there)."""
    path = Path(os.path.abspath(path))
    missing = []
    probe = path
    while not probe.exists() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise InputError("is not a folder", expected="a folder", file=str(probe))
    for folder in reversed(missing):
        try:
            folder.mkdir()
        except FileExistsError:
            if not folder.is_dir():
                raise InputError("is not a folder", expected="a folder", file=str(folder)) from None
        except OSError as exc:
            if missing[-1] != folder:
                discard(missing[-1])
            raise write_error(exc, str(folder), "a writable folder") from None
    return missing[-1] if missing else None


@contextmanager
def new_folder(path) -> Iterator[Path]:
    """A folder (and its parents) created for the block's output: if the block
    fails or a signal ends the process, what it created is removed again."""
    created = make_folder(Path(path))
    if created is not None:
        track(created)
    try:
        yield Path(path)
    except BaseException:
        if created is not None:
            discard(created)
        raise
    finally:
        if created is not None:
            untrack(created)


@contextmanager
def folder_replacement(target) -> Iterator[Path]:
    """A new private temporary folder beside ``target`` for the block to fill;
    when the block ends it is swapped in as ``target`` (replacing an older one),
    when it fails it is removed (and the parents it created)."""
    name = str(target)
    target = Path(os.path.abspath(target))  # `-o .` is the folder by its name in its parent
    with new_folder(target.parent):
        remove_leftovers(target.parent)
        tmp = temp_path(target)
        track(tmp)
        try:
            _mkdir(tmp, name)
            yield tmp
            swap_in(tmp, target, name)
        except BaseException:
            discard(tmp)
            raise
        finally:
            untrack(tmp)


def swap_in(tmp: Path, target: Path, name: str | None = None) -> None:
    """Put the finished folder ``tmp`` in place as ``target``; an older one is removed."""
    sync_folder(tmp)
    try:
        if not target.exists() and not target.is_symlink():
            os.rename(tmp, target)
        elif _exchange(tmp, target):  # tmp now names the old folder, still tracked
            fault_point("swap")
            discard(tmp)
        else:
            _two_renames(tmp, target)
    except OSError as exc:
        raise write_error(exc, name or str(target), "a writable folder") from None
    sync_folder(target.parent)


def _renameat2():
    if not sys.platform.startswith("linux") or os.environ.get("NURBS_TEST_NO_EXCHANGE"):
        return None
    import ctypes

    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):  # a libc without it (glibc < 2.28)
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


def _exchange(a: Path, b: Path) -> bool:
    """Exchange two folders' names atomically; False where that cannot be done here."""
    fn = _renameat2()
    if fn is None:
        return False
    import ctypes

    injected_eio("swap")
    if fn(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in NO_EXCHANGE:
        return False
    raise OSError(err, os.strerror(err), str(b))


def _two_renames(tmp: Path, target: Path) -> None:
    """The fallback: old out of the way, new in, signals held back in between."""
    old = temp_path(target, "old")
    with deferred_signals():
        os.rename(target, old)
        fault_point("swap")  # a crash here: DIR missing, the old whole at .old (recoverable)
        try:
            injected_eio("swap")
            os.rename(tmp, target)
        except OSError:
            os.rename(old, target)  # put the old folder back
            raise
        track(old)
    try:
        discard(old)
    finally:
        untrack(old)


def recover_folder(target) -> None:
    """Repair what an interrupted run left beside ``target``: put an old folder
    back where a swap was cut short (DIR missing), and remove dead runs' temporaries."""
    target = Path(os.path.abspath(target))
    folder = target.parent
    if not target.exists() and not target.is_symlink():
        olds = sorted(leftovers(folder, "old", target.name), key=_mtime)
        if olds:
            try:
                os.rename(olds[-1], target)
            except OSError:
                pass
    remove_leftovers(folder)


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0
