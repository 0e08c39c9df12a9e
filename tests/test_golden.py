"""The golden corpus (tests/golden/corpus.py): today's behaviour, command by command."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent / "golden"
sys.path.insert(0, str(HERE))

from harness import GOLDEN, compare, run_corpus  # noqa: E402


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    return run_corpus(tmp_path_factory.mktemp("golden"))


def test_the_corpus_matches_its_golden(records):
    expected = json.loads(GOLDEN.read_text())
    problems = compare(expected, json.loads(json.dumps(records)))
    assert not problems, "golden outputs changed:\n" + "\n".join(problems[:40])


def test_the_corpus_covers_every_shipped_job_and_robot():
    from corpus import CASES

    argv = " ".join(" ".join(c.argv) for c in CASES)
    root = HERE.parent.parent
    for job in (root / "configs/jobs").glob("*.yaml"):
        assert f"configs/jobs/{job.name}" in argv
    for robot in (root / "configs/robots").glob("*.yaml"):
        assert f"configs/robots/{robot.name}" in argv
