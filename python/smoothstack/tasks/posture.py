"""PostureTask: every actuated joint driven to a reference configuration."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..exceptions import InvalidInputError
from ..robot import Robot, _as_vector
from .joint import JointSpaceTask

__all__ = ["PostureTask"]


class PostureTask(JointSpaceTask):
    """Drive the actuated joints (not the free flyer) to a target configuration.

        e = difference(q*, q)[v_indices],    J = I_nv[v_indices]  (= [0 I] with a free flyer)

    ``dim = len(robot.v_indices)`` (``nv − 6`` with a free flyer); rows follow
    ``robot.v_indices``. For joints whose tangent space is not Euclidean or SO(2),
    ``J`` uses Pinocchio's ``dDifference`` (see
    :class:`~smoothstack.tasks.joint.JointSpaceTask`). Units: rad or m; gain in 1/s.

    Args:
        name: Task name.
        robot: The robot.
        target: ``None`` (``robot.q0``, e.g. TALOS's half_sitting); a full configuration
            ``(nq,)`` (its free-flyer part is ignored); or the actuated coordinates
            ``(len(robot.q_indices),)``.
        gain: ``λ ≥ 0`` (1/s).
        feedforward: Optional ``(dim,)`` feedforward.
        damping: Optional per-level damping.

    Raises:
        InvalidInputError: An invalid target or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        target: Any = None,
        *,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = self._check_robot(robot)
        if not robot.joint_names:
            raise InvalidInputError(f"robot {robot.name!r} has no actuated joint")
        ids = [robot.joint_id(n) for n in robot.joint_names]
        super().__init__(name, robot, ids, gain=gain, feedforward=feedforward, damping=damping)
        if target is not None:
            self.set_target(target)

    @property
    def target(self) -> np.ndarray:
        """The target as a full configuration ``(nq,)`` (free-flyer part from ``q0``)."""
        return self._q_target.copy()

    @target.setter
    def target(self, value: Any) -> None:
        self.set_target(value)

    def set_target(self, target: Any) -> None:
        """Set the target: a full ``(nq,)`` configuration or the actuated coordinates."""
        robot = self.robot
        shape = np.shape(target) if not isinstance(target, (str, bytes)) else None
        if shape == (robot.nq,):
            full = _as_vector(target, robot.nq, f"target of task {self.name!r}")
            values = full[self._q_cols]
        else:
            values = _as_vector(target, len(self._q_cols), f"target of task {self.name!r}")
        self._set_joint_values(values)

    def _repr_fields(self) -> str:
        return f"joints={len(self._joint_names)}"
