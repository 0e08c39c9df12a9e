"""Plots: real, non-blank images of the right size; no peak lost; no GUI.

The data are synthetic: a helix traversed with a quintic (smooth start and
stop) arc-length profile, every column computed analytically, and for the
joint plots a cylindrical robot (two revolute joints, one prismatic).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nurbscli.errors import InputError
from nurbscli.io import read_setpoints, write_setpoints
from nurbscli.plan import Setpoints
from nurbscli.plotting import (
    COLORS,
    FIGSIZE,
    JOINT_COLORS,
    build_figures,
    decimate_minmax,
    default_plot_dir,
    render_plots,
)

ROOT = Path(__file__).resolve().parents[1]

# Helix: radius R, rise C per radian, TURNS turns, run in DURATION seconds.
R, C, TURNS, DURATION, PERIOD, TOL = 0.08, 0.01, 2.0, 4.0, 0.004, 8e-6
JOINT_VMAX = [7.0, None, 0.1]  # rad/s, none, m/s


def helix_setpoints(n: int = 1001, *, robot: bool = True) -> Setpoints:
    """Setpoints along a helix, analytic columns, with cylindrical joints."""
    t = np.linspace(0.0, DURATION, n)
    tau = t / DURATION
    rho = math.hypot(R, C)  # ds/dtheta
    length = TURNS * 2 * math.pi * rho
    s = length * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    feed = length / DURATION * (30 * tau**2 - 60 * tau**3 + 30 * tau**4)
    accel = length / DURATION**2 * (60 * tau - 180 * tau**2 + 120 * tau**3)
    jerk = length / DURATION**3 * (60 - 360 * tau + 360 * tau**2)
    theta = s / rho
    xyz = np.column_stack([R * np.cos(theta), R * np.sin(theta), C * theta])
    kappa = R / rho**2
    ds = np.diff(s, prepend=s[0])
    chord_error = (1.0 - np.cos(ds * kappa / 2)) / kappa  # sagitta of the arc
    sp = Setpoints(
        t=t,
        u=s / length,
        s=s,
        xyz=xyz,
        feed=feed,
        accel=accel,
        accel_normal=feed**2 * kappa,
        jerk=jerk,
        chord_error=chord_error,
    )
    if not robot:
        return sp
    dtheta = feed / rho
    ddtheta = accel / rho
    q = np.column_stack([theta, 0.3 * np.sin(theta), C * theta])
    dq = np.column_stack([dtheta, 0.3 * np.cos(theta) * dtheta, C * dtheta])
    ddq = np.column_stack(
        [ddtheta, 0.3 * (np.cos(theta) * ddtheta - np.sin(theta) * dtheta**2), C * ddtheta]
    )
    return sp.with_joints(q, dq, ddq, ["q1", "q2", "q3"], ["rad", "rad", "m"])


def helix_meta() -> dict:
    theta = np.linspace(0, TURNS * 2 * math.pi, 9)
    waypoints = np.column_stack([R * np.cos(theta), R * np.sin(theta), C * theta])
    return {
        "name": "helix-demo",
        "period": PERIOD,
        "tol": TOL,
        "vmax": 0.5,
        "amax": 3.0,
        "jmax": None,
        "scheduler": "lookahead",
        "waypoints": waypoints.tolist(),
        "control_points": (waypoints * [1.15, 1.15, 1.0]).tolist(),
        "joint_vmax": JOINT_VMAX,
        "joint_amax": [None, None, None],
        "robot": "cylindrical",
    }


def joint_meta() -> dict:
    """helix_meta plus the joint keys the CSV writer adds from the Setpoints."""
    return {**helix_meta(), "joint_names": ["q1", "q2", "q3"], "joint_units": ["rad", "rad", "m"]}


def columns_of(sp: Setpoints) -> dict[str, np.ndarray]:
    cols = {
        "t": sp.t,
        "u": sp.u,
        "s": sp.s,
        "x": sp.xyz[:, 0],
        "y": sp.xyz[:, 1],
        "z": sp.xyz[:, 2],
        "feed": sp.feed,
        "accel": sp.accel,
        "accel_normal": sp.accel_normal,
        "jerk": sp.jerk,
        "chord_error": sp.chord_error,
    }
    if sp.q is not None:
        for j in range(sp.q.shape[1]):
            cols[f"q{j + 1}"] = sp.q[:, j]
            cols[f"dq{j + 1}"] = sp.dq[:, j]
            cols[f"ddq{j + 1}"] = sp.ddq[:, j]
    return cols


def constant_feed_columns(n: int = 801) -> dict[str, np.ndarray]:
    """A constant-feed run of the same helix: chord error well over TOL."""
    rng = np.random.default_rng(20240611)
    rho = math.hypot(R, C)
    s = np.linspace(0.0, TURNS * 2 * math.pi * rho, n)
    theta = s / rho
    err = 3 * TOL * (1 + 0.1 * rng.random(n))
    err[0] = 0.0
    return {
        "t": s / 0.2,
        "s": s,
        "x": R * np.cos(theta),
        "y": R * np.sin(theta),
        "z": C * theta,
        "chord_error": err,
    }


@pytest.fixture(autouse=True)
def _no_backend_env(monkeypatch):
    """Every test runs with MPLBACKEND unset and no display."""
    monkeypatch.delenv("MPLBACKEND", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


# --------------------------------------------------------------------------
# Pixel checks


def read_png(path: Path) -> np.ndarray:
    from matplotlib.image import imread

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    img = imread(path)
    assert img.dtype == np.float32 and img.ndim == 3 and img.shape[2] in (3, 4)
    return img[:, :, :3]


def rgb(hex_color: str) -> np.ndarray:
    return np.array([int(hex_color[k : k + 2], 16) / 255 for k in (1, 3, 5)])


def colour_pixels(img: np.ndarray, hex_color: str, tol: float = 0.06) -> int:
    """Pixels within tol (per channel) of the colour: drawn lines of that colour."""
    return int(np.all(np.abs(img - rgb(hex_color)) <= tol, axis=2).sum())


# The colour of the first curve of each plot: present in quantity = data drawn
# (a legend handle alone is about 60 pixels).
DATA_COLOUR = {
    "path": COLORS["main"],
    "chord_error": COLORS["main"],
    "feedrate": COLORS["main"],
    "joints": JOINT_COLORS[0],
    "joint_velocity": JOINT_COLORS[0],
}


def assert_real_plot(path: Path, min_size=(1000, 600), colours=()) -> np.ndarray:
    """A PNG of at least min_size, not blank, several colours, its curves drawn."""
    img = read_png(path)
    height, width = img.shape[:2]
    assert width >= min_size[0] and height >= min_size[1], f"{path.name} is {width}x{height}"
    # an empty axes with grid and labels is about 2 % non-white, a plot more
    non_white = np.any(img < 0.97, axis=2).mean()
    assert 0.025 < non_white < 0.6, f"{path.name}: {non_white:.1%} non-white"
    levels = (img * 15).round().astype(np.int32)  # 16 levels per channel
    distinct = len(np.unique(levels[:, :, 0] * 256 + levels[:, :, 1] * 16 + levels[:, :, 2]))
    assert distinct >= 8, f"{path.name}: only {distinct} distinct colours"
    assert colour_pixels(img, DATA_COLOUR[path.stem]) >= 300, f"{path.name}: no curve drawn"
    for colour in colours:
        assert colour_pixels(img, colour) >= 150, f"{path.name}: no {colour} drawn"
    return img


# --------------------------------------------------------------------------
# render_plots


@pytest.fixture(scope="module")
def rendered(tmp_path_factory) -> tuple[list[Path], Path]:
    """One full render with joints and comparison, shared by the checks."""
    out = tmp_path_factory.mktemp("plots") / "nested" / "plots"
    paths = render_plots(
        columns_of(helix_setpoints()), joint_meta(), out, comparison=constant_feed_columns()
    )
    return paths, out


@pytest.mark.floor
def test_render_writes_every_plot(rendered):
    paths, out = rendered
    names = ["path", "chord_error", "feedrate", "joints", "joint_velocity"]
    assert paths == [out / f"{n}.png" for n in names]
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"{n}.png" for n in names
    )  # no temp files


@pytest.mark.floor
def test_every_plot_is_a_real_image(rendered):
    paths, _ = rendered
    expect = {
        "path": [COLORS["main"], COLORS["points"], COLORS["start"]],
        "chord_error": [COLORS["main"], COLORS["compare"], COLORS["limit"]],
        "feedrate": [COLORS["main"], COLORS["second"], COLORS["limit"]],
        "joints": JOINT_COLORS[:3],
        "joint_velocity": JOINT_COLORS[:3],
    }
    for path in paths:
        img = assert_real_plot(path, colours=expect[path.stem])
        # default dpi 100: exactly the figure size in pixels
        assert img.shape[:2] == (round(FIGSIZE[1] * 100), round(FIGSIZE[0] * 100))


def test_chord_error_without_comparison_has_no_comparison_curve(tmp_path):
    paths = render_plots(columns_of(helix_setpoints(robot=False)), helix_meta(), tmp_path)
    img = assert_real_plot(tmp_path / "chord_error.png", colours=[COLORS["main"], COLORS["limit"]])
    assert colour_pixels(img, COLORS["compare"]) < 20
    # no joint columns -> no joint plots
    assert [p.name for p in paths] == ["path.png", "chord_error.png", "feedrate.png"]


def test_limit_lines_only_when_known(tmp_path):
    meta = {"name": "bare"}  # no limits, no waypoints, no tolerance
    render_plots(columns_of(helix_setpoints(robot=False)), meta, tmp_path)
    for name in ("chord_error", "feedrate"):
        img = assert_real_plot(tmp_path / f"{name}.png", colours=[COLORS["main"]])
        assert colour_pixels(img, COLORS["limit"]) < 20, name
    # no waypoints: no red markers on the path either
    img = assert_real_plot(tmp_path / "path.png", colours=[COLORS["main"]])
    assert colour_pixels(img, COLORS["points"]) < 20


def test_roundtrip_through_the_csv(tmp_path):
    """write_setpoints -> read_setpoints -> render_plots, metadata included."""
    csv = tmp_path / "run.csv"
    write_setpoints(str(csv), helix_setpoints(401), helix_meta())
    columns, meta = read_setpoints(str(csv))
    assert meta["joint_units"] == ["rad", "rad", "m"]
    out = default_plot_dir(str(csv))
    assert out == tmp_path / "plots"
    paths = render_plots(columns, meta, out, dpi=np.int64(120))  # any real number
    assert [p.name for p in paths] == [
        f"{n}.png" for n in ("path", "chord_error", "feedrate", "joints", "joint_velocity")
    ]
    for path in paths:
        img = assert_real_plot(path, min_size=(1200, 720))
        assert img.shape[:2] == (round(FIGSIZE[1] * 120), round(FIGSIZE[0] * 120))


@pytest.mark.floor
def test_svg_format(tmp_path):
    paths = render_plots(columns_of(helix_setpoints(301)), joint_meta(), tmp_path, fmt="svg")
    assert [p.suffix for p in paths] == [".svg"] * 5
    for path in paths:
        root = ET.fromstring(path.read_bytes())
        assert root.tag.endswith("svg")
        assert len(root.findall(".//{http://www.w3.org/2000/svg}path")) > 20, path.name
    # reproducible: no date, fixed ids
    again = render_plots(
        columns_of(helix_setpoints(301)), joint_meta(), tmp_path / "again", fmt="svg"
    )
    assert paths[2].read_bytes() == again[2].read_bytes()


@pytest.mark.parametrize("fmt", ["jpg", "", None, "png8", 3])
def test_bad_format(tmp_path, fmt):
    with pytest.raises(InputError, match="format"):
        render_plots(columns_of(helix_setpoints(50)), {}, tmp_path / "p", fmt=fmt)
    assert not (tmp_path / "p").exists()


@pytest.mark.parametrize("dpi", [0, -100, 10, 5000, float("nan"), "100", True, None])
def test_bad_dpi(tmp_path, dpi):
    with pytest.raises(InputError, match="dpi"):
        render_plots(columns_of(helix_setpoints(50)), {}, tmp_path / "p", dpi=dpi)
    assert not (tmp_path / "p").exists()


def test_bad_inputs(tmp_path):
    cols = columns_of(helix_setpoints(50, robot=False))
    with pytest.raises(InputError, match="column 't'"):
        render_plots({k: v for k, v in cols.items() if k != "t"}, {}, tmp_path)
    with pytest.raises(InputError, match="rows"):
        render_plots({**cols, "feed": cols["feed"][:-1]}, {}, tmp_path)
    bad = cols["jerk"].copy()
    bad[3] = np.nan
    with pytest.raises(InputError, match="finite"):
        render_plots({**cols, "jerk": bad}, {}, tmp_path)
    with pytest.raises(InputError, match="comparison"):
        render_plots(cols, {}, tmp_path, comparison={"t": cols["t"], "x": cols["x"]})
    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(InputError, match="folder"):
        render_plots(cols, {}, a_file)
    assert a_file.read_text() == "x"


def test_tolerates_junk_metadata(tmp_path):
    meta = {
        "name": None,
        "tol": "1um",  # a string, as parse_metadata keeps non-JSON values
        "vmax": -1,
        "amax": True,
        "waypoints": [[0, 0], [1, 1]],
        "control_points": "nope",
        "joint_vmax": [1.0],  # wrong length
        "joint_units": None,
    }
    paths = render_plots(columns_of(helix_setpoints(200)), meta, tmp_path, job="junk")
    assert len(paths) == 5
    for path in paths:
        assert_real_plot(path)


def test_default_plot_dir():
    assert default_plot_dir("-") == Path("plots")
    assert default_plot_dir("out/run.csv") == Path("out/plots")
    assert default_plot_dir("run.csv") == Path("plots")


# --------------------------------------------------------------------------
# Figure contents: titles, units, decimation of long runs


def _lines_by_label(ax) -> dict:
    return {line.get_label(): line for line in ax.get_lines()}


def suptitle(fig) -> str:
    """The figure's title. Figure.get_suptitle() is matplotlib >= 3.8 and the floor
    is older; there suptitle() places the title as the figure's one text, as it still does."""
    (title,) = fig.texts
    return title.get_text()


