"""Atomic output: write a temporary file beside the target, then rename.

A failed command leaves nothing at the output path; ``-`` means stdout.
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


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise InputError("is a directory", expected="a file path for the output", file=str(path))
    if not folder.is_dir():
        raise InputError(f"folder {str(folder)!r} does not exist", expected="an existing folder", file=str(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def read_text(path: str | os.PathLike) -> tuple[str, str]:
    """Read a text input; ``-`` reads stdin. Returns (text, display name)."""
    if str(path) == "-":
        return sys.stdin.read(), "<stdin>"
    p = Path(path)
    name = str(path)
    if p.is_dir():
        raise InputError("is a directory", expected="a file", file=name)
    if not p.exists():
        raise InputError("no such file", expected="an existing file", file=name)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", expected="a readable file", file=name) from None
    try:
        return data.decode("utf-8-sig"), name
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start})", expected="a text file", file=name) from None
