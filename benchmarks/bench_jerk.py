"""The jerk-limited planner's bench rows (issue 16), called by benchmarks/bench.py.

References, computed here and named in the table and JSON:

* ``jerk_reference`` (benchmarks/jerk_reference.py): the jerk-limited optimum
  on a fine grid (the planning grid's nodes, 0.5 mm uniform nodes, a
  geometric grading towards both ends), x = s'^2 only, finite differences, |a| as a
  64-gon, one LP over the whole path per iteration until the time changes by
  < 1e-7; it shares nothing with nurbscli.plan.jerk but the speed limit (vmax
  and the planner's chord limit on its own grid). It reports its own ratio
  to its acceleration-only pass on the same grid. Target: the planner's
  jerk-limited duration <= 1.03 x reference + one period per piece.
* the summary bound's cost: the UR5 on samples/spiral.yaml, CPU time of the
  interpolation with the bound against without (target <= 10 % extra).
"""

from __future__ import annotations

import time

import jerk_reference as reference
import numpy as np

from nurbscli.curve import fit_waypoints
from nurbscli.curve.nurbs import curvature_from_derivatives
from nurbscli.plan import DEFAULT_PLANNER, build_grid, chord_limit, grid_spacing

# Fine-grid spacing [m] of the reference (or the path over this many nodes,
# whichever is finer), its first node off a rest end [m] and the grading.
REF_SPACING, REF_NODES, REF_FIRST, REF_GRADING = 5e-4, 2000, 1e-9, 1.03
# The target of issue 16: within 3 % of the reference plus a period per piece.
JERK_TARGET = 1.03


def noisy30():
    """The issue's noisy 30-point curve: one period of a sine (x in [0, 0.3] m,
    amplitude 50 mm), N(0, 0.5 mm) noise per coordinate from default_rng(0)."""
    rng = np.random.default_rng(0)
    x = np.linspace(0.0, 0.3, 30)
    pts = np.c_[x, 0.05 * np.sin(2 * np.pi * x / 0.3), 0 * x]
    return fit_waypoints(pts + rng.normal(scale=0.5e-3, size=(30, 3))).curve


def jerk_reference(curve, limits) -> dict:
    """The fine-grid jerk-limited reference of a curve under limits (with amax, jmax)."""
    grid = build_grid(curve, grid_spacing(curve.length, limits), DEFAULT_PLANNER)
    # the chord limit on the planner's grid, refined where it binds; the fine
    # grid takes the unrefined nodes (the LP's size), the limit interpolated
    fine, v_chord = chord_limit(grid, limits, DEFAULT_PLANNER)
    spacing = min(REF_SPACING, curve.length / REF_NODES)
    s = reference.fine_nodes(grid.s, spacing, REF_FIRST, REF_GRADING)
    _, d1, d2 = curve.derivatives(grid.param_at(s), 2)
    kappa = curvature_from_derivatives(d1, d2)
    v_lim = np.interp(s, fine.s, np.minimum(limits.vmax, v_chord))
    x_acc = reference.acceleration_only(s, v_lim, kappa, limits.amax)
    v_acc = np.sqrt(x_acc)
    t_acc = float(np.sum(2.0 * np.diff(s) / np.maximum(v_acc[1:] + v_acc[:-1], 1e-300)))
    t0 = time.perf_counter()
    _, t_ref, it = reference.reference_slp(
        s, v_lim, kappa, limits.amax, limits.jmax, x_acc, tol=1e-7, max_iter=80
    )
    return {
        "reference": t_ref,
        "reference_acc_only": t_acc,
        "reference_ratio_to_its_acc_only": t_ref / t_acc,
        "reference_nodes": len(s),
        "reference_iterations": it,
        "reference_seconds": time.perf_counter() - t0,
    }


def pieces_of(plan) -> int:
    """Pieces of a jerk-limited plan: one, plus its interior rest nodes (near-cusps)."""
    jerk = plan.feed.jerk
    if jerk is None:
        return 1
    return max(int(np.count_nonzero(np.asarray(jerk.profile.kind) == 1)), 1)


def jerk_row(curve, limits, plan, a_opt: float) -> dict:
    """The jmax row's reference fields for one sample (plan: its jerk-limited Plan)."""
    sp = plan.setpoints
    T = limits.period
    row = jerk_reference(curve, limits)
    pieces = pieces_of(plan)
    duration = float(sp.t[-1])
    row.update(
        pieces=pieces,
        ratio_to_reference=duration / row["reference"],
        within_target=bool(duration <= JERK_TARGET * row["reference"] + pieces * T),
        ratio_to_acc_optimum=duration / a_opt,
        max_jerk=float(np.abs(np.diff(sp.s, 3)).max() / T**3) if len(sp.s) > 3 else 0.0,
    )
    return row


def bound_cost(root) -> dict:
    """CPU time of the UR5 spiral's interpolation with and without the summary
    bound (best of 3 each, alternating)."""
    from nurbscli.io import load_robot, load_waypoints
    from nurbscli.job import interpolate
    from nurbscli.plan import Limits

    points, _ = load_waypoints(str(root / "samples" / "spiral.yaml"), None)
    fit = fit_waypoints(points)
    robot = load_robot(str(root / "configs" / "robots" / "ur5.yaml"))
    limits = Limits(period=2e-3, tol=2e-6, vmax=0.5, amax=5.0)
    interpolate(fit, limits, robot=robot, bound=False)  # warm up
    runs = {False: [], True: []}
    for _ in range(3):
        for bound in (False, True):
            t0 = time.process_time()
            interpolate(fit, limits, robot=robot, bound=bound)
            runs[bound].append(time.process_time() - t0)
    off, on = min(runs[False]), min(runs[True])
    return {
        "without_bound_cpu_s": off,
        "with_bound_cpu_s": on,
        "extra": on / off - 1.0,
        "within_target": bool(on <= 1.10 * off),
    }


def print_rows(results: dict) -> None:
    """The jerk rows of the table: each sample's jmax duration against the reference."""
    print(
        "\nJerk-limited (jmax 200): duration / jerk_reference (fine-grid SLP, fully converged); "
        "target <= 1.03 (+T per piece)"
    )
    print(
        f"  {'sample':22s} {'duration':>9s} {'reference':>9s} {'ratio':>7s} {'ok':>3s} "
        f"{'ref/its acc':>11s} {'dur/acc opt':>11s} {'max jerk':>9s}"
    )
    for name, row in results["samples"].items():
        j = row["jmax"]
        if "reference" not in j:
            continue
        print(
            f"  {name:22s} {j['duration']:9.4f} {j['reference']:9.4f} {j['ratio_to_reference']:7.4f} "
            f"{'y' if j['within_target'] else 'N':>3s} {j['reference_ratio_to_its_acc_only']:11.4f} "
            f"{j['ratio_to_acc_optimum']:11.4f} {j['max_jerk']:9.2f}"
        )
    cost = results.get("bound_cost")
    if cost:
        print(
            f"\nSummary bound on the UR5 spiral: CPU {cost['with_bound_cpu_s']:.2f} s with, "
            f"{cost['without_bound_cpu_s']:.2f} s without: +{cost['extra'] * 100:.1f} % "
            f"({'within' if cost['within_target'] else 'over'} the 10 % target)"
        )
