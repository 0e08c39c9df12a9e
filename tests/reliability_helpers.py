"""Shared by the reliability tests: the CLI as a real subprocess, with faults."""

from __future__ import annotations

import os
import re
import resource
import shutil
import subprocess
import sys
import time
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NURBS = [sys.executable, "-m", "nurbscli"]
DEMO_JOB = ROOT / "configs/jobs/ffsr_demo.yaml"
TEMPORARY = re.compile(r"^\..+\.nurbs-\d+-[0-9a-f]{8}-[0-9a-f]{8}\.(tmp|old)$")
# the hash of this machine's name in a temporary's name (nurbscli/io/atomic.py)
HOST = f"{zlib.crc32(os.uname().nodename.encode()):08x}"


def env(**extra: str) -> dict:
    """The environment of a subprocess: this one without test hooks, plus ``extra``."""
    out = {k: v for k, v in os.environ.items() if not k.startswith("NURBS_TEST_")}
    out.update(extra)
    return out


def file_size_limit(nbytes: int):
    """A preexec_fn: the child may write files of at most ``nbytes`` (ulimit -f)."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))

    return limit


def nurbs(
    args,
    *,
    cwd=ROOT,
    extra_env=None,
    fsize=None,
    stdout=subprocess.PIPE,
    close_stdout=False,
    timeout=300,
):
    """Run ``nurbs ARGS`` to the end; stdout and stderr as bytes. ``fsize``: the
    largest file it may write (ulimit -f); ``close_stdout``: started with fd 1
    closed (>&-)."""

    def prepare() -> None:
        if fsize is not None:
            file_size_limit(fsize)()
        if close_stdout:
            os.close(1)

    return subprocess.run(
        NURBS + [str(a) for a in args],
        cwd=cwd,
        env=env(**(extra_env or {})),
        stdout=stdout,
        stderr=subprocess.PIPE,
        preexec_fn=prepare if (fsize is not None or close_stdout) else None,
        timeout=timeout,
        check=False,
    )


def start(args, *, cwd=ROOT, extra_env=None, stdout=subprocess.DEVNULL) -> subprocess.Popen:
    """Start ``nurbs ARGS`` in the background."""
    return subprocess.Popen(
        NURBS + [str(a) for a in args],
        cwd=cwd,
        env=env(**(extra_env or {})),
        stdout=stdout,
        stderr=subprocess.PIPE,
    )


def wait_for(predicate, proc: subprocess.Popen | None = None, timeout: float = 120.0) -> None:
    """Poll until ``predicate()``; fail early if ``proc`` ends first."""
    end = time.monotonic() + timeout
    while not predicate():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"ended first ({proc.returncode}): {proc.stderr.read()!r}")
        if time.monotonic() > end:
            raise AssertionError("timed out")
        time.sleep(0.01)


def temporaries(folder: Path) -> list[str]:
    """The nurbs temporaries in ``folder``."""
    return sorted(p.name for p in Path(folder).iterdir() if TEMPORARY.match(p.name))


def hidden(folder: Path) -> list[str]:
    """Every hidden entry in ``folder`` (a temporary of any naming)."""
    return sorted(p.name for p in Path(folder).iterdir() if p.name.startswith("."))


def without_write_permission() -> list[str] | None:
    """A command prefix under which the permission bits bind (None: not possible here).

    As root they do not: root then runs without CAP_DAC_OVERRIDE through setpriv.
    """
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        return None
    caps = "-dac_override,-dac_read_search"
    return [setpriv, "--bounding-set", caps, "--inh-caps", caps]


def own_lines(stderr: bytes) -> str:
    """stderr without the ``warning:`` lines (the fit's own about the demo's sample
    come first): what the command says about the failure itself."""
    text = stderr.decode()
    return "".join(x for x in text.splitlines(keepends=True) if not x.startswith("warning: "))
