"""Exact decimal digits of doubles, with whole-array integer arithmetic.

The primitives of :mod:`nurbscli.io.numformat`: round(|x| 10^k) as an
int64 exactly as printf rounds (ties to even, from the exact product), and
the ASCII digits of int64 arrays through a 4-digit lookup table.
"""

from __future__ import annotations

import numpy as np

P10 = 10.0 ** np.arange(23)  # 10^0..10^22: the powers of ten that are exact doubles
INT_P10 = 10 ** np.arange(19, dtype=np.int64)  # 10^0..10^18: every power an int64 holds
LUT4 = np.array([f"{i:04d}".encode() for i in range(10_000)], dtype="S4").view(np.uint32)
# trailing zeros of each 4-digit word (4 for 0000)
TZ4 = np.array([4] + [len(str(i)) - len(str(i).rstrip("0")) for i in range(1, 10_000)])


def _split(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = 134217729.0 * a  # 2^27 + 1: Dekker's splitter for 53-bit doubles
    hi = c - (c - a)
    return hi, a - hi


def scaled_integer(ax: np.ndarray, scale) -> np.ndarray:
    """round(ax * scale) as int64, exactly (ties to even, as printf), for exact double scales.

    The product p rounds to r = rint(p) unless it is an integer (other than
    0) or exactly halfway: rounding to doubles is monotone, so the exact
    product lies on p's side of every half-integer, which are doubles where
    p is not an integer. Only those few points take the two-product
    (:func:`scaled_integer_exact`).
    """
    p = ax * scale
    r = np.rint(p)
    half = p - r  # exact
    m = r.astype(np.int64)
    hard = np.flatnonzero(((half == 0) & (p != 0)) | (np.abs(half) == 0.5))
    if hard.size:
        s = scale[hard] if np.ndim(scale) else scale
        m[hard] = scaled_integer_exact(ax[hard], s)
    return m


def scaled_integer_exact(ax: np.ndarray, scale) -> np.ndarray:
    """:func:`scaled_integer` at any point, from the exact product.

    The product is p + err exactly (two-product). Where p is not an integer
    (p < 2^52, so |err| < 1/4) it rounds to r = rint(p), except that exactly
    halfway the sign of err decides. Where p is an integer, err may exceed
    one unit (p > 2^53): r + err is rounded from err's floor and fraction.
    """
    p = ax * scale
    a_hi, a_lo = _split(ax)
    s_hi, s_lo = _split(scale)
    err = ((a_hi * s_hi - p) + a_hi * s_lo + a_lo * s_hi) + a_lo * s_lo
    r = np.rint(p)
    half = p - r  # exact
    m = r.astype(np.int64)
    halfway = np.where(half == 0.5, err > 0, 0) - np.where(half == -0.5, err < 0, 0)
    whole = np.floor(err)
    frac = err - whole  # in [0, 1] (1 only by rounding, which rounds up to the same value)
    base = m + whole.astype(np.int64)
    up = (frac > 0.5) | ((frac == 0.5) & (base & 1 == 1))
    return np.where(half == 0, base + up, m + halfway)


def ascii_digits(m: np.ndarray, width: int) -> np.ndarray:
    """ASCII decimal digits of m >= 0, most significant first, (N, width) uint8 (zero-padded)."""
    words = -(-width // 4)
    out = np.empty((len(m), words), dtype=np.uint32)
    x = m
    for w in range(words - 1, -1, -1):
        q = x // 10_000
        out[:, w] = LUT4[x - q * 10_000]
        x = q
    return out.view(np.uint8).reshape(len(m), 4 * words)[:, 4 * words - width :]


def trailing_zeros(m: np.ndarray, limit: int) -> np.ndarray:
    """Trailing decimal zeros of m > 0, at most `limit`, (N,) (limit for m = 0)."""
    out = np.zeros(len(m), dtype=np.int64)
    x = m
    live = np.ones(len(m), dtype=bool)
    for _ in range(-(-limit // 4)):
        q = x // 10_000
        word = x - q * 10_000
        out += np.where(live, TZ4[word], 0)
        live &= word == 0
        x = q
    return np.minimum(out, limit)
