"""Shared fixtures: run the CLI in-process, and the repository's paths."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def repo() -> Path:
    """The repository root."""
    return REPO


@pytest.fixture
def run_nurbs(capsys, monkeypatch):
    """Run ``nurbs ARGV...`` in-process: returns (exit code, stdout, stderr).

    ``stdin`` (bytes or str) feeds a binary-backed sys.stdin, as a pipe would.
    """

    def run(argv: list[str], stdin: bytes | str | None = None) -> tuple[int, str, str]:
        from nurbscli.cli.main import main

        if stdin is not None:
            data = stdin.encode() if isinstance(stdin, str) else stdin
            monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data), encoding="utf-8"))
        capsys.readouterr()
        with pytest.raises(SystemExit) as info:
            main([str(a) for a in argv])
        out, err = capsys.readouterr()
        code = info.value.code
        return (0 if code is None else int(code)), out, err

    return run
