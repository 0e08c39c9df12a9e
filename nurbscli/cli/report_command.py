"""``nurbs report DIR...``: the batch table from finished run folders' summary.json."""

from __future__ import annotations

import sys
from typing import Annotated

import typer


def report(
    folders: Annotated[
        list[str],
        typer.Argument(
            metavar="DIR...",
            help="Folders written by nurbs run (or folders holding them, as a batch's -o DIR).",
        ),
    ],
) -> None:
    """Print the batch table (name, duration, setpoints, chord error, binding limit, status)
    for finished runs, e.g. after running jobs on a cluster, each into its own folder.

    Example: nurbs report out/*
    """
    from nurbscli.job.batch import batch_table, summaries_of

    records = summaries_of(folders)
    print(batch_table(records), end="", file=sys.stdout)
    worst = max((r.status for r in records), default=0)
    if worst:
        raise SystemExit(worst)
