"""One IK problem: the robot, its criterion and the solver settings, as one value."""

from __future__ import annotations

from dataclasses import dataclass

from nurbscli.robot.ik.criterion import Criterion
from nurbscli.robot.ik.settings import IKSettings
from nurbscli.robot.model import Robot


@dataclass(frozen=True, kw_only=True, eq=False)
class Problem:
    """What every step of the IK needs besides the points: the robot, the
    criterion and the settings.

    Attributes
    ----------
    robot : Robot
    crit : Criterion, built with ``settings``' barrier margin and weight
    settings : IKSettings
    """

    robot: Robot
    crit: Criterion
    settings: IKSettings

    @classmethod
    def of(cls, robot: Robot, settings: IKSettings | None = None) -> Problem:
        """The problem of ``robot`` with ``settings`` (default IKSettings())."""
        settings = IKSettings() if settings is None else settings
        return cls(robot=robot, crit=Criterion.of(robot, settings), settings=settings)

    @property
    def sigma_tol(self) -> float:
        """[m/rad] smallest singular value of a regular point's task Jacobian."""
        return self.settings.singular_sigma_rel * self.crit.reach
