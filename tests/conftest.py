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


def pytest_addoption(parser):
    parser.addoption(
        "--fuzz-all", action="store_true", help="run every case of the fuzz corpus (make fuzz)"
    )


def pytest_configure(config):
    config.addinivalue_line("markers", "fuzz_all: a fuzz case that only --fuzz-all runs")


def pytest_collection_modifyitems(config, items):
    """Without --fuzz-all, the corpus's cases outside its CI subset are deselected."""
    if config.getoption("--fuzz-all"):
        return
    keep = [item for item in items if item.get_closest_marker("fuzz_all") is None]
    if len(keep) != len(items):
        config.hook.pytest_deselected(items=[i for i in items if i not in keep])
        items[:] = keep
