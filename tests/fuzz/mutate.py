"""Mutations of a file's bytes: each takes the input and a seeded ``random.Random``.

Text mutations work on lines and number tokens (a number replaced by a huge,
tiny, non-finite or malformed one, a cell made 200,000 characters long, a
YAML value replaced by one of the wrong type); byte mutations flip, cut and
splice. Every mutation is a pure function of (data, rng): the corpus is the
same on every machine.
"""

from __future__ import annotations

import random
import re

NUMBER = re.compile(rb"(?<![\w.])-?\d+(\.\d+)?([eE][-+]?\d+)?")
VALUE = re.compile(rb"^(\s*-?\s*[A-Za-z_]\w*:)\s*(\S.*)$")

NUMBERS = [
    b"1e300",
    b"-1e300",
    b"1e308",
    b"1e-300",
    b"5e-324",
    b"0",
    b"-0.0",
    b"1e15",
    b"-1",
    b"1e400",
    b"-1e400",
    b".nan",
    b"nan",
    b"NaN",
    b"inf",
    b".inf",
    b"-.inf",
    b"1" + b"0" * 400,  # 10^400: overflows a float
    b"9" * 5000,  # over Python's 4,300-digit int conversion limit
    b"0x1F",
    b"1_000",
    b"1e",
    b"--1",
    b"1.2.3",
    b"1e-12",
    b"12345678901234567890",
    b"''",
    b"~",
    b"true",
]
WRONG_TYPES = [
    b"[1, 2]",
    b"[[1, 2, 3]]",
    b"{a: 1}",
    b"'text'",
    b"true",
    b"null",
    b"~",
    b"[]",
    b"{}",
    b"[.nan, .inf, -.inf]",
    b"[1e300, 1e300, 1e300]",
    b"!!binary aGVsbG8=",
    b"2001-12-14",
    b"*undefined_alias",
    b"&a [*a]",
    b"|\n  text",
    b"-1e-300",
]
UNICODE = [
    "é".encode(),
    "\u202e".encode(),
    "\u00a0".encode(),
    "😀".encode(),
    "\ufeff".encode(),
    b"\x00",
    b"\xff\xfe",
    b"\xc3",
    b"\r",
    b"\t",
    b"\x1b[31m",
    "ｘ".encode(),
    "٣".encode(),  # an Arabic-Indic digit: int() and float() accept it
]


def _lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def flip_bytes(data: bytes, rng: random.Random) -> bytes:
    out = bytearray(data)
    for _ in range(rng.choice([1, 1, 2, 4, 16])):
        if out:
            i = rng.randrange(len(out))
            out[i] ^= 1 << rng.randrange(8)
    return bytes(out)


def truncate(data: bytes, rng: random.Random) -> bytes:
    return data[: rng.randrange(len(data) + 1)]