@pytest.mark.floor
def test_titles_name_the_job_and_units_are_human():
    figs = build_figures(
        columns_of(helix_setpoints(300)), joint_meta(), comparison=constant_feed_columns()
    )
    for name, fig in figs.items():
        assert suptitle(fig).startswith("helix-demo:"), name
        for ax in fig.axes:  # the 3-D path has one figure legend beside it
            assert ax.get_legend() is not None or fig.legends, f"{name}: an axes without legend"
    labels = {name: [ax.get_ylabel() for ax in fig.axes] for name, fig in figs.items()}
    assert labels["chord_error"] == ["chord error [µm]"] * 2
    assert labels["feedrate"] == ["feed [mm/s]", "acceleration [m/s²]", "jerk [m/s³]"]
    assert labels["joints"] == ["revolute position [deg]", "prismatic position [mm]"]
    assert labels["joint_velocity"] == ["revolute velocity [deg/s]", "prismatic velocity [mm/s]"]
    assert figs["chord_error"].axes[-1].get_xlabel() == "path length s [mm]"
    path_ax = figs["path"].axes[0]
    assert [path_ax.get_xlabel(), path_ax.get_ylabel(), path_ax.get_zlabel()] == [
        "x [mm]",
        "y [mm]",
        "z [mm]",
    ]
    # an explicit job name wins over the metadata's
    figs = build_figures(columns_of(helix_setpoints(300)), helix_meta(), job="other")
    assert all(suptitle(f).startswith("other:") for f in figs.values())


