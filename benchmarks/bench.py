"""`make bench`: speed, memory and optimality figures, printed as a table and written as JSON.

Cases
-----
* A long curve (~400 m of path, ~4e5 setpoints at 2 ms): look-ahead in-process
  setpoints/s without jmax (target >= 1e6/s), the planner's time with jmax
  (target <= 3 s), memory per 1e5 setpoints, whole-process ``nurbs
  interpolate`` wall time against ``--scheduler paper``.
* Every sample curve and the issue's noisy 30-point curve: the duration's
  ratio to an optimum computed here, independently of the planner
  (quadrature of ds/v_limit for vmax+tol, with the one-step window rule and
  with the exact chord, target within 1 % of the latter; a per-node
  phase-plane integration with the exact |a| circle for amax; for jmax the
  fine-grid jerk-limited reference of benchmarks/bench_jerk.py, target
  1.03x + T per piece), and the feed fluctuation of both schedulers.
* The summary bound's cost on the UR5 spiral (benchmarks/bench_jerk.py).
* A straight line against the analytic trapezoid and 7-phase S-curve times.
* Joint-limited UR5 paths (benchmarks/bench_joints.py): the duration with
  tight joint limits against a node-by-node phase-plane optimum on the IK's
  joint path (tests/references.py), piece by piece between stops.
* IK (benchmarks/bench_ik.py) when present.
* The fit of taught programs (benchmarks/bench_fit.py): 1e5 and 1e6 waypoints
  in-process (interpolating, with stops, approximating) and the whole process
  ``nurbs fit pts.csv -o c.json``, time and peak RSS against the targets.
* The long programs (benchmarks/bench_long_program.py): the 1 h UR5 and the
  1e7-setpoint curve, whole process, CPU time and peak RSS.
* The shipped jobs as one batch against one process per job
  (benchmarks/bench_batch.py), target >= 1.5x on 2 cores.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from nurbscli.curve import fit_waypoints, segment_arc_lengths  # noqa: E402
from nurbscli.io import load_waypoints, write_curve  # noqa: E402
from nurbscli.job import feed_fluctuation  # noqa: E402
from nurbscli.plan import Limits, interpolate_lookahead, interpolate_paper  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
import bench_jerk  # noqa: E402

T, TOL, VMAX, AMAX, JMAX = 2e-3, 2e-6, 0.5, 5.0, 200.0
REPEATS = 3


def long_curve_points(target_length: float = 400.0) -> np.ndarray:
    """A 3-D curve of varying curvature, scaled to about target_length of path."""
    t = np.linspace(0.0, 1.0, 2001)
    base = np.c_[
        np.sin(2 * np.pi * 37 * t) + 0.3 * np.sin(2 * np.pi * 91 * t),
        np.cos(2 * np.pi * 41 * t),
        0.4 * np.sin(2 * np.pi * 13 * t),
    ]
    length = np.sum(np.linalg.norm(np.diff(base, axis=0), axis=1))
    return base * (target_length / length)


# -- independent optima ---------------------------------------------------------


def chord_speed(kappa, tol=TOL):
    rho = 1.0 / np.maximum(kappa, 1e-300)
    x = np.clip(tol / (2 * rho), 0, 1)
    return np.where(x < 1, 4 * rho * np.arcsin(np.sqrt(x)) / T, np.inf)


def exact_chord_speed(curve, s_nodes: np.ndarray, vmax: float = VMAX) -> np.ndarray:
    """The largest speed whose servo step from each s keeps the TRUE chord error <= tol.

    Bisection on the step length L in [0, vmax*T], vectorized over the nodes;
    the error of arc [s, s + L] is the largest distance of 33 points of the
    arc (uniform in u) from its chord, refined by a parabola through the top
    three. This is the constraint itself, not a curvature formula.
    """
    table_s = np.linspace(0.0, curve.length, 400_001)
    table_u = curve.param_at_length(table_s)
    ua = np.interp(s_nodes, table_s, table_u)
    t = np.linspace(0.0, 1.0, 33)

    def error(length):
        ub = np.interp(np.minimum(s_nodes + length, curve.length), table_s, table_u)
        uu = ua[:, None] + (ub - ua)[:, None] * t
        pts = curve(uu.ravel()).reshape(len(ua), len(t), 3)
        chord = pts[:, -1] - pts[:, 0]
        e = chord / np.maximum(np.linalg.norm(chord, axis=1), 1e-300)[:, None]
        r = pts - pts[:, :1]
        d = np.linalg.norm(r - np.einsum("nkj,nj->nk", r, e)[..., None] * e[:, None], axis=2)
        k = np.clip(np.argmax(d, axis=1), 1, len(t) - 2)
        i = np.arange(len(ua))
        d0, d1, d2 = d[i, k - 1], d[i, k], d[i, k + 1]
        curv = d0 - 2 * d1 + d2
        return np.where(curv < 0, d1 - (d2 - d0) ** 2 / (8 * curv), d1)

    lo = np.zeros(len(s_nodes))
    hi = np.full(len(s_nodes), vmax * T)
    fits = error(hi) <= TOL
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        ok = error(mid) <= TOL
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return np.where(fits, vmax, lo / T)


def window_chord_speed(curve, s_nodes: np.ndarray, vmax: float = VMAX) -> np.ndarray:
    """The planning rule of the issue, computed by brute force on a uniform grid:
    v <= 2*rho_min*acos(1 - tol'/rho_min)/T with rho_min the smallest radius of
    curvature within one step (the step at the node's own chord speed)."""
    u = curve.param_at_length(s_nodes)
    kappa = curve.curvature(u)
    tol_plan = TOL * (1 - 1e-3)
    step = np.minimum(vmax, chord_speed(kappa, tol_plan)) * T
    lo = np.searchsorted(s_nodes, s_nodes - step, side="left")
    hi = np.searchsorted(s_nodes, s_nodes + step, side="right")
    kmax = np.array([kappa[a:b].max() for a, b in zip(lo.tolist(), hi.tolist(), strict=True)])
    return np.minimum(vmax, chord_speed(kmax, tol_plan))


def velocity_limited_optimum(curve, rule: str = "window", nodes: int = 20000) -> float:
    """Traversal time at the largest speed vmax and the chord rule allow.

    rule "window": the planning rule (rho_min within one step); "exact": the
    TRUE chord error of each step, the constraint itself.
    """
    s = np.linspace(0.0, curve.length, nodes)
    v = window_chord_speed(curve, s) if rule == "window" else exact_chord_speed(curve, s)
    return float(np.trapezoid(1.0 / v, s))


def phase_plane_optimum(curve, amax=AMAX, vmax=VMAX, nodes: int = 20000) -> float:
    """Time-optimal traversal with |a| (tangential and centripetal, exact circle) <= amax
    under the planning chord rule (see window_chord_speed).

    A plain per-node forward/backward integration in (s, v^2) on a uniform
    grid; deliberately a different method from the planner's scans.
    """
    s = np.linspace(0.0, curve.length, nodes)
    u = curve.param_at_length(s)
    kappa = curve.curvature(u)
    vlim = window_chord_speed(curve, s, vmax)
    blim = np.minimum(vlim**2, amax / np.maximum(kappa, 1e-300)).tolist()
    kap = kappa.tolist()
    h = s[1] - s[0]
    n = len(s)
    fwd = [0.0] * n
    for i in range(n - 1):
        b = fwd[i]
        room = max(amax * amax - (kap[i] * b) ** 2, 0.0)
        fwd[i + 1] = min(blim[i + 1], b + 2 * h * math.sqrt(room))
    bwd = [0.0] * n
    for i in range(n - 1, 0, -1):
        b = bwd[i]
        room = max(amax * amax - (kap[i] * b) ** 2, 0.0)
        bwd[i - 1] = min(fwd[i - 1], b + 2 * h * math.sqrt(room))
    v = np.sqrt(np.maximum(bwd, 0.0))
    return float(np.sum(2 * h / np.maximum(v[:-1] + v[1:], 1e-300)))


# -- cases ------------------------------------------------------------------------


def bench_long(results: dict) -> None:
    fit = fit_waypoints(long_curve_points())
    curve = fit.curve
    limits = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX)
    jerk_limits = Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX)
    interpolate_lookahead(fit_waypoints(long_curve_points(5.0)).curve, jerk_limits)  # warm up
    jerk_runs = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        jerk_plan = interpolate_lookahead(curve, jerk_limits)
        jerk_runs.append(time.perf_counter() - t0)
    # best and median of REPEATS runs: the other core's load moves single runs by ~15 %
    runs = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        plan = interpolate_lookahead(curve, limits)
        runs.append(time.perf_counter() - t0)
    dt, dt_median = min(runs), float(np.median(runs))
    n = plan.setpoints.count
    tracemalloc.start()
    interpolate_lookahead(curve, limits)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # linear in the number of setpoints: the same figure on a quarter of the path
    quarter = fit_waypoints(long_curve_points(100.0)).curve
    tracemalloc.start()
    small = interpolate_lookahead(quarter, limits).setpoints.count
    peak_small = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    t1 = time.perf_counter()
    paper = interpolate_paper(curve, Limits(period=T, tol=TOL, vmax=VMAX))
    dt_paper = time.perf_counter() - t1
    results["long_curve"] = {
        "path_length_m": plan.setpoints.s[-1],
        "setpoints": n,
        "lookahead_seconds": dt,
        "lookahead_seconds_median": dt_median,
        "lookahead_setpoints_per_s": n / dt,
        "peak_MB_per_1e5_setpoints": peak / 1e6 / (n / 1e5),
        "peak_MB_per_1e5_setpoints_quarter_path": peak_small / 1e6 / (small / 1e5),
        "paper_seconds": dt_paper,
        "paper_setpoints_per_s": paper.count / dt_paper,
        "max_chord_error_um": plan.setpoints.chord_error.max() * 1e6,
        "paper_max_chord_error_um": paper.chord_error.max() * 1e6,
        "jmax_planner_seconds": min(jerk_runs),
        "jmax_planner_seconds_median": float(np.median(jerk_runs)),
        "jmax_duration": float(jerk_plan.setpoints.t[-1]),
        "jmax_within_target": bool(min(jerk_runs) <= 3.0),
        "setpoints_per_s_within_target": bool(n / dt >= 1e6),
    }
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "long.yaml"
        write_curve(fit, str(path))
        exe = [
            sys.executable,
            "-m",
            "nurbscli",
            "interpolate",
            str(path),
            "--quiet",
            "-o",
            str(Path(tmp) / "sp.csv"),
        ]
        walls = []
        for _ in range(REPEATS):
            t2 = time.perf_counter()
            subprocess.run(exe + ["--amax", "5", "--jmax", "200"], check=True)
            walls.append(time.perf_counter() - t2)
        wall, wall_median = min(walls), float(np.median(walls))
        t3 = time.perf_counter()
        subprocess.run(exe + ["--scheduler", "paper"], check=True)
        wall_paper = time.perf_counter() - t3
    results["long_curve"].update(
        {
            "process_seconds": wall,
            "process_seconds_median": wall_median,
            "process_paper_seconds": wall_paper,
            "process_speedup": wall_paper / wall,
        }
    )


