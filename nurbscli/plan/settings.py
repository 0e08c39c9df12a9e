"""The planner's tunables, as one value passed explicitly (each with its reason)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class PlannerSettings:
    """Numerical settings of the look-ahead planner.

    The defaults are the tool's; tests and benchmarks may pass others.
    """

    # Planning margin on the chord tolerance, tol' = tol*(1 - margin), so that
    # round-off and the discrete grid never push the true error over tol.
    chord_tol_margin: float = 1e-3
    # Re-planning rounds after a violation found on the samples before giving up
    # (exit 1): the caps tighten by at least half a step from the tenth round
    # on, so 30 rounds bring a stubborn stretch's feed down by 2^-20 and more.
    replan_rounds: int = 30
    # Edges of the inscribed polygon that turns |a| <= amax (tangential and
    # centripetal together) into linear (s'', s'^2) rows; vertices sit on the
    # pure-tangential and pure-centripetal axes, so the loss elsewhere is at
    # most 1 - cos(pi / (2*16)) = 0.5 %.
    accel_polygon_edges: int = 16
    # Grid spacing relative to the servo step vmax*T where the curvature lets
    # it be that coarse: 8 steps a node keep the duration of the 400 m
    # benchmark path within 0.005 % of a 2-step grid's (vmax, amax and jmax
    # cases alike) at a quarter of the planning cost.
    grid_steps_per_node: float = 8.0
    # At least this many nodes a path, whatever its length.
    grid_min_nodes: int = 400
    # Nodes per radius of curvature, so the quintic Hermite map s -> u between
    # nodes keeps the feed fluctuation below 1e-7 even on noisy taught paths
    # (4 nodes per radius left 9.5e-7 there, too close to 1e-6).
    grid_per_radius: float = 8.0
    # Nodes per knot span at least: the curvature of a taught (noisy) path
    # varies on the scale of its waypoint spacing, and a sparser grid misses its peaks.
    grid_per_span: int = 8
    # Nodes per e-fold change of |C'(u)| within a knot span: next to a
    # near-cusp the parameter speed collapses and u(s) needs nodes where kappa
    # alone would not ask for them.
    grid_per_speed_fold: float = 64.0
    # Gauss nodes per grid interval: intervals are tiny, 3 nodes are exact to
    # degree 5, their error ~h^6 is far below round-off there.
    grid_gauss_nodes: int = 3
    # Memory guard: the grid and its constraint rows grow linearly with nodes.
    grid_max_nodes: int = 4_000_000
    # Memory and time guard on the output: every scheduler refuses a schedule
    # of more setpoints than this (estimated before any work, checked again
    # before the samples are allocated); 2e7 is 11 h at 2 ms, about 3 GB of CSV.
    max_setpoints: int = 20_000_000
    # Fixed-point rounds of the vectorized forward/backward scans when the
    # acceleration bounds depend on the speed (centripetal, joint terms).
    scan_rounds: int = 12
    # The scans stop once no node's squared speed moves by more than this share
    # of the largest: 1e-10 in b is 5e-11 in speed, far below any check.
    scan_converged: float = 1e-10
    # Rounds of the exact interval check after the scans (each lowers the limit
    # where an interval leaves its bounds and re-runs the scans); one or two
    # suffice where the linearization oscillates, the rest is a guard.
    repair_rounds: int = 24
    # Steps per block of the two-level affine-min prefix scan: log2 of it
    # whole-array steps, plus a short scan over the blocks' totals (32 measured
    # ~15 % faster than 256 on 1e5 nodes).
    scan_block: int = 32
    # With the jerk filter, |a| (centripetal included) is verified on the
    # samples and the feed capped where the second differences exceed amax by
    # more than this (under the 1 % acceptance slack).
    cartesian_check_margin: float = 0.005
    # Joint limits are verified on the polished joint setpoints; a segment is
    # re-planned when a finite-difference rate exceeds its limit by more than
    # this (below the 1 % acceptance slack, so the output stays inside it).
    joint_check_margin: float = 0.005
    # The lower-bound planner's grid is this many times finer than the planning
    # grid, so its discretization error sits below the 1 % optimality figure.
    bound_grid_refine: float = 2.0
    # Grid intervals by which the raw cruise of a short jerk-limited move must
    # outlast the filter length: the grid's partial intervals at the ends of the
    # acceleration stretch the needed filter by up to about one interval.
    short_move_cruise_intervals: float = 2.0
    # Setpoint rows per chunk: a long run is sampled, checked, solved and
    # written this many rows at a time, so memory does not grow with its
    # length (2^17 rows of every column and check are some 100 MB at most).
    chunk_rows: int = 2**17


DEFAULT_PLANNER = PlannerSettings()
