"""Error types and their exit codes.

Every failure the user can cause or meet is one of these, carrying where it
happened (file, line) and what was expected, so the CLI can print one line:
``error: <file>[:<line>]: <what is wrong> (expected <what>)``.

The core never spells a flag or a job-file key: a message about a value
writes its field as ``{name}`` (``"{jmax} given without {amax}"``) and names
it in ``fields``. The shell that knows where the value came from renders it
(:meth:`NurbsError.labelled`): ``--jmax`` on the command line, ``key 'jmax'``
in a job file, with the key's line.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping


def option_label(field: str) -> str:
    """How the command line spells a field: ``--joint-limits`` for ``joint_limits``."""
    return f"--{field.replace('_', '-')}"


def key_label(field: str) -> str:
    """How a job file spells a field."""
    return f"key '{field}'"


class NurbsError(Exception):
    """Base class: a message, an optional location, an expectation and its fields.

    Parameters
    ----------
    what, expected : str
        May hold ``{field}`` placeholders for the names in ``fields``.
    file, line : where the bad value is, when known.
    fields : tuple of str
        The values the message is about; the first one locates it.
    """

    exit_code = 2

    def __init__(
        self,
        what: str,
        *,
        expected: str | None = None,
        file: str | None = None,
        line: int | str | None = None,
        fields: tuple[str, ...] | str = (),
    ) -> None:
        super().__init__(what)
        self.what = what
        self.expected = expected
        self.file = file
        self.line = line
        self.fields = (fields,) if isinstance(fields, str) else tuple(fields)
        self.label: Callable[[str], str] = option_label

    @property
    def field(self) -> str | None:
        """The value the message is about first, or None."""
        return self.fields[0] if self.fields else None

    def located(self, file: str | None = None, line: int | str | None = None) -> NurbsError:
        """Fill in the location if it is not known yet; returns self."""
        if self.file is None:
            self.file = file
        if self.line is None:
            self.line = line
        return self

    def labelled(
        self,
        label: Callable[[str], str],
        *,
        file: str | None = None,
        lines: Mapping[str, int] | None = None,
    ) -> NurbsError:
        """Render the fields with ``label``; with ``lines``, locate at the field's line."""
        self.label = label
        line = lines.get(self.field) if (lines and self.field is not None) else None
        if file is not None or line is not None:
            self.located(file=file, line=line)
        return self

    def _render(self, text: str) -> str:
        for name in self.fields:
            text = text.replace("{" + name + "}", self.label(name))
        return text

    @property
    def message(self) -> str:
        """The rendered ``what``, without location or expectation."""
        return self._render(self.what)

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = f"{self.file}"
            if self.line is not None:
                where += f":{self.line}"
            where += ": "
        elif self.line is not None:
            where = f"{self.line}: "
        tail = f" (expected {self._render(self.expected)})" if self.expected else ""
        text = " ".join(_shortened(w) for w in f"{self.message}{tail}".split())
        return " ".join(f"{where}{text}".split())


# A word of a message (not its location) longer than this (a 5,000-digit number,
# a 200,000-character cell echoed back) is cut: the line stays one readable line.
MAX_WORD_CHARS = 200


def _shortened(word: str) -> str:
    if len(word) <= MAX_WORD_CHARS:
        return word
    return f"{word[:60]}...({len(word)} characters)"


class InputError(NurbsError, ValueError):
    """Bad input or usage: exit 2."""

    exit_code = 2


class WaypointError(InputError):
    """Bad input about one taught waypoint: ``waypoint N: WHAT`` (exit 2).

    Parameters
    ----------
    waypoint : int or None
        The waypoint's number in the taught file (1-based, file order); the
        shell locates the error at that waypoint's line.
    attribute : str or None
        The waypoint attribute concerned (``"p"``, ``"stop"``, ``"dwell"``,
        ``"feed"``, ``"blend"``, ...); not a field, so a job key of the same
        name (``blend``) is never blamed for it.
    """

    def __init__(
        self,
        what: str,
        *,
        waypoint: int | None = None,
        attribute: str | None = None,
        expected: str | None = None,
        file: str | None = None,
        line: int | str | None = None,
    ) -> None:
        super().__init__(what, expected=expected, file=file, line=line)
        self.waypoint = waypoint
        self.attribute = attribute

    @property
    def message(self) -> str:
        text = self._render(self.what)
        return text if self.waypoint is None else f"waypoint {self.waypoint}: {text}"


class InfeasibleError(NurbsError):
    """A valid job that cannot be done (unreachable, singular, tolerance unmet): exit 1."""

    exit_code = 1


def warn(message: str) -> None:
    """One 'warning: ...' line on stderr: the job goes on."""
    import sys

    print(f"warning: {' '.join(str(message).split())}", file=sys.stderr)