def sample_curves():
    """(name, curve) of every sample, and the issue's noisy 30-point curve."""
    for path in sorted((ROOT / "samples").glob("*")):
        if path.suffix not in (".yaml", ".csv"):
            continue
        units = "mm" if path.suffix == ".csv" else None
        points, _ = load_waypoints(str(path), units)
        yield path.name, fit_waypoints(points).curve
    yield "noisy30", bench_jerk.noisy30()


def bench_samples(results: dict) -> None:
    rows = {}
    for name, curve in sample_curves():
        v_opt = velocity_limited_optimum(curve)
        v_exact = velocity_limited_optimum(curve, rule="exact")
        a_opt = phase_plane_optimum(curve)
        row = {}
        for label, lim in (
            ("vmax+tol", Limits(period=T, tol=TOL, vmax=VMAX)),
            ("amax", Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX)),
            ("jmax", Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX)),
        ):
            plan = interpolate_lookahead(curve, lim)
            sp = plan.setpoints
            opt = v_opt if label == "vmax+tol" else a_opt
            row[label] = {
                "duration": sp.t[-1],
                "optimum": opt,
                "ratio": sp.t[-1] / opt,
                "within_target": bool(sp.t[-1] <= max(1.01 * opt, opt + T))
                if label != "jmax"
                else None,
                "within_exact_chord_target": bool(sp.t[-1] <= max(1.01 * v_exact, v_exact + T))
                if label == "vmax+tol"
                else None,
                "ratio_to_exact_chord_optimum": sp.t[-1] / v_exact if label == "vmax+tol" else None,
                "max_chord_error_um": sp.chord_error.max() * 1e6,
                "fluctuation": feed_fluctuation(
                    segment_arc_lengths(curve, sp.u), np.diff(sp.s), VMAX * T
                ),
            }
            if label == "jmax":
                row[label].update(bench_jerk.jerk_row(curve, lim, plan, a_opt))
        paper = interpolate_paper(curve, Limits(period=T, tol=TOL, vmax=VMAX))
        arc = segment_arc_lengths(curve, paper.u)
        row["paper"] = {
            "duration": paper.t[-1],
            "ratio": paper.t[-1] / v_opt,
            "max_chord_error_um": paper.chord_error.max() * 1e6,
            "fluctuation": feed_fluctuation(arc[:-1], paper.feed[1:-1] * T, VMAX * T),
        }
        rows[name] = row
        print(f"  sample {name} done", file=sys.stderr)
    results["samples"] = rows
    results["bound_cost"] = bench_jerk.bound_cost(ROOT)


