"""The planner's tunables, as one value passed explicitly (each with its reason)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class JerkSettings:
    """Tunables of the jerk-limited planner (nurbscli.plan.jerk), each with its
    reason; the defaults are what the bench measured against its fine-grid
    jerk-limited reference."""

    # Longest duration [s] of one LP-grid interval where the jerk limit may
    # bind. The optimum switches its jerk (bang-bang) at arbitrary times, the
    # plan only at nodes; jerk phases last amax/jmax = 25 ms at the paper's
    # limits, and 3 ms changed a 1 m line by 0.005 ms against 4 ms.
    dt_fine: float = 4e-3
    # Longest relative change of the speed across one interval where the jerk
    # may bind: the jerk k*v inside an interval whose da/ds = k is constant is
    # bounded at its faster end, so it sits up to this share below the limit
    # (~half of it on average); 0.03 halves the excess of 0.05 on a line at
    # 1.2x the planner time.
    dv_rel: float = 0.05
    # Rest piece: the constant-jerk start (stop) covers this share of the
    # fastest possible first jerk phase, min(amax/jmax, (L/2jmax)^(1/3)): the
    # optimum starts from rest at full jerk at least that long, so the
    # analytic piece loses nothing; the LP grid grows geometrically after it.
    rest_share: float = 0.25
    # Upper trust region of one SLP step, x <= (1 + trust)*x0: the tangent of
    # x^(-1/2) (an under-estimate, so every iterate is feasible) is accurate
    # near x0; below x0 there is no bound (the first step from the
    # acceleration-only optimum must come down by whatever the jerk needs).
    trust: float = 0.5
    # SLP sweeps at most, and the relative change of the traversal time per
    # sweep below which it has converged (the steps shrink ~10x a sweep: 1e-4
    # leaves ~1e-5 of the time on the table).
    max_iter: int = 40
    converged: float = 1e-4
    # Halvings of the step in the line search on the true (convex) time.
    line_search: int = 4
    # Nodes of the LP grid per window (short windows of separate stretches
    # are gathered into one LP up to this size) and the overlap of
    # consecutive windows of one stretch: a bounded LP keeps the cost linear
    # in path length (HiGHS' dual simplex costs ~0.1 ms a node at 400 nodes,
    # ~4x that per node at 4000); the overlap (0.2-0.4 s of motion) lets jerk
    # ramps cross window borders between sweeps.
    window: int = 400
    overlap: int = 100
    # A node belongs to a cruise (held at x = x_lim, a = 0) when the
    # acceleration-only optimum sits on a constant speed limit within
    # v*(amax/jmax + this) [s] on both sides: the jerk-limited plan leaves a
    # cruise v*amax/(2*jmax) before a speed change on a line; a plan pinned at
    # a cruise border doubles this and is solved again.
    cruise_margin: float = 0.02
    # Interior nodes whose acceleration-only speed is below this share of
    # vmax become rest nodes (the piece is cut there): passing a near-cusp at
    # 1e-3*vmax instead of stopping saves nothing measurable, and x = 0 keeps
    # the tangent of x^(-1/2) away from its pole.
    rest_speed_share: float = 1e-3
    # HiGHS feasibility tolerance: the node equations hold to it, and the
    # time profile's speed is continuous at nodes to ~ its square root.
    lp_tolerance: float = 1e-9
    # Motion [s] around a lowered limit that a re-plan solves again (at the
    # top speed): a cap a few per cent down needs a jerk ramp of ~amax/jmax
    # on each side; a window that cannot meet it is doubled.
    repair_reach: float = 0.1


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
    # With a jerk limit, the speed, |a| (centripetal included) and the
    # tangential jerk are verified on the samples (first and second
    # differences of the points, third differences of s) and the feed capped
    # where one exceeds its limit by more than this (under the 1 % slack).
    cartesian_check_margin: float = 0.005
    # Joint limits are verified on the polished joint setpoints; a segment is
    # re-planned when a finite-difference rate exceeds its limit by more than
    # this (below the 1 % acceptance slack, so the output stays inside it).
    joint_check_margin: float = 0.005
    # The lower-bound planner's grid is this many times finer than the planning
    # grid, so its discretization error sits below the 1 % optimality figure.
    bound_grid_refine: float = 2.0
    # Nodes of the bound's fine grid per window (some 40 MB of arrays): a
    # long piece is bounded window by window, so that memory does not grow
    # with the path's length.
    bound_window_nodes: int = 2**17
    # Setpoint rows per chunk: a long run is sampled, checked, solved and
    # written this many rows at a time, so memory does not grow with its
    # length (2^17 rows of every column and check are some 100 MB at most).
    chunk_rows: int = 2**17
    # A piece's accepted rows are kept in memory up to this many (some 50 MB
    # with their checks' data: a 400 m run at 2 ms), spilled to a temporary
    # file beyond (its write and read back cost ~0.1 s per 1e6 rows).
    memory_rows: int = 2**19
    # The jerk-limited planner's own tunables.
    jerk: JerkSettings = JerkSettings()


DEFAULT_PLANNER = PlannerSettings()
