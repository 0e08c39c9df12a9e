"""Many jobs in one command: independent runs in worker processes, one record each.

Workers are started with ``spawn`` (a fork of a process that holds numpy's
and scipy's threads can deadlock) and run with one BLAS thread each: the
jobs are the parallelism. A failing job never stops or loses the others;
each ends as a :class:`JobRecord`, from which the batch table is drawn. The
same table is drawn from finished folders' ``summary.json`` (`nurbs report`).
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

# BLAS and OpenMP thread counts of the workers: one each.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True, kw_only=True)
class BatchJob:
    """One job of a batch: its file, its name and its output folder."""

    path: str
    name: str
    out: str


@dataclass(frozen=True, kw_only=True)
class JobRecord:
    """How one job ended: its exit status, its message or its figures, its warnings."""

    name: str
    out: str
    status: int
    message: str | None = None
    duration: float | None = None
    setpoints: int | None = None
    max_chord_error: float | None = None
    binding: str | None = None
    line: str | None = None
    warnings: str = ""


@dataclass(frozen=True, kw_only=True)
class RunOptions:
    """What every job of a batch gets: the command line's overrides and the plots' settings."""

    overrides: dict
    plots: bool = True
    fmt: str = "png"
    dpi: int = 100


def record_from_summary(name: str, out: str, summary: dict, line: str | None = None) -> JobRecord:
    """A finished job's record from its summary (a Summary's dict, or summary.json)."""
    shares = summary.get("binding_share") or {}
    binding = max(shares, key=shares.get) if shares and max(shares.values()) > 0 else None
    return JobRecord(
        name=name,
        out=out,
        status=0,
        duration=summary.get("duration"),
        setpoints=summary.get("setpoints"),
        max_chord_error=summary.get("max_chord_error"),
        binding=binding,
        line=line,
    )


def run_one(job: BatchJob, options: RunOptions) -> JobRecord:
    """Run one job to its folder (in a worker); every failure becomes its record."""
    from nurbscli.errors import NurbsError

    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            summary, line = _run(job, options)
    except NurbsError as exc:
        text = " ".join(str(exc).split())
        return JobRecord(
            name=job.name, out=job.out, status=exc.exit_code, message=text, warnings=err.getvalue()
        )
    except Exception as exc:  # a bug: the batch goes on, the record says so
        text = f"internal error: {type(exc).__name__}: {' '.join(str(exc).split())}"
        return JobRecord(
            name=job.name, out=job.out, status=1, message=text, warnings=err.getvalue()
        )
    record = record_from_summary(job.name, job.out, summary, line)
    return JobRecord(**{**vars(record), "warnings": err.getvalue()})


def _run(job: BatchJob, options: RunOptions) -> tuple[dict, str]:
    from nurbscli.io.job_file import load_job_or_waypoints
    from nurbscli.io.run_folder import check_run_folder, write_run_folder
    from nurbscli.job.runner import run_job
    from nurbscli.job.summary import run_line

    spec = load_job_or_waypoints(job.path).with_overrides(**options.overrides)
    check_run_folder(job.out)
    result = run_job(spec)
    write_run_folder(result, job.out, plots=options.plots, fmt=options.fmt, dpi=options.dpi)
    return result.summary.to_dict(), run_line(result.summary)


def run_batch(
    jobs: list[BatchJob],
    options: RunOptions,
    workers: int,
    done: Callable[[JobRecord], None],
) -> list[JobRecord]:
    """Run the jobs on ``workers`` spawn-started processes; ``done`` sees each record
    as its job finishes. Returns the records in the jobs' order."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context

    workers = max(1, min(workers, len(jobs)))
    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    os.environ.update({k: "1" for k in THREAD_VARIABLES})  # the workers inherit them
    try:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(run_one, job, options): i for i, job in enumerate(jobs)}
            records: list[JobRecord | None] = [None] * len(jobs)
            for future in as_completed(futures):
                i = futures[future]
                records[i] = _result(future, jobs[i])
                done(records[i])
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    return [r for r in records if r is not None]


def _result(future, job: BatchJob) -> JobRecord:
    try:
        return future.result()
    except Exception as exc:  # the worker itself died (killed, out of memory)
        text = f"the worker running it ended: {type(exc).__name__}: {exc}"
        return JobRecord(name=job.name, out=job.out, status=1, message=" ".join(text.split()))


def summaries_of(folders: list[str]) -> list[JobRecord]:
    """Records from finished run folders (each holding summary.json), for `nurbs report`.

    A folder without one but with run folders inside (a batch's output) stands
    for them all; a folder with neither is a record with status 2.
    """
    import json

    records = []
    for folder in folders:
        path = Path(folder)
        found = (
            [path]
            if (path / "summary.json").is_file()
            else sorted(p for p in path.glob("*") if (p / "summary.json").is_file())
        )
        if not found:
            records.append(
                JobRecord(
                    name=path.name or str(path),
                    out=str(path),
                    status=2,
                    message=f"{path}: no summary.json (expected a folder written by nurbs run)",
                )
            )
        for run in found:
            try:
                doc = json.loads((run / "summary.json").read_text())
            except (OSError, ValueError) as exc:
                message = f"{run / 'summary.json'}: unreadable ({exc})"
                records.append(JobRecord(name=run.name, out=str(run), status=2, message=message))
                continue
            records.append(record_from_summary(str(doc.get("name") or run.name), str(run), doc))
    return records


def batch_table(records: list[JobRecord], width: int = 110) -> str:
    """The batch table as text: name, duration, setpoints, max chord error, binding limit, status."""
    from rich.box import SIMPLE
    from rich.console import Console
    from rich.table import Table

    table = Table(box=SIMPLE, show_edge=False)
    for column, justify in (
        ("name", "left"),
        ("duration (s)", "right"),
        ("setpoints", "right"),
        ("max chord error (um)", "right"),
        ("binding limit", "left"),
        ("status", "left"),
    ):
        table.add_column(column, justify=justify, overflow="fold")
    for r in records:
        table.add_row(
            r.name,
            "-" if r.duration is None else f"{r.duration:.3f}",
            "-" if r.setpoints is None else str(r.setpoints),
            "-" if r.max_chord_error is None else f"{r.max_chord_error * 1e6:.3f}",
            r.binding or "-",
            "ok" if r.status == 0 else f"exit {r.status}",
        )
    console = Console(file=io.StringIO(), width=width, color_system=None, legacy_windows=False)
    console.print(table)
    failed = "".join(f"{r.name}: error: {r.message}\n" for r in records if r.status != 0)
    return console.file.getvalue() + failed