def test_values_are_scaled_to_plot_units():
    sp = helix_setpoints(300)
    figs = build_figures(columns_of(sp), joint_meta())
    revolute, prismatic = figs["joints"].axes
    q1 = _lines_by_label(revolute)["q1"]
    np.testing.assert_allclose(q1.get_ydata(), np.degrees(sp.q[:, 0]))
    np.testing.assert_allclose(_lines_by_label(prismatic)["q3"].get_ydata(), sp.q[:, 2] * 1e3)
    feed_ax = figs["feedrate"].axes[0]
    assert feed_ax.get_lines()[0].get_ydata().max() == pytest.approx(sp.feed.max() * 1e3)
    # the limit lines: vmax 500 mm/s; joint q1 +-7 rad/s in deg/s; q3 +-100 mm/s; none for q2
    assert "vmax 500 mm/s" in _lines_by_label(feed_ax)
    rev_v, pri_v = figs["joint_velocity"].axes
    rev_limits = [ln for ln in rev_v.get_lines() if ln.get_label().startswith(("±vmax", "_"))]
    assert sorted({abs(ln.get_ydata()[0]) for ln in rev_limits}) == [
        pytest.approx(math.degrees(7.0))
    ]
    assert any(ln.get_label() == "±vmax q3: 100 mm/s" for ln in pri_v.get_lines())
    assert not any("q2:" in ln.get_label() for ln in rev_v.get_lines())
    # a limit shared by two joints: one pair of lines in the limit colour, naming both
    shared = {**joint_meta(), "joint_vmax": [2.0, 2.0, None]}
    rev_v, pri_v = build_figures(columns_of(sp), shared)["joint_velocity"].axes
    limits = [ln for ln in rev_v.get_lines() if len(ln.get_xdata()) == 2]
    assert len(limits) == 2 and {ln.get_color() for ln in limits} == {COLORS["limit"]}
    assert limits[0].get_label() == "±vmax q1, q2: 115 deg/s"
    assert [len(ln.get_xdata()) for ln in pri_v.get_lines()] == [len(sp.t)]  # q3 only, no limit


