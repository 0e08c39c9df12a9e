"""``nurbs run JOB JOB ...``: the jobs side by side, progress, and the batch table."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from nurbscli.errors import InputError


def run_several(jobs: list[str], output, overrides: dict, plots: dict, workers, quiet: bool):
    """Run several jobs into ``output``/<name>/ (default out/); exit with the largest status."""
    from nurbscli.job.batch import RunOptions, batch_table, run_batch

    batch = plan_batch(jobs, output, overrides)
    count = workers if workers is not None else (os.cpu_count() or 1)
    if count < 1:
        raise InputError(f"{{jobs}} {count}", expected="at least 1 job at once", fields="jobs")
    options = RunOptions(overrides=overrides, **plots)
    with _Progress(len(batch), quiet) as progress:
        records = run_batch(batch, options, count, progress.done)
    if not quiet:
        print(batch_table(records), end="", file=sys.stderr)
    worst = max(r.status for r in records)
    if worst:
        raise SystemExit(worst)


def plan_batch(jobs: list[str], output, overrides: dict):
    """The batch's jobs with their names and folders; duplicate names are refused before any work."""
    from nurbscli.io.job_file import load_job_or_waypoints
    from nurbscli.io.run_folder import check_run_folder
    from nurbscli.job.batch import BatchJob

    if overrides.get("name") is not None:
        raise InputError(
            "{name} with several jobs", expected="one job, or each job's own name", fields="name"
        )
    base = Path(output if output is not None else "out")
    batch, seen = [], {}
    for path in jobs:
        try:
            name = load_job_or_waypoints(path).name
        except InputError:  # a bad job fails on its own, in the batch, by its file's name
            name = Path(path).stem
        if name in seen:
            raise InputError(
                f"{seen[name]} and {path} are both named {name!r}",
                expected="distinct job names: each job goes to DIR/<name>/",
            )
        seen[name] = path
        batch.append(BatchJob(path=path, name=name, out=str(base / name)))
    for job in batch:
        check_run_folder(job.out)
    return batch


class _Progress:
    """A rich progress bar on a terminal; one line per finished job otherwise; silent with --quiet."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.quiet, self.count, self.bar = total, quiet, 0, None

    def __enter__(self):
        if not self.quiet and sys.stderr.isatty():
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

            self.bar = Progress(
                TextColumn("jobs"), BarColumn(), MofNCompleteColumn(), transient=True
            )
            self.bar.__enter__()
            self.task = self.bar.add_task("jobs", total=self.total)
        return self

    def done(self, record) -> None:
        self.count += 1
        if self.quiet:
            return
        text = record.warnings + (record.line if record.status == 0 else f"error: {record.message}")
        if self.bar is not None:
            self.bar.console.print(text.rstrip(), markup=False, highlight=False)
            self.bar.advance(self.task)
        else:
            print(f"{text.rstrip()} [{self.count}/{self.total}]", file=sys.stderr, flush=True)

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)