def bench_line(results: dict) -> None:
    length = 1.0
    fit = fit_waypoints(np.array([[0, 0, 0], [length, 0, 0]]))
    trap = interpolate_lookahead(
        fit.curve, Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX)
    ).setpoints.t[-1]
    scurve = interpolate_lookahead(
        fit.curve, Limits(period=T, tol=TOL, vmax=VMAX, amax=AMAX, jmax=JMAX)
    ).setpoints.t[-1]
    results["straight_line"] = {
        "trapezoid": trap,
        "trapezoid_analytic": length / VMAX + VMAX / AMAX,
        "s_curve": scurve,
        "s_curve_analytic": length / VMAX + VMAX / AMAX + AMAX / JMAX,
    }


def bench_ik(results: dict) -> None:
    try:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        import bench_ik  # type: ignore
    except ImportError:
        results["ik"] = "benchmarks/bench_ik.py not present"
        return
    results["ik"] = bench_ik.run()


def bench_orientation(results: dict) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_orientation

    results["orientation"] = bench_orientation.run()


def bench_fit(results: dict) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_fit as fit_cases

    results["fit"] = fit_cases.run()


def bench_joints(results: dict) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_joints as joint_cases

    results["joint_limited"] = joint_cases.run()


def bench_long_program(results: dict) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_long_program

    results["long_program"] = bench_long_program.run()