def test_long_run_is_decimated_and_keeps_its_spikes():
    n = 200_000
    sp = helix_setpoints(n, robot=False)
    cols = columns_of(sp)
    k_jerk, k_err = 123_457, 54_321
    cols["jerk"] = cols["jerk"].copy()
    cols["jerk"][k_jerk] = -1e4  # one sample, far below everything else
    cols["chord_error"] = cols["chord_error"].copy()
    cols["chord_error"][k_err] = 7e-6
    figs = build_figures(cols, {"name": "long"})
    width_px = FIGSIZE[0] * 100
    for fig in (figs["feedrate"], figs["chord_error"]):
        for ax in fig.axes:
            for line in ax.get_lines():
                if len(line.get_xdata()) > 2:  # not an axhline
                    assert len(line.get_xdata()) <= 2 * width_px + 2
    jerk_line = figs["feedrate"].axes[2].get_lines()[0]
    assert jerk_line.get_ydata().min() == -1e4
    assert jerk_line.get_xdata()[np.argmin(jerk_line.get_ydata())] == sp.t[k_jerk]
    err_line = figs["chord_error"].axes[0].get_lines()[0]
    assert err_line.get_ydata().max() == pytest.approx(7.0)


# --------------------------------------------------------------------------
# decimate_minmax


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(min_value=2, max_value=30_000),
    n_columns=st.integers(min_value=1, max_value=700),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    uniform=st.booleans(),
)
def test_decimate_minmax_keeps_extremes_and_spikes(n, n_columns, seed, uniform):
    rng = np.random.default_rng(seed)
    if uniform:
        x = np.linspace(0.0, 10.0, n)
    else:  # monotone, irregular steps with repeats, like s at a varying feed
        x = np.cumsum(rng.choice([0.0, 0.01, 1.0], size=n))
    y = rng.uniform(-1.0, 1.0, n)
    spikes = rng.choice(n, size=min(n, 3), replace=False)
    y[spikes] = rng.choice([-1.0, 1.0], size=len(spikes)) * rng.uniform(5.0, 50.0, len(spikes))

    xd, yd = decimate_minmax(x, y, n_columns)

    if n <= 4 * n_columns:
        np.testing.assert_array_equal(xd, x)
        np.testing.assert_array_equal(yd, y)
        return
    assert len(xd) <= 2 * n_columns + 2
    # a subsequence of the input, in order, from the first to the last sample
    idx = _subsequence_indices(x, y, xd, yd)
    assert len(idx) == len(xd) and np.all(np.diff(idx) > 0)
    assert (xd[0], yd[0]) == (x[0], y[0]) and (xd[-1], yd[-1]) == (x[-1], y[-1])
    assert yd.max() == y.max() and yd.min() == y.min()
    # every spike is drawn: the pixel column holding it reaches its value
    width = (x[-1] - x[0]) / n_columns if x[-1] > x[0] else 0.0
    for k in spikes:
        near = np.abs(xd - x[k]) <= width if width > 0 else np.ones(len(xd), bool)
        if y[k] > 0:
            assert yd[near].max() >= y[k], f"spike {y[k]} at x={x[k]} lost"
        else:
            assert yd[near].min() <= y[k], f"spike {y[k]} at x={x[k]} lost"


