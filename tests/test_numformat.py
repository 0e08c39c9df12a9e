"""The vectorized CSV number formatter against Python's printf and float parsing."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nurbscli.io import format_table

STYLES = [("roundtrip",), ("fixed", 11), ("sig", 9)]


def parse(blob: bytes) -> list[list[str]]:
    text = blob.decode("ascii")
    assert text.endswith("\n")
    return [line.split(",") for line in text[:-1].split("\n")]


def test_fixed_is_printf_exactly():
    rng = np.random.default_rng(11)
    x = np.concatenate(
        [
            rng.uniform(-400, 400, 50_000),
            rng.normal(size=2000) * 1e-9,
            [0.0, -0.0, 0.5e-11, 1.5e-11, 2.5e-11, -999.99999999999, 99999.999999999995, 1e7],
        ]
    )
    rows = parse(format_table(x[:, None], [("fixed", 11)]))
    assert [r[0] for r in rows] == [f"{v:.11f}" for v in x]


def test_roundtrip_parses_back_bit_exact_and_has_printf_digits():
    rng = np.random.default_rng(12)
    t = np.arange(60_000) * 0.002
    u = np.sort(rng.uniform(0, 1, 60_000))
    u[:6] = [0.0, 1e-12, 3e-7, 2.5e-6, 1e-4, 0.1]
    rows = parse(format_table(np.column_stack([t, u]), [("roundtrip",)] * 2))
    back = np.array([[float(a), float(b)] for a, b in rows])
    assert np.array_equal(back[:, 0], t) and np.array_equal(back[:, 1], u)
    # positional %.17g digits: the same value text as printf wherever printf is positional
    for v, (a, _) in zip(t[:2000], rows[:2000], strict=True):
        assert a == f"{v:.17g}"
    assert rows[0] == ["0", "0"]
    assert rows[5][1] == "0.10000000000000001"


def test_sig_has_nine_significant_digits():
    rng = np.random.default_rng(13)
    x = rng.normal(size=40_000) * 10.0 ** rng.integers(-30, 30, 40_000)
    x[:6] = [0.0, -0.0, 9.9999999996, 9.99999999949, 1e-99, 5e99]
    rows = parse(format_table(x[:, None], [("sig", 9)]))
    got = np.array([float(r[0]) for r in rows])
    rel = np.abs(got - x) / np.maximum(np.abs(x), 1e-300)
    assert rel.max() <= 5e-9 * (1 + 1e-6)
    exact_scale = (np.abs(x) >= 1e-14) & (np.abs(x) < 1e9)  # 10^(8 - e) is an exact double
    same = sum(r[0] == f"{v:.8e}" for r, v, ok in zip(rows, x, exact_scale, strict=True) if ok)
    assert same == exact_scale.sum()
    assert rows[0][0] == "0.00000000e+00" and rows[1][0] == "-0.00000000e+00"
    assert rows[2][0] == "1.00000000e+01"


def test_decimal_ties_are_rounded_as_printf():
    # values with 10 significant digits ending in 5: float scaling alone
    # rounds a third of them the wrong way
    rng = np.random.default_rng(15)
    x = rng.integers(10**9, 10**10, 3000) * 10.0 + 5.0
    x = x * 10.0 ** rng.integers(-12, -4, 3000)
    rows = parse(format_table(np.column_stack([x, x]), [("sig", 9), ("fixed", 11)]))
    assert [r[0] for r in rows] == [f"{v:.8e}" for v in x]
    assert [r[1] for r in rows] == [f"{v:.11f}" for v in x]


def test_fixed_rounding_up_to_a_new_integer_digit():
    # the largest value of the column rounds up to the next power of ten
    for top in (
        9.999999999999996,
        -9.999999999999996,
        99.9999999999996,
        float(np.cumsum([0.1] * 100)[-1]),
    ):
        x = np.array([0.25, top, -1.5])
        rows = parse(format_table(x[:, None], [("fixed", 11)]))
        assert [r[0] for r in rows] == [f"{v:.11f}" for v in x]
    rows = parse(format_table(np.array([[99.6], [3.0]]), [("fixed", 0)]))
    assert [r[0] for r in rows] == ["100", "3"]


def test_rows_it_cannot_render_fall_back_to_printf():
    x = np.array(
        [[0.1, 1.0, 2.0], [math.nan, 1e300, 1e-300], [math.inf, -math.inf, 5e-324], [0.3, 4.0, 5.0]]
    )
    rows = parse(format_table(x, STYLES))
    assert rows[0] == ["0.10000000000000001", "1.00000000000", "2.00000000e+00"]
    assert rows[1] == ["nan", f"{1e300:.11f}", "1.00000000e-300"]
    assert rows[2] == ["inf", "-inf", f"{5e-324:.8e}"]
    assert rows[3] == ["0.29999999999999999", "4.00000000000", "5.00000000e+00"]


def test_many_chunks_and_empty():
    rng = np.random.default_rng(14)
    data = rng.normal(size=(50_000, 3)) * [1.0, 100.0, 1e-3]
    rows = parse(format_table(data, STYLES))
    assert len(rows) == 50_000
    back = np.array([[float(v) for v in r] for r in rows])
    assert np.array_equal(back[:, 0], data[:, 0])
    assert format_table(np.zeros((0, 3)), STYLES) == b""


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, width=64))
def test_any_double(value):
    rows = parse(format_table(np.array([[value] * 3]), STYLES))
    assert float(rows[0][0]) == value
    assert rows[0][1] == f"{value:.11f}"
    assert math.isclose(float(rows[0][2]), value, rel_tol=5.000001e-9, abs_tol=0.0)


def test_the_rows_of_a_long_run_equal_the_table():
    from nurbscli.io import format_rows

    rng = np.random.default_rng(16)
    data = rng.normal(size=(101_001, 3))
    assert b"".join(format_rows(data, STYLES)) == format_table(data, STYLES)


def test_the_writer_never_forks():
    import ast
    from pathlib import Path

    tree = ast.parse(
        (Path(__file__).resolve().parent.parent / "nurbscli/io/setpoint_csv.py").read_text()
    )
    calls = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    assert "fork" not in calls


def test_products_that_are_integers_or_ties_are_rounded_as_printf():
    """Scaled values that land exactly on an integer or a tie (dyadic
    fractions, whole numbers past 2^53 / 10^11) take the exact rounding."""
    rng = np.random.default_rng(13)
    n = 20_000
    x = rng.integers(0, 2**40, n) / 2.0 ** rng.integers(0, 52, n)
    x[: n // 4] = np.round(x[: n // 4] * 1e11) / 1e11
    x[n // 4 : n // 2] = rng.integers(2**40, 2**62, n // 4) / 1e11
    x[:4] = [0.0, 2.5e-11, 0.125, 1 / 1024]
    x[::2] *= -1
    rows = parse(format_table(np.column_stack([x, x]), [("sig", 9), ("fixed", 11)]))
    assert [r[0] for r in rows] == [f"{v:.8e}" for v in x]
    assert [r[1] for r in rows] == [f"{v:.11f}" for v in x]


def test_columns_equal_the_matrix_and_unsigned_zero_drops_the_sign():
    """format_columns (the writer's path, no (N, ncol) matrix) is format_table
    of the stacked columns; with unsigned_zero, of the columns + 0.0 (-0.0 is
    0.0), the rows printf writes included."""
    from nurbscli.io import format_columns

    rng = np.random.default_rng(17)
    data = rng.normal(size=(9000, 5)) * [1.0, 1e3, 1e-3, 1.0, 1.0]
    data[::7, 1:] = -0.0
    data[5] = [math.nan, -0.0, 1.0, -0.0, 2.0]
    styles = [*STYLES, ("fixed", 11), ("sig", 9)]
    columns = [data[:, j] for j in range(5)]
    assert b"".join(format_columns(columns, styles)) == format_table(data, styles)
    unsigned = b"".join(format_columns(columns, styles, unsigned_zero=True))
    assert unsigned == format_table(data + 0.0, styles)
    assert parse(unsigned)[5] == [
        "nan",
        "0.00000000000",
        "1.00000000e+00",
        "0.00000000000",
        "2.00000000e+00",
    ]
