"""PostureTask: every actuated joint driven to a reference configuration."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core
from .._convert import vector
from .base import TaskArguments, check_robot

__all__ = ["PostureTask"]


class PostureTask(TaskArguments, _core.PostureTask):
    """Drive the actuated joints (not the free flyer) to a target configuration.

    Computed in C++: ``e = difference(q*, q)[v_indices]``, ``J = I_nv[v_indices]`` (``[0 I]``
    with a free flyer; Pinocchio's ``dDifference`` for joints whose tangent space is not
    Euclidean or SO(2)). ``dim = len(robot.v_indices)`` (``nv − 6`` with a free flyer).
    Units: rad or m; gain in 1/s.

    Args:
        name: Task name.
        robot: The robot.
        target: ``None`` (``robot.q0``, e.g. TALOS's half_sitting); a full configuration
            ``(nq,)`` (its free-flyer part is ignored); or the actuated coordinates
            ``(len(robot.q_indices),)``.
        gain, feedforward, damping: As in :class:`~smoothstack.tasks.Task`.

    Raises:
        InvalidInputError: An invalid target or gain, or a robot without actuated joints.
    """

    def __init__(
        self,
        name: str,
        robot: Any,
        target: Any = None,
        *,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = check_robot(robot)
        self._init_task(name, robot, None, gain=gain, feedforward=feedforward, damping=damping)
        if target is not None:
            self.set_target(target)

    @property
    def target(self) -> np.ndarray:
        """The target as a full configuration ``(nq,)`` (free-flyer part from ``q0``)."""
        return self.target_configuration

    @target.setter
    def target(self, value: Any) -> None:
        self.set_target(value)

    def set_target(self, target: Any) -> None:
        """Set the target: a full ``(nq,)`` configuration or the actuated coordinates."""
        robot = self.robot
        shape = np.shape(target) if not isinstance(target, (str, bytes)) else None
        if shape == (robot.nq,):
            values = vector(target, robot.nq, f"target of task {self.name!r}")[self.q_indices]
        else:
            values = vector(target, len(self.q_indices), f"target of task {self.name!r}")
        self._set_joint_values(values)

    def _repr_fields(self) -> str:
        return f"joints={len(self.joints)}"
