"""Run a fuzz case in-process and judge it by issue 15's rules.

The rules: exit 0, 1 or 2; never ``internal error``; on failure exactly one
``error:`` line (after any ``warning:`` lines), none over 1,000 characters, and no output file or temporary left; on
success no stray stderr line (only ``warning:`` lines, the command's one
summary line, and the plots ``plot`` names). A Python warning (numpy's
RuntimeWarning, matplotlib's UserWarning) is caught wherever it is raised,
even where the warnings registry would print it only once, and counts as a
stray line.
"""

from __future__ import annotations

import io
import os
import shutil
import sys
import warnings
from pathlib import Path


class _Stream(io.TextIOWrapper):
    def __init__(self) -> None:
        super().__init__(io.BytesIO(), encoding="utf-8", errors="replace", write_through=True)

    def text(self) -> str:
        self.flush()
        return self.buffer.getvalue().decode("utf-8", errors="replace")


def run_cli(argv: list) -> tuple[int, str, str, list[str]]:
    """``nurbs ARGV`` in-process: exit code, stdout, stderr, the Python warnings raised."""
    from nurbscli.cli.main import main

    old = sys.stdin, sys.stdout, sys.stderr
    out, err = _Stream(), _Stream()
    sys.stdin = io.TextIOWrapper(io.BytesIO(b""), encoding="utf-8")
    sys.stdout, sys.stderr = out, err
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                main([str(a) for a in argv])
                code = 0
            except SystemExit as exc:
                code = 0 if exc.code is None else exc.code
    finally:
        sys.stdin, sys.stdout, sys.stderr = old
    raised = [
        f"{w.category.__name__}: {w.message} ({Path(w.filename).name}:{w.lineno})" for w in caught
    ]
    return code, out.text(), err.text(), raised


def run_case(case, tmp: Path) -> tuple[int, str, list[str]]:
    """Run ``case`` in a fresh ``tmp``; returns (exit code, stderr, what broke the rules)."""
    if tmp.exists():
        shutil.rmtree(tmp)
    (tmp / "in").mkdir(parents=True)
    for name, data in case.files.items():
        (tmp / "in" / name).write_bytes(data)
    argv = [str(a).replace("{tmp}", str(tmp)) for a in case.argv]
    cwd = os.getcwd()
    os.chdir(tmp / "in")
    try:
        code, _, err, raised = run_cli(argv)
    finally:
        os.chdir(cwd)
    return code, err, judge(argv, code, err, raised, tmp)


def judge(argv: list[str], code, err: str, raised: list[str], tmp: Path) -> list[str]:
    """What in one run breaks the rules (empty: it kept them)."""
    problems = [f"python warning: {w}" for w in raised]
    lines = err.splitlines()
    if code not in (0, 1, 2):
        problems.append(f"exit {code!r}")
    if "internal error" in err or "Traceback" in err:
        problems.append("internal error")
    left = sorted(p.name for p in tmp.iterdir() if p.name != "in")
    left += sorted(p.name for p in (tmp / "in").iterdir() if p.name.startswith("."))
    if code != 0:
        errors = [line for line in lines if not line.startswith("warning: ")]
        if len(errors) != 1 or not lines[-1].startswith("error: "):
            problems.append(f"{len(errors)} stderr lines besides warnings, not one error line")
        if any(len(line) > 1000 for line in lines):
            problems.append("a stderr line over 1000 characters")
        if left:
            problems.append(f"left behind: {left}")
        return problems
    others = [line for line in lines if not line.startswith("warning: ")]
    if argv[0] == "plot":
        others = [line for line in others if not line.startswith(str(tmp))]
    allowed = 1 if argv[0] in ("interpolate", "run") else 0
    if any(len(line) > 1000 for line in lines):
        problems.append("a stderr line over 1000 characters")
    if len(others) > allowed or any(line.startswith("error") for line in others):
        problems.append(f"stray stderr lines: {others[:3]}")
    return problems
