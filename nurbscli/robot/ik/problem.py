"""One IK problem: the robot, its criterion, its task and the solver settings, as one value."""

from __future__ import annotations

from dataclasses import dataclass

from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.orientation import OrientationTask
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.model import POSITION_TASK, Robot


@dataclass(frozen=True, kw_only=True, eq=False)
class Problem:
    """What every step of the IK needs besides the points.

    Attributes
    ----------
    robot : Robot
    crit : Criterion, built with ``settings``' barrier margin and weight
    settings : IKSettings
    task : OrientationTask, the orientation rows (kind 'position': none)
    task_components : tuple of str, the task as in Robot.task

    The task has m = 3 + task.rows constraints (multipliers: m rows); a
    point's target is k = 3 rows (position) or 12 (position and the
    commanded frame n's columns, see :mod:`~nurbscli.robot.ik.targets`).
    """

    robot: Robot
    crit: Criterion
    settings: IKSettings
    task: OrientationTask
    task_components: tuple[str, ...] = POSITION_TASK

    @classmethod
    def of(
        cls, robot: Robot, settings: IKSettings | None = None, task: tuple[str, ...] | None = None
    ) -> Problem:
        """The problem of ``robot`` with ``settings`` (default IKSettings())
        and ``task`` (default position only)."""
        settings = IKSettings() if settings is None else settings
        crit = Criterion.of(robot, settings)
        task = POSITION_TASK if task is None else tuple(task)
        return cls(
            robot=robot,
            crit=crit,
            settings=settings,
            task=OrientationTask.of(robot, task, crit.reach),
            task_components=task,
        )

    @property
    def m(self) -> int:
        """Task constraints (rows of J, of the multipliers)."""
        return 3 + self.task.rows

    @property
    def k(self) -> int:
        """Rows of a point's target."""
        return 3 if self.task.rows == 0 else 12

    @property
    def sigma_tol(self) -> float:
        """[m/rad] smallest singular value of a regular point's task Jacobian
        (the orientation rows scaled to lengths)."""
        rel = self.settings.singular_sigma_rel
        if self.task.rows:
            rel = self.settings.pose_singular_sigma_rel
        return rel * self.crit.reach

    @property
    def sigma_diagnose(self) -> float:
        """[m/rad] below which a failed continuation is called singular:
        singular_diagnose_factor x sigma_tol for a position task, capped at
        3 x sigma_tol with orientation rows (their bound is already wide)."""
        factor = self.settings.singular_diagnose_factor
        return (min(factor, 3.0) if self.task.rows else factor) * self.sigma_tol