def _subsequence_indices(x, y, xd, yd) -> np.ndarray:
    """Indices i_0 < i_1 < ... with (x, y)[i_k] == (xd, yd)[k]; fails otherwise."""
    out, i = [], 0
    for a, b in zip(xd, yd, strict=True):
        while not (x[i] == a and y[i] == b):
            i += 1  # IndexError here: not a subsequence
        out.append(i)
        i += 1
    return np.array(out)


def test_decimate_minmax_bins_by_pixel_column():
    """A burst of dense samples in one column does not steal other columns' points."""
    x = np.concatenate([np.linspace(0.0, 1.0, 100_000), np.linspace(1.001, 100.0, 99)])
    y = np.sin(x)
    xd, _ = decimate_minmax(x, y, 100)
    assert np.count_nonzero(xd <= 1.0) <= 4  # the dense first column: its min, max, first
    assert np.count_nonzero(xd > 1.0) == 99  # the sparse columns keep every sample


def test_decimate_minmax_unsorted_x_and_validation():
    rng = np.random.default_rng(7)
    x = rng.uniform(0, 1, 10_000)  # not monotone: equal-count bins
    y = rng.standard_normal(10_000)
    xd, yd = decimate_minmax(x, y, 50)
    assert len(xd) <= 102 and yd.max() == y.max() and yd.min() == y.min()
    with pytest.raises(ValueError):
        decimate_minmax(x, y[:-1], 50)
    with pytest.raises(ValueError):
        decimate_minmax(x, y, 0)
    short_x, short_y = decimate_minmax([0, 1, 2], [3, 4, 5], 1)
    assert short_x.tolist() == [0, 1, 2] and short_y.tolist() == [3, 4, 5]