def bench_batch(results: dict) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_batch as batch

    results["batch"] = batch.run()


def main() -> None:
    results: dict = {}
    for case in (
        bench_line,
        bench_samples,
        bench_long,
        bench_joints,
        bench_ik,
        bench_orientation,
        bench_fit,
        bench_long_program,
        bench_batch,
    ):
        t0 = time.perf_counter()
        case(results)
        print(f"[{case.__name__} took {time.perf_counter() - t0:.1f} s]", file=sys.stderr)
    print_table(results)
    out = ROOT / "benchmarks" / "results"
    out.mkdir(exist_ok=True)
    (out / "bench.json").write_text(json.dumps(results, indent=2, default=float) + "\n")
    print(f"\nJSON: {out / 'bench.json'}")


def print_table(results: dict) -> None:
    line = results["straight_line"]
    print("\nStraight line 1 m (vmax 0.5 m/s, amax 5 m/s^2, jmax 200 m/s^3)")
    print(
        f"  trapezoid {line['trapezoid']:.4f} s (analytic {line['trapezoid_analytic']:.4f}); 7-phase {line['s_curve']:.4f} s (analytic {line['s_curve_analytic']:.4f})"
    )
    print(
        "\nSamples: duration / independent optimum (same chord rule; 'exact': the true-chord optimum), max chord error [um], fluctuation"
    )
    print(
        f"  {'sample':22s} {'vmax+tol':>10s} {'exact':>8s} {'amax':>10s} {'jmax/acc':>10s} {'paper':>10s} {'err la':>8s} {'err paper':>9s} {'fluct la':>9s} {'fluct paper':>11s}"
    )
    for name, row in results["samples"].items():
        print(
            f"  {name:22s} {row['vmax+tol']['ratio']:10.4f} {row['vmax+tol']['ratio_to_exact_chord_optimum']:8.4f} {row['amax']['ratio']:10.4f} {row['jmax']['ratio']:10.4f} "
            f"{row['paper']['ratio']:10.4f} {max(r['max_chord_error_um'] for k, r in row.items() if k != 'paper'):8.3f} "
            f"{row['paper']['max_chord_error_um']:9.3f} {max(r['fluctuation'] for k, r in row.items() if k != 'paper'):9.1e} {row['paper']['fluctuation']:11.1e}"
        )
    bench_jerk.print_rows(results)
    lc = results["long_curve"]
    print(f"\nLong curve: {lc['path_length_m']:.1f} m, {lc['setpoints']} setpoints")
    print(
        f"  look-ahead in-process (amax, no jmax)  best of {REPEATS} {lc['lookahead_seconds']:.3f} s = {lc['lookahead_setpoints_per_s']:.3g} setpoints/s "
        f"(median {lc['lookahead_seconds_median']:.3f} s = {lc['setpoints'] / lc['lookahead_seconds_median']:.3g}/s), peak "
        f"{lc['peak_MB_per_1e5_setpoints']:.1f} MB per 1e5 setpoints ({lc['peak_MB_per_1e5_setpoints_quarter_path']:.1f} on a quarter of the path)"
    )
    print(
        f"  jerk-limited planner (jmax 200) in-process best of {REPEATS} {lc['jmax_planner_seconds']:.2f} s "
        f"(median {lc['jmax_planner_seconds_median']:.2f} s; target <= 3 s), duration {lc['jmax_duration']:.3f} s"
    )
    print(
        f"  paper in-process       {lc['paper_seconds']:.1f} s = {lc['paper_setpoints_per_s']:.3g} setpoints/s"
    )
    print(
        f"  whole process (CSV)    look-ahead best of {REPEATS} {lc['process_seconds']:.2f} s (median {lc['process_seconds_median']:.2f} s), "
        f"paper {lc['process_paper_seconds']:.1f} s: {lc['process_speedup']:.1f}x"
    )
    print(
        f"  max chord error        look-ahead {lc['max_chord_error_um']:.4f} um, paper {lc['paper_max_chord_error_um']:.4f} um"
    )
    if "joint_limited" in results:
        import bench_joints as joint_cases

        joint_cases.print_table(results["joint_limited"])
    ik = results.get("ik")
    if isinstance(ik, dict):
        print("\nIK")
        for k, v in ik.items():
            print(f"  {k}: {v}")
    else:
        print(f"\nIK: {ik}")
    if "orientation" in results:
        import bench_orientation

        bench_orientation.print_table(results["orientation"])
    if "fit" in results:
        import bench_fit as fit_cases

        fit_cases.print_table(results["fit"])
    if "long_program" in results:
        import bench_long_program

        bench_long_program.print_table(results["long_program"])
    if "batch" in results:
        import bench_batch as batch

        batch.print_table(results["batch"])


if __name__ == "__main__":
    main()
