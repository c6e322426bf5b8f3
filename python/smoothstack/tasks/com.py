"""ComTask: the center of mass driven to a target position."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core
from .._convert import readonly, vector
from .base import TaskArguments, check_robot, parse_mask

__all__ = ["ComTask"]


class ComTask(TaskArguments, _core.ComTask):
    """Drive the center of mass ``c(q)`` (world frame) to ``c*``.

    Computed in C++: ``e = (c − c*)[mask]``, ``J = J_com[mask]``, with ``J_com = ∂c/∂q``
    computed once per robot update, and only when a task needs it. Units: m; gain in 1/s.

    Args:
        name: Task name.
        robot: The robot.
        target: ``(3,)`` position in the world (m). ``None``: the current CoM (at
            ``robot.q``, or ``robot.q0`` before the first update).
        mask: Axes of ``"xyz"`` (e.g. ``"xy"`` to keep the CoM over the support polygon)
            or 3 booleans; ``dim`` is the number of axes.
        gain, feedforward (m/s), damping: As in :class:`~smoothstack.tasks.Task`.

    Raises:
        InvalidInputError: An invalid target, mask or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Any,
        target: Any = None,
        *,
        mask: Any = None,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = check_robot(robot)
        self._init_task(
            name,
            robot,
            None if target is None else vector(target, 3, f"target of task {name!r}"),
            parse_mask(mask, "xyz").tolist(),
            gain=gain,
            feedforward=feedforward,
            damping=damping,
        )

    @property
    def mask(self) -> np.ndarray:
        """The selected axes ``[x, y, z]`` (read-only)."""
        return readonly(self._mask, bool)

    @property
    def target(self) -> np.ndarray:
        """The target CoM ``(3,)`` in the world (m), all three axes (a copy)."""
        return self._target()

    @target.setter
    def target(self, value: Any) -> None:
        self._set_target(vector(value, 3, f"target of task {self.name!r}"))

    def set_target(self, target: Any) -> None:
        """Set the target CoM ``(3,)`` (m, world frame)."""
        self.target = target

    def set_target_from_current(self, offset: Any = None) -> np.ndarray:
        """Set the target to the current CoM plus an optional world offset ``(3,)`` (m).

        Returns:
            The new target (a copy).
        """
        com = self._current_com()
        if offset is not None:
            com = com + vector(offset, 3, "offset")
        self.target = com
        return self.target

    def _repr_fields(self) -> str:
        axes = "".join(a for a, m in zip("xyz", self.mask, strict=True) if m)
        return f"axes={axes!r}"