def delete_line(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    for _ in range(rng.choice([1, 1, 3])):
        if lines:
            del lines[rng.randrange(len(lines))]
    return b"\n".join(lines)


def duplicate_line(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    i = rng.randrange(len(lines))
    lines[i:i] = [lines[i]] * rng.choice([1, 1, 5, 100])
    return b"\n".join(lines)


def swap_lines(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    lines[i], lines[j] = lines[j], lines[i]
    return b"\n".join(lines)


def replace_number(data: bytes, rng: random.Random) -> bytes:
    matches = list(NUMBER.finditer(data))
    if not matches:
        return flip_bytes(data, rng)
    out = data
    for m in sorted(
        rng.sample(matches, min(len(matches), rng.choice([1, 1, 2, 5]))), key=lambda m: -m.start()
    ):
        out = out[: m.start()] + rng.choice(NUMBERS) + out[m.end() :]
    return out


def scale_numbers(data: bytes, rng: random.Random) -> bytes:
    """Every number times one factor: a whole file of huge or tiny values."""
    factor = rng.choice([1e-300, 1e-12, 1e6, 1e12, 1e150, 1e300, -1.0, 0.0])

    def scaled(m: re.Match) -> bytes:
        try:
            return repr(float(m.group()) * factor).encode()
        except (ValueError, OverflowError):
            return m.group()

    return NUMBER.sub(scaled, data)


def long_cell(data: bytes, rng: random.Random) -> bytes:
    i = rng.randrange(len(data) + 1)
    filler = rng.choice([b"1", b"x", b" ", b"[", b"-"]) * rng.choice([140_000, 200_000])
    return data[:i] + filler + data[i:]


def wrong_type(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    # (a line made long by long_cell is skipped: the pattern would backtrack on it)
    spots = [i for i, line in enumerate(lines) if len(line) < 1000 and VALUE.match(line)]
    if not spots:
        return replace_number(data, rng)
    i = rng.choice(spots)
    lines[i] = VALUE.match(lines[i]).group(1) + b" " + rng.choice(WRONG_TYPES)
    return b"\n".join(lines)


def missing_key(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    spots = [i for i, line in enumerate(lines) if re.match(rb"^[A-Za-z_]\w{0,80}:", line)]
    if not spots:
        return delete_line(data, rng)
    i = rng.choice(spots)
    j = i + 1
    while j < len(lines) and lines[j][:1] in (b" ", b"-", b"\t"):
        j += 1  # the key's block too
    del lines[i:j]
    return b"\n".join(lines)


def insert_unicode(data: bytes, rng: random.Random) -> bytes:
    i = rng.randrange(len(data) + 1)
    return data[:i] + rng.choice(UNICODE) * rng.choice([1, 3]) + data[i:]


def binary(data: bytes, rng: random.Random) -> bytes:
    junk = bytes(rng.randrange(256) for _ in range(rng.choice([1, 16, 512])))
    where = rng.choice(["all", "prefix", "middle"])
    if where == "all":
        return junk
    if where == "prefix":
        return junk + data
    i = rng.randrange(len(data) + 1)
    return data[:i] + junk + data[i:]


def splice_text(data: bytes, rng: random.Random) -> bytes:
    """A line of another kind of content: a YAML flow, a CSV row, a comment, CRLF."""
    lines = _lines(data)
    i = rng.randrange(len(lines) + 1)
    extra = rng.choice(
        [
            b"x,y,z",
            b"1,2",
            b"1,2,3,4,5",
            b"[1, 2, 3]",
            b"- [1, 2]",
            b"{",
            b"]",
            b"'",
            b'"',
            b"# format: nurbs-waypoints/2",
            b"format: nurbs-waypoints/2",
            b"points:",
            b"  -",
            b"units: km",
            b"units: parsec",
            b"\r",
            b"...",
            b"---",
            b"? a",
            b"%YAML 1.1",
        ]
    )
    lines.insert(i, extra)
    return b"\n".join(lines)


MUTATIONS = {
    "flip": flip_bytes,
    "truncate": truncate,
    "delete_line": delete_line,
    "duplicate_line": duplicate_line,
    "swap_lines": swap_lines,
    "number": replace_number,
    "scale": scale_numbers,
    "long_cell": long_cell,
    "wrong_type": wrong_type,
    "missing_key": missing_key,
    "unicode": insert_unicode,
    "binary": binary,
    "splice": splice_text,
}
# how often each is drawn: the numbers and types most, since they reach deepest
WEIGHTS = {
    "flip": 2,
    "truncate": 1,
    "delete_line": 2,
    "duplicate_line": 1,
    "swap_lines": 1,
    "number": 6,
    "scale": 2,
    "long_cell": 1,
    "wrong_type": 4,
    "missing_key": 2,
    "unicode": 1,
    "binary": 1,
    "splice": 2,
}


def mutate(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    """One to three mutations of ``data``; returns their names and the result."""
    names = rng.choices(
        list(WEIGHTS), weights=list(WEIGHTS.values()), k=rng.choice([1, 1, 1, 2, 3])
    )
    for name in names:
        data = MUTATIONS[name](data, rng) if data else binary(data, rng)
    return "+".join(names), data
