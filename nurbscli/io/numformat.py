"""Vectorized decimal formatting of float columns into CSV bytes.

Python's ``%`` costs about 0.5 us a number, and a long setpoint file has
millions of them. Here every column is turned into exact decimal digits
with whole-array integer arithmetic and a 4-digit lookup table (the columns
of one style together, as one flat array), each value right-aligned in its
field with NUL before it; the fields are laid out row by row in a character
matrix and the NULs dropped from its bytes in one pass.

Three styles, each exact where it claims to be:

* ``("fixed", d)``, d <= 18: ``%.{d}f``. |x| * 10^d is formed exactly
  (Dekker's two-product; 10^d is an exact double) and rounded to the
  nearest integer, ties to even, so the digits are printf's.
* ``("sig", n)``, 2 <= n <= 18: n significant digits in scientific notation,
  e.g. ``1.50000000e-03`` (``%.{n-1}e``), one fixed width; printf's digits
  where the scale 10^k it needs is exact (0 <= k <= 22), and otherwise
  within one unit in the last digit.
* ``("roundtrip",)``: 17 significant digits in positional notation with the
  trailing zeros dropped (``%.17g``'s digits), which parse back to the same
  double.

A row holding a value its style cannot render this way is formatted by
Python's printf instead, whole: non-finite values; fixed values with
|x| * 10^d >= 2^62; sig values with a decimal exponent beyond +-99
(subnormals among them); round-trip values below 1e-6 or from 1e17 up.
"""

from __future__ import annotations

import numpy as np

from nurbscli.io.exact_decimal import (
    INT_P10,
    P10,
    ascii_digits,
    scaled_integer,
    trailing_zeros,
)

# Rows formatted at once: a style's temporaries (the 17 sig columns of a
# setpoint chunk, 0.56 MB each) stay in cache; 16384 rows were ~20 % slower.
_CHUNK_ROWS = 4096
_PRINTF = {"fixed": "%.{}f", "sig": "%.{}e", "roundtrip": "%.17g"}
_ROUNDTRIP_DIGITS = 17
_ROUNDTRIP_MIN_EXP = -6  # 10^(16 - e) must stay an exact double (<= 1e22)
_INT64_SAFE = 2.0**62


def _max_exponent(ax: np.ndarray) -> int:
    top = float(ax.max()) if len(ax) else 0.0
    return int(np.floor(np.log10(top))) + 1 if top > 0 else 0


# Each style is a pair (width(x), render(x, out) -> bad rows): width is the
# column's character budget, from its extremes only, and render writes each
# value's text right-aligned into its row of ``out`` (N, width) uint8, the
# places before it NUL (dropped when the rows are joined). A wider budget
# than a column's own changes no text, so columns of one style are rendered
# together, as one flat array.

_NUL = 0  # the byte of a place a value does not fill (never in a CSV's text)


def _fixed_width(x: np.ndarray, decimals: int) -> int:
    # sign, integer digits, a spare one (9.9999999999999964 rounds up to
    # 10.000...), point, decimals; values printf will write do not count
    ax = np.abs(x[np.isfinite(x)])
    ax = ax[ax < _INT64_SAFE / P10[decimals]]
    return 1 + max(_max_exponent(ax), 1) + 1 + 1 + decimals


def _fixed(x: np.ndarray, decimals: int, out: np.ndarray) -> np.ndarray:
    width_int = out.shape[1] - 2 - decimals
    ax = np.abs(x)
    with np.errstate(over="ignore", invalid="ignore"):
        bad = ~np.isfinite(x) | (ax * P10[decimals] >= _INT64_SAFE)
    m = scaled_integer(np.where(bad, 0.0, ax), P10[decimals])
    places = width_int + decimals
    if places < len(INT_P10):  # (m < 2^62 < 10^19 always fits 19 places)
        bad |= m >= INT_P10[places]
    digits = ascii_digits(m, places)
    out[:, 0] = np.signbit(x).view(np.uint8) * np.uint8(ord("-"))
    out[:, 1 : 1 + width_int] = digits[:, :width_int]
    out[:, 1 + width_int] = ord(".") if decimals else _NUL  # (%.0f has no point)
    out[:, 2 + width_int :] = digits[:, width_int:]
    # the integer part's leading zeros (all but its units place) are dropped
    lead = out[:, 1:width_int]
    if lead.shape[1]:
        lead *= np.logical_or.accumulate(lead != ord("0"), axis=1)
    return bad


