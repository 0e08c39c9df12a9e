"""Issue 18: a long run's plots from its rows chunk by chunk, never the run joined.

A run past the joining threshold (lowered here, so a small run stands for
a long one) is reduced to the rows its figures draw; every decimated line
must be the line the joined run draws (same bins, the same extremes at the
same rows: a one-row spike survives), and the counts in the labels stay
the run's.
"""

from __future__ import annotations

import numpy as np
import pytest
from stream_helpers import Stream

from nurbscli.plan import Setpoints
from nurbscli.plotting import FIGSIZE, build_figures, decimate_minmax, plot_rows

N, APPROACH, PERIOD = 60_000, 700, 0.002  # rows, approach rows, [s]


def _run(rng) -> Setpoints:
    """A wavy run with an orientation turning past 180 deg, 3 joints and spikes."""
    t = np.arange(N) * PERIOD
    s = np.cumsum(np.abs(np.sin(t)) * 1e-4 + 1e-6)
    yaw = np.linspace(0.0, 3 * np.pi, N)  # wraps: the unwrap crosses chunks
    quat = np.column_stack([np.cos(yaw / 2), np.zeros(N), np.zeros(N), np.sin(yaw / 2)])
    jerk = rng.standard_normal(N)
    jerk[12_345] = -1e4  # one row, far below everything else
    chord = np.abs(rng.standard_normal(N)) * 1e-7
    chord[54_321] = 7e-6
    q = np.column_stack([np.sin(t * k) for k in (1.0, 2.0, 3.0)]) + rng.normal(0, 1e-3, (N, 3))
    return Setpoints(
        t=t, u=s / s[-1], s=s, xyz=np.column_stack([s, np.sin(s), np.cos(s)]),
        feed=np.abs(np.sin(t)), accel=np.cos(t), accel_normal=np.sin(t) ** 2, jerk=jerk,
        chord_error=chord, quat=quat, omega=np.full(N, 0.2), q=q, dq=np.cos(q), ddq=-q,
        joint_names=("a", "b", "c"), joint_units=("rad", "rad", "m"),
    )  # fmt: skip


META = {"name": "long", "approach_rows": APPROACH, "tol": 2e-6, "vmax": 1.0}


@pytest.fixture(scope="module")
def figures():
    rng = np.random.default_rng(1804)
    sp = _run(rng)
    cuts = sorted(int(c) for c in rng.choice(np.arange(1, N), 25, replace=False))
    whole = build_figures(sp, META)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("nurbscli.plotting.reduce.WHOLE_ROWS", 10_000)
        reduced = build_figures(Stream(sp, cuts), META)
    return sp, whole, reduced


def _lines(fig):
    return [ln for ax in fig.axes for ln in ax.get_lines()]


@pytest.mark.parametrize(
    "name", ["chord_error", "feedrate", "orientation", "joints", "joint_velocity"]
)
def test_a_long_runs_reduced_rows_draw_the_joined_runs_lines(figures, name):
    _, whole, reduced = figures
    a, b = _lines(whole[name]), _lines(reduced[name])
    assert [ln.get_label() for ln in b] == [ln.get_label() for ln in a]
    drawn = 0
    for la, lb in zip(a, b, strict=True):
        xa, ya = np.asarray(la.get_xdata(), float), np.asarray(la.get_ydata(), float)
        if len(xa) > 2:  # a series, not a limit line (their spans are the data's)
            np.testing.assert_array_equal(lb.get_xdata(), xa, err_msg=la.get_label())
            np.testing.assert_allclose(lb.get_ydata(), ya, rtol=0, atol=1e-9)
            drawn += 1
            assert len(xa) <= 2 * FIGSIZE[0] * 100 + 2  # decimated
    assert drawn >= 1


def test_the_reduced_rows_keep_the_spikes_and_the_counts(figures):
    sp, _, reduced = figures
    (jerk,) = [ln for ln in _lines(reduced["feedrate"]) if "jerk" in ln.get_label()]
    assert jerk.get_ydata().min() == -1e4
    assert jerk.get_xdata()[np.argmin(jerk.get_ydata())] == sp.t[12_345]
    err = _lines(reduced["chord_error"])[0]
    assert err.get_ydata().max() == pytest.approx(7.0)  # [um]
    assert f"({N} setpoints)" in reduced["feedrate"]._suptitle.get_text()
    labels = [ln.get_label() for ln in _lines(reduced["path"])]
    assert f"approach (joint space, {APPROACH} setpoints)" in labels
    assert f"interpolated path ({N - APPROACH} setpoints)" in labels


def test_decimating_the_joined_run_keeps_each_columns_extremes_exactly():
    rng = np.random.default_rng(1805)
    y = rng.standard_normal(N)
    x = np.arange(N) * PERIOD
    xd, yd = decimate_minmax(x, y, 1100)
    assert len(xd) <= 2202 and yd.min() == y.min() and yd.max() == y.max()
    assert xd[np.argmax(yd)] == x[np.argmax(y)]


def test_the_plot_rows_are_a_few_of_the_runs_with_the_approachs_end():
    rng = np.random.default_rng(1806)
    sp = _run(rng)
    cols, meta = plot_rows(Stream(sp, [1, 9_999, 30_000]), META, 1100)
    n = len(cols["t"])
    assert 20_000 < n < N / 2 and np.all(np.diff(cols["t"]) > 0)
    assert cols["t"][meta["approach_rows"]] == sp.t[APPROACH]
    assert meta["setpoint_rows"] == {"total": N, "approach": APPROACH}
    rows = np.searchsorted(sp.t, cols["t"])  # every gathered row is the run's own
    for name in ("x", "q2", "dq3", "quat_z", "chord_error"):
        np.testing.assert_array_equal(cols[name], sp.columns()[name][rows], err_msg=name)
