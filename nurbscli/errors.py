"""Error types and their exit codes.

Every failure the user can cause or meet is one of these, carrying where it
happened (file, line or index) and what was expected, so the CLI can print
one line: ``error: <file>[:<line>]: <what is wrong> (<what was expected>)``.
"""

from __future__ import annotations


class NurbsError(Exception):
    """Base class: a message, an optional location and an expectation."""

    exit_code = 2

    def __init__(
        self,
        what: str,
        *,
        expected: str | None = None,
        file: str | None = None,
        line: int | str | None = None,
    ) -> None:
        super().__init__(what)
        self.what = what
        self.expected = expected
        self.file = file
        self.line = line

    def located(self, file: str | None = None, line: int | str | None = None) -> NurbsError:
        """Fill in the location if it is not known yet; returns self."""
        if self.file is None:
            self.file = file
        if self.line is None:
            self.line = line
        return self

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = f"{self.file}"
            if self.line is not None:
                where += f":{self.line}"
            where += ": "
        elif self.line is not None:
            where = f"{self.line}: "
        tail = f" (expected {self.expected})" if self.expected else ""
        return " ".join(f"{where}{self.what}{tail}".split())


class InputError(NurbsError, ValueError):
    """Bad input or usage: exit 2."""

    exit_code = 2


class InfeasibleError(NurbsError):
    """A valid job that cannot be done (unreachable, singular, tolerance unmet): exit 1."""

    exit_code = 1


def warn(message: str) -> None:
    """One 'warning: ...' line on stderr: the job goes on."""
    import sys

    print(f"warning: {' '.join(str(message).split())}", file=sys.stderr)
