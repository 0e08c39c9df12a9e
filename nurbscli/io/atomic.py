"""Atomic output: build a temporary file (or folder) beside the target, then rename.

A failed command leaves nothing at the output path; ``-`` means stdout.
Files (:func:`write_bytes`) and folders (:func:`temp_folder_beside`,
:func:`replace_folder`) share the temporary naming and the permissions a
plain ``open``/``mkdir`` would give.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from nurbscli.errors import InputError


def is_stdio(path: str | os.PathLike | None) -> bool:
    return path is None or str(path) == "-"


def write_text(path: str | os.PathLike | None, text: str) -> None:
    """Write ``text`` to ``path`` atomically, or to stdout for ``-``/None."""
    if is_stdio(path):
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    write_bytes(path, text.encode("utf-8"))


def write_output(path: str | os.PathLike | None, data: bytes | list[bytes]) -> None:
    """Write UTF-8 ``data`` (or its consecutive pieces) to ``path`` atomically,
    or to stdout for ``-``/None."""
    pieces = [data] if isinstance(data, bytes) else data
    if is_stdio(path):
        sys.stdout.flush()
        out = getattr(sys.stdout, "buffer", None)
        for piece in pieces:
            if out is None:  # a text-only stream (e.g. captured in tests)
                sys.stdout.write(piece.decode("utf-8"))
            else:
                out.write(piece)
        sys.stdout.flush()
        return
    write_bytes(path, pieces)


def write_bytes(path: str | os.PathLike, data: bytes | list[bytes]) -> None:
    name = str(path)
    pieces = [data] if isinstance(data, bytes) else data
    target = Path(path)
    if target.is_dir():
        raise InputError("is a directory", expected="a file path for the output", file=name)
    if target.exists() and not target.is_file():
        # A device or pipe (/dev/null, /dev/stdout, a FIFO): write through it.
        # Renaming over it would replace e.g. /dev/null with a regular file.
        try:
            with open(target, "wb") as fh:
                for piece in pieces:
                    fh.write(piece)
        except OSError as exc:
            raise InputError(
                f"cannot write: {exc.strerror}", expected="a writable output", file=name
            ) from None
        return
    if target.is_symlink():  # replace the file the link points to, not the link
        target = Path(os.path.realpath(target))
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(
            f"folder {str(folder)!r} does not exist", expected="an existing folder", file=name
        )
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise InputError(
            f"cannot write: {exc.strerror}", expected="a writable folder", file=name
        ) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            for piece in pieces:
                fh.write(piece)
        # mkstemp makes the file 0600; give it the mode open() would (0666 & ~umask).
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise InputError(
                f"cannot write: {exc.strerror}", expected="a writable file", file=name
            ) from None
        raise


def current_umask() -> int:
    """The process's umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def temp_folder_beside(target: Path) -> Path:
    """A new private temporary folder beside ``target`` (its parents created),
    with the mode ``mkdir`` would give."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    os.chmod(tmp, 0o777 & ~current_umask())  # mkdtemp makes it private; a result is not
    return tmp


def replace_folder(tmp: Path, target: Path) -> None:
    """Move the finished folder ``tmp`` into place at ``target``, replacing an older one."""
    import shutil

    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
        target.rename(old / target.name)
    tmp.rename(target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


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