def _exponent_of(ax: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        e = np.floor(np.log10(np.where(ax > 0, ax, 1.0)))
    return e.astype(np.int64)


def _scale_to_digits(ax: np.ndarray, e: np.ndarray, digits: int) -> tuple[np.ndarray, np.ndarray]:
    """(round(ax * 10^k), exact) with k = digits - 1 - e."""
    k = digits - 1 - e
    exact = (k >= 0) & (k <= 22)
    with np.errstate(invalid="ignore", over="ignore"):
        m = scaled_integer(ax, P10[np.clip(k, 0, 22)])
        far = np.flatnonzero(~exact)
        if far.size:  # two inexact scalings, off by ~1e-16 relative
            kf = k[far]
            half = kf // 2
            approx = ax[far] * 10.0 ** half.astype(float) * 10.0 ** (kf - half).astype(float)
            m[far] = np.rint(np.clip(approx, 0.0, 1e18)).astype(np.int64)
    return m, exact


def _significand(
    ax: np.ndarray, digits: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(m, e, exact, ok): ax ~ m * 10^(e - digits + 1), 10^(digits-1) <= m < 10^digits where ok."""
    e = _exponent_of(ax)
    m, exact = _scale_to_digits(ax, e, digits)
    positive = ax > 0
    # log10 can be one off near powers of ten, and rounding can carry into a new digit
    off = np.flatnonzero(positive & ((m < INT_P10[digits - 1]) | (m >= INT_P10[digits])))
    for _ in range(2):
        if off.size == 0:
            break
        mo = m[off]
        e[off] += (mo >= INT_P10[digits]).astype(np.int64) - (mo < INT_P10[digits - 1])
        m[off], exact[off] = _scale_to_digits(ax[off], e[off], digits)
        mo = m[off]
        off = off[(mo < INT_P10[digits - 1]) | (mo >= INT_P10[digits])]
    ok = np.ones(len(ax), dtype=bool)
    ok[off] = False
    return np.where(positive, m, 0), e, exact, ok


def _sig_width(x: np.ndarray, digits: int) -> int:
    # sign, digit, point, digits - 1, 'e', exponent sign, 2 exponent digits
    return digits + 6


_EXPONENT = np.array(  # "e+00".."e+99", then "e-00".."e-99" (exponent e at 100 * (e < 0) + |e|)
    [f"e{sign}{k:02d}".encode() for sign in "+-" for k in range(100)], dtype="S4"
).view(np.uint32)


def _sig(x: np.ndarray, digits: int, out: np.ndarray) -> np.ndarray:
    ax = np.abs(x)
    bad = ~np.isfinite(x)
    m, e, _, ok = _significand(np.where(bad, 0.0, ax), digits)
    e[m == 0] = 0
    bad |= ~ok | (np.abs(e) > 99)
    m[bad] = 0
    e[bad] = 0
    ds = ascii_digits(m, digits)
    tail = 2 + digits
    out[:, 0] = np.signbit(x).view(np.uint8) * np.uint8(ord("-"))
    out[:, 1] = ds[:, 0]
    out[:, 2] = ord(".")
    out[:, 3:tail] = ds[:, 1:]
    out[:, tail:] = _EXPONENT[np.where(e < 0, 100 - e, e)].view(np.uint8).reshape(len(x), 4)
    return bad


def _roundtrip_width(x: np.ndarray) -> int:
    d = _ROUNDTRIP_DIGITS
    ax = np.abs(x[np.isfinite(x)])
    ax = ax[ax > 0]
    if not ax.size:
        return 3
    e_top = min(_max_exponent(ax), d)
    e_low = max(int(np.floor(np.log10(ax.min()))), _ROUNDTRIP_MIN_EXP)
    # sign, integer digits, point, fraction digits down to the smallest value's 17th
    return 1 + max(e_top, 1) + 1 + max(d - 1 - e_low, 0)


def _roundtrip(x: np.ndarray, chars: np.ndarray) -> np.ndarray:
    d = _ROUNDTRIP_DIGITS
    mask = np.empty(chars.shape, dtype=bool)
    ax = np.abs(x)
    bad = ~np.isfinite(x)
    m, e, exact, ok = _significand(np.where(bad, 0.0, ax), d)
    zero = m == 0
    bad |= ~zero & (~exact | ~ok | (e < _ROUNDTRIP_MIN_EXP) | (e >= d))
    e = np.where(zero | bad, 0, e)
    m = np.where(bad, 0, m)
    ds = ascii_digits(m, d)
    # digits after the point, trailing zeros dropped
    keep = np.where(zero, 0, np.maximum(d - 1 - e - trailing_zeros(m, d), 0))
    width = chars.shape[1]
    width_int = max(1, min(int(e.max(initial=0)) + 1, width - 2))
    width_frac = width - 2 - width_int
    bad |= (e + 1 > width_int) | (keep > width_frac)
    chars[:, 0] = ord("-")
    chars[:, 1 : width - 1] = ord("0")
    point = 1 + width_int
    chars[:, point] = ord(".")
    # digit j of m has place 10^(e - j); place p >= 0 sits at column
    # point - 1 - p and p < 0 at point - p. Rows sharing e (nearly all of a
    # chunk: t and u change slowly) are one block copy each.
    uniform = len(e) > 0 and e.min() == e.max()
    for ev in [e[0]] if uniform else np.unique(e):
        rows = slice(None) if uniform else np.flatnonzero(e == ev)
        ev = int(ev)
        if ev >= 0:
            n_head = min(ev + 1, width_int)
            chars[rows, point - n_head : point] = ds[rows, ev + 1 - n_head : ev + 1]
            tail = min(d - ev - 1, width_frac)
            chars[rows, point + 1 : point + 1 + tail] = ds[rows, ev + 1 : ev + 1 + tail]
        else:
            tail = min(d, width_frac + ev + 1)
            if tail > 0:
                chars[rows, point - ev : point - ev + tail] = ds[rows, :tail]
    mask[:, 0] = np.signbit(x)
    mask[:, 1:point] = np.arange(width_int - 1, -1, -1)[None, :] <= np.maximum(e, 0)[:, None]
    mask[:, point] = keep > 0
    mask[:, point + 1 :] = np.arange(1, width_frac + 1)[None, :] <= keep[:, None]
    chars *= mask
    return bad


_STYLES = {
    "fixed": (_fixed_width, _fixed),
    "sig": (_sig_width, _sig),
    "roundtrip": (_roundtrip_width, _roundtrip),
}


def printf_format(style: tuple) -> str:
    """The printf format of a style, as used for the rows formatted by Python."""
    kind, *args = style
    if kind == "sig":
        args = [args[0] - 1]
    return _PRINTF[kind].format(*args)


def _groups(styles: list[tuple]) -> dict[tuple, list[int]]:
    """The columns of each fixed and sig style (rendered together), and each round-trip one alone."""
    groups: dict[tuple, list[int]] = {}
    for j, style in enumerate(styles):
        groups.setdefault(style if style[0] != "roundtrip" else (*style, j), []).append(j)
    return groups


def _render_group(columns: list, style: tuple, cols: list[int], unsigned_zero: bool):
    """(text (k, N, width + 1) uint8 of the k columns ``cols``, each field
    followed by a ',', bad rows (N,)): the columns one after another in one
    flat array (contiguous copies), rendered at once."""
    kind, *args = style
    width_of, render = _STYLES[kind]
    if kind == "roundtrip":
        args = []  # (the column's index, kept only to keep it apart)
    x = np.concatenate([columns[j] for j in cols])
    if unsigned_zero:
        x += 0.0  # -0.0 (a joint at rest) becomes 0.0, which prints without a sign
    width = width_of(x, *args)
    k, n = len(cols), len(columns[cols[0]])
    text = np.empty((k, n, width + 1), dtype=np.uint8)
    text[:, :, width] = ord(",")
    bad = render(x, *args, text[:, :, :width].reshape(k * n, width))
    return text, bad.reshape(k, n).any(axis=0)


def _format_chunk(columns: list, styles: list[tuple], row_format: str, unsigned_zero: bool):
    n = len(columns[0]) if columns else 0
    rendered = {}  # column -> (its group's text, its place in the group)
    bad = np.zeros(n, dtype=bool)
    for style, cols in _groups(styles).items():
        text, group_bad = _render_group(columns, style, cols, unsigned_zero)
        bad |= group_bad
        rendered.update({j: (text, i) for i, j in enumerate(cols)})
    total = sum(rendered[j][0].shape[2] for j in range(len(styles)))
    chars = np.empty((n, total), dtype=np.uint8)
    at = 0
    for j in range(len(styles)):
        text, i = rendered[j]
        chars[:, at : at + text.shape[2]] = text[i]
        at += text.shape[2]
    chars[:, -1] = ord("\n")
    blob = chars.tobytes().replace(b"\0", b"")
    if not bad.any():
        return blob
    # rows the vectorized styles cannot render exactly: Python's printf
    ends = np.cumsum(np.count_nonzero(chars, axis=1))
    pieces, at = [], 0
    for i in np.flatnonzero(bad):
        start = int(ends[i - 1]) if i else 0
        row = tuple(float(c[i]) + 0.0 if unsigned_zero else float(c[i]) for c in columns)
        pieces += [blob[at:start], (row_format % row).encode()]
        at = int(ends[i])
    pieces.append(blob[at:])
    return b"".join(pieces)


def format_table(data: np.ndarray, styles: list[tuple]) -> bytes:
    """Rows of `data` (N, ncol) as CSV bytes: fields joined by ',', each row ending in '\\n'.

    Parameters
    ----------
    data : (N, ncol) float array
    styles : list of tuples, one per column
        ``("fixed", decimals)``, ``("sig", digits)`` or ``("roundtrip",)``.
    """
    return b"".join(format_pieces(data, styles))


def format_pieces(data: np.ndarray, styles: list[tuple]) -> list[bytes]:
    """:func:`format_table` as consecutive pieces, so that a long table can be
    written out without joining it into one more copy."""
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[1] != len(styles):
        raise ValueError(f"data of shape {data.shape} for {len(styles)} styles")
    return format_columns(list(data.T), styles)


def format_columns(columns: list, styles: list[tuple], *, unsigned_zero: bool = False):
    """:func:`format_pieces` of the columns (N,) each, as they are (no (N, ncol)
    matrix is built); ``unsigned_zero``: -0.0 is written as 0.0.

    Returns
    -------
    list of bytes, the rows in consecutive pieces
    """
    columns = [np.asarray(c, dtype=float) for c in columns]
    if len(columns) != len(styles) or any(c.shape != columns[0].shape for c in columns):
        raise ValueError(f"{len(columns)} columns of unequal lengths for {len(styles)} styles")
    for kind, *args in styles:
        if kind == "fixed" and not 0 <= args[0] <= 18 or kind == "sig" and not 2 <= args[0] <= 18:
            raise ValueError(f"style {(kind, *args)} is outside the supported range")
    row_format = ",".join(printf_format(s) for s in styles) + "\n"
    n = len(columns[0]) if columns else 0
    return [
        _format_chunk(
            [c[lo : lo + _CHUNK_ROWS] for c in columns], styles, row_format, unsigned_zero
        )
        for lo in range(0, n, _CHUNK_ROWS)
    ]