# --------------------------------------------------------------------------
# No GUI, lazy import


def _run_python(code: str, **env_extra) -> str:
    env = {
        k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "DISPLAY", "WAYLAND_DISPLAY")
    }
    env.update(env_extra)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_import_does_not_import_matplotlib():
    out = _run_python("import nurbscli.plotting, sys; print('matplotlib' in sys.modules)")
    assert out == "False"


def test_interactive_backend_in_environment_still_renders_agg(tmp_path):
    """MPLBACKEND=TkAgg and no display: the plots render, no GUI is loaded."""
    code = f"""
import sys
import numpy as np
from nurbscli.plotting import render_plots
t = np.linspace(0, 1, 500)
cols = dict(t=t, x=np.cos(t), y=np.sin(t), z=t, chord_error=1e-7 * t, feed=0.1 + t, accel=t, jerk=-t,
            q1=np.sin(6 * t), dq1=6 * np.cos(6 * t))
paths = render_plots(cols, {{"name": "tk", "joint_units": ["rad"]}}, {str(tmp_path)!r})
import matplotlib
print(len(paths), matplotlib.get_backend() if 'matplotlib.pyplot' in sys.modules else 'no-pyplot',
      'tkinter' in sys.modules, 'matplotlib.backends.backend_tkagg' in sys.modules)
"""
    out = _run_python(code, MPLBACKEND="TkAgg")
    assert out == "5 no-pyplot False False"
    for name in ("path", "chord_error", "feedrate", "joints", "joint_velocity"):
        assert_real_plot(tmp_path / f"{name}.png")


def test_joint_limits_margin_in_the_legend_and_near_limits_drawn():
    sp = helix_setpoints(300)
    q1 = sp.q[:, 0]
    meta = {
        **joint_meta(),
        "joint_lower": [float(q1.min()) - 0.01, -100.0, -1.0],
        "joint_upper": [100.0, 100.0, 1.0],
    }
    revolute, _ = build_figures(columns_of(sp), meta)["joints"].axes
    labels = [t.get_text() for t in revolute.get_legend().get_texts()]
    q1_label = next(text for text in labels if text.startswith("q1 limits"))
    assert float(q1_label.split(":")[1].split()[0]) == pytest.approx(np.degrees(0.01), rel=1e-3)
    # the near lower limit of q1 is drawn as a horizontal line at its value; q2's far ones are not
    flat = [
        ln.get_ydata()[0]
        for ln in revolute.get_lines()
        if len(ln.get_ydata()) == 2 and ln.get_ydata()[0] == ln.get_ydata()[1]
    ]
    assert any(y == pytest.approx(np.degrees(q1.min() - 0.01)) for y in flat)
    assert not any(abs(y) == pytest.approx(np.degrees(100.0)) for y in flat)
