"""The IK's tunables as one value: :class:`IKSettings`.

Every tolerance, target, step and size the IK uses is a field here, with the
reason for its default; a solve takes them as one argument
(``solve_path(robot, s, x, settings=IKSettings(...))``) and records them on
its :class:`~nurbscli.robot.ik.JointPath`, so :func:`~nurbscli.robot.ik.joints_at`
polishes the setpoints with the same ones.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class IKSettings:
    """Tolerances, targets and sizes of the IK (SI units; fractions of a
    joint range where so named).

    Attributes
    ----------
    position_tol, optimality_tol : float [m], [range-normalized]
        Acceptance: the tool-point position residual and the optimality
        residual (the criterion's Lagrangian gradient in range-normalized
        joint units) that every grid point and setpoint must meet. 1e-9 m is
        1000x below the 2 um chord tolerance of the paper and keeps second
        differences at 2 ms far below 1 rad/s^2.
    orientation_tol : float [rad]
        Acceptance of the orientation residual (the controlled components of
        the rotation from the commanded to the reached tool frame) where the
        task has orientation components: the same 1e-9 as the position (1e-9
        rad is 1e-9 m at 1 m from the tool point).
    newton_position_target, newton_optimality_target : float
        Newton stops when both residuals are below these (the orientation
        residual below the position target, in rad): quadratic convergence
        gets there in one step from 1e-7, and the 1000x margin under the
        acceptance tolerances keeps the joint path free of iteration noise.
    newton_max_iter : int
        Newton iterations per solve; a continuation step from a secant
        predictor needs 2-4, anything that has not converged after 10 is a
        failed step that is retried with sub-steps.
    barrier_margin : float [fraction of the range]
        The joint-limit barrier is zero (with three zero derivatives) farther
        than this from a limit, so the optimum at the home pose is home itself.
    barrier_weight : float
        The barrier's weight against 1/2 ((q - home)/range)^2: strong enough
        to hold a joint off its limit against the task constraint, weak
        enough to bend the optimum only inside the margin.
    max_step_fraction : float [fraction of the range]
        Largest joint move per continuation step or Newton iteration; a
        bigger one is a branch jump and is retried with sub-steps (a 16 mm
        skeleton step normally moves a joint < 1 % of its range). Newton
        iterations may move twice this.
    fraction_to_boundary : float
        A Newton step goes at most this share of the way to a joint limit.
    skeleton_step : float [m]
        Skeleton spacing of the continuation along the path: the skeleton is
        tracked step by step, the grid points between are interpolated from
        it (error ~ 5 h^4 q'''' / 384 ~ 1e-10 rad) and polished by one Newton
        step.
    lane_steps, single_lane_steps : int
        Skeleton steps per lane of the vectorized sweep (lanes are swept
        together and chained by a consistency check); a single lane up to
        ``single_lane_steps``.
    homotopy_step : float [m]
        Step of the straight-line continuations from the home pose (to the
        path start, and to each lane start); failed steps are halved up to
        ``substep_levels`` times.
    consistency_tol : float [fraction of the range]
        Two optima at the same point are the same branch when they agree to
        this (distinct branches differ by O(0.1)).
    polish_jump_tol : float [fraction of the range]
        A polished grid point or setpoint may move at most this far from its
        interpolated guess (guesses are ~1e-10 off).
    singular_sigma_rel : float
        Task Jacobian smallest singular value, relative to the robot's reach,
        below which a point is singular: joint speeds of 1e6 x the path speed
        per reach, and a KKT condition number ~1e12 that leaves no digits for
        1e-9.
    pose_singular_sigma_rel : float
        With orientation rows, the same bound (relative to the reach, the
        orientation rows scaled to lengths by it): a wrist or shoulder
        singularity lies inside the workspace, and a path passing this close
        to one turns joints by up to ~1 / (this x reach) rad per metre of
        path (100 rad/m: 0.1 rad per 1 mm grid step, more than the grid
        resolves and than any joint speed limit allows at a useful feed);
        the shipped 6- and 7-axis arms keep above 0.1 in normal poses.
    singular_diagnose_factor : float
        A failed continuation is reported as a singularity when the task
        Jacobian's smallest singular value at the closest reachable joints
        (or at the last good ones, with orientation rows) is below this
        many times the singularity bound (1000 for a position task: where
        the joint path cannot follow before the point itself is singular).
    polish_position_target, polish_optimality_target : float
        joints_at accepts an interpolated setpoint without a Newton step when
        both residuals are below these (100x under the acceptance
        tolerances): the Hermite error on a 1 mm grid is a smooth
        ~1e-12..1e-10 bump per interval, 1e-11 rad of it is 2.5e-6 rad/s^2 at
        a 2 ms period.
    singular_feed_fraction : float
        The joint-limited feed below which a path counts as singular, as a
        fraction of the Cartesian speed limit.
    newton_block : int
        Points per vectorized Newton block: (N,) temporaries of 64 kB, so a
        step's working set (a few hundred of them) stays in the caches and is
        reused from block to block; larger blocks are slower, smaller ones pay
        numpy's per-call overhead.
    sens_residual : float
        The sensitivity dq/ds is taken from a Newton step's factors when the
        step started this close to the solution (m and optimality units): the
        factors then differ from those at the solution by ~1e-8 relative.
    trig_step : float [rad]
        Largest Newton step for which cos/sin are advanced by the addition
        formulas instead of recomputed (Taylor truncation d^6/720 < 2e-21).
    substep_levels : int
        Sub-step levels (2, 4, ..., 2^levels sub-steps) for a failed
        continuation step.
    substep_newton_iter : int
        Newton iterations per sub-step of a failed continuation step (4x
        ``newton_max_iter``): near a singularity Newton's quadratic basin
        shrinks and it needs more.
    guess_margin : float [fraction of the range]
        Continuation predictors are clipped this far inside the limits (the
        barrier is steep there; a guess on a limit would have no gradient).
    lm_iterations : int
        Iterations of the Levenberg-Marquardt that measures how far a failing
        point is missed (one point, only on the error path).
    """

    position_tol: float = 1e-9
    optimality_tol: float = 1e-9
    orientation_tol: float = 1e-9
    newton_position_target: float = 1e-12
    newton_optimality_target: float = 1e-12
    newton_max_iter: int = 10
    barrier_margin: float = 0.05
    barrier_weight: float = 1e-2
    max_step_fraction: float = 0.05
    fraction_to_boundary: float = 0.9
    skeleton_step: float = 8e-3
    lane_steps: int = 16
    single_lane_steps: int = 64
    homotopy_step: float = 5e-2
    consistency_tol: float = 1e-6
    polish_jump_tol: float = 1e-3
    singular_sigma_rel: float = 1e-6
    pose_singular_sigma_rel: float = 1e-2
    singular_diagnose_factor: float = 1e3
    polish_position_target: float = 1e-11
    polish_optimality_target: float = 1e-11
    singular_feed_fraction: float = 1e-3
    newton_block: int = 1 << 13
    sens_residual: float = 1e-8
    trig_step: float = 1e-3
    substep_levels: int = 6
    substep_newton_iter: int = 40
    guess_margin: float = 1e-3
    lm_iterations: int = 500

    def __post_init__(self) -> None:
        from nurbscli.errors import InputError

        for name, value in vars(self).items():
            ok = isinstance(value, int | float) and not isinstance(value, bool) and value > 0
            if not ok or value != value or value == float("inf"):
                raise InputError(f"IK setting {name} = {value!r}", expected="a finite number > 0")
        for name in (
            "newton_max_iter",
            "lane_steps",
            "single_lane_steps",
            "newton_block",
            "substep_levels",
            "substep_newton_iter",
            "lm_iterations",
        ):
            if not isinstance(getattr(self, name), int):
                raise InputError(
                    f"IK setting {name} = {getattr(self, name)!r}", expected="an integer"
                )
