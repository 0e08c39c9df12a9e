"""The fuzz corpus (issue 15, item 7): seeded mutations of every input, each run in-process.

Every case keeps the rules of :mod:`fuzz.runner` (exit 0/1/2, no internal
error, one ``error:`` line and nothing left behind on failure, a clean stderr
on success). ``make test`` runs every ``SUBSET_STRIDE``-th case of the corpus
and the named cases; ``make fuzz`` (``pytest --fuzz-all``) runs all of them.
"""

from __future__ import annotations

import pytest
from fuzz.corpus import N_CASES, SUBSET_STRIDE, base_files, case
from fuzz.named import NAMED
from fuzz.runner import run_case, run_cli


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    return base_files(tmp_path_factory.mktemp("seeds"), lambda argv: run_cli(argv)[:3])


def _marks(i: int):
    return () if i % SUBSET_STRIDE == 0 else (pytest.mark.fuzz_all,)


@pytest.mark.parametrize("i", [pytest.param(i, marks=_marks(i), id=str(i)) for i in range(N_CASES)])
def test_a_mutated_input_is_a_clean_exit(seeds, tmp_path, i):
    c = case(i, seeds)
    code, err, problems = run_case(c, tmp_path / "case")
    assert not problems, f"{c.name}: exit {code}: {problems}\n{err[:2000]}"


@pytest.mark.parametrize("build, code, needle", [pytest.param(*n[1:], id=n[0]) for n in NAMED])
def test_the_named_cases(seeds, tmp_path, build, code, needle):
    c = build(seeds)
    got, err, problems = run_case(c, tmp_path / "case")
    assert not problems, f"exit {got}: {problems}\n{err[:2000]}"
    assert got == code, err
    if needle:
        assert needle in err.splitlines()[-1], err
