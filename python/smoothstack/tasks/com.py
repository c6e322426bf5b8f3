"""ComTask: the center of mass driven to a target position."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..robot import Robot, _as_vector
from .base import Task, parse_mask

__all__ = ["ComTask"]


class ComTask(Task):
    """Drive the center of mass ``c(q)`` (world frame) to ``c*``.

        e = (c − c*)[mask],    J = J_com[mask]

    with ``J_com = ∂c/∂q`` from ``pin.jacobianCenterOfMass`` (via
    :meth:`~smoothstack.robot.Robot.com_jacobian`, computed once per robot update).
    Units: m; gain in 1/s.

    Args:
        name: Task name.
        robot: The robot.
        target: ``(3,)`` position in the world (m). ``None``: the current CoM (at
            ``robot.q``, or ``robot.q0`` before the first update).
        mask: Axes of ``"xyz"`` (e.g. ``"xy"`` to keep the CoM over the support polygon)
            or 3 booleans; ``dim`` is the number of axes.
        gain: ``λ ≥ 0`` (1/s).
        feedforward: Optional ``(dim,)`` feedforward (m/s).
        damping: Optional per-level damping.

    Raises:
        InvalidInputError: An invalid target, mask or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        target: Any = None,
        *,
        mask: Any = None,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = self._check_robot(robot)
        self._mask = parse_mask(mask, "xyz")
        self._mask.flags.writeable = False
        self._rows = np.flatnonzero(self._mask)
        super().__init__(
            name, robot, len(self._rows), gain=gain, feedforward=feedforward, damping=damping
        )
        self._target = self._current_com() if target is None else self._check_target(target)

    def _check_target(self, target: Any) -> np.ndarray:
        out = _as_vector(target, 3, f"target of task {self.name!r}")
        out.flags.writeable = False
        return out

    def _current_com(self) -> np.ndarray:
        robot = self.robot
        if robot.is_updated:
            return robot.com()
        # A scratch Data keeps the robot's state untouched.
        return np.array(pin.centerOfMass(robot.model, robot.model.createData(), robot.q0))

    @property
    def mask(self) -> np.ndarray:
        """The selected axes ``[x, y, z]`` (read-only)."""
        return self._mask

    @property
    def target(self) -> np.ndarray:
        """The target CoM ``(3,)`` in the world (m), all three axes (a copy)."""
        return self._target.copy()

    @target.setter
    def target(self, value: Any) -> None:
        self._target = self._check_target(value)

    def set_target(self, target: Any) -> None:
        """Set the target CoM ``(3,)`` (m, world frame)."""
        self._target = self._check_target(target)

    def set_target_from_current(self, offset: Any = None) -> np.ndarray:
        """Set the target to the current CoM plus an optional world offset ``(3,)`` (m).

        Returns:
            The new target (a copy).
        """
        com = self._current_com()
        if offset is not None:
            com = com + _as_vector(offset, 3, "offset")
        self._target = self._check_target(com)
        return self._target.copy()

    def compute_error(self, robot: Robot | None = None) -> np.ndarray:
        """Return ``(c − c*)`` on the selected axes (m), shape ``(dim,)``."""
        robot = self._resolve(robot)
        return (robot.com() - self._target)[self._rows]

    def compute_jacobian(self, robot: Robot | None = None) -> np.ndarray:
        """Return the selected rows of the CoM Jacobian, shape ``(dim, nv)``."""
        robot = self._resolve(robot)
        return robot.com_jacobian()[self._rows]

    def _repr_fields(self) -> str:
        axes = "".join(a for a, m in zip("xyz", self._mask, strict=True) if m)
        return f"axes={axes!r}"
