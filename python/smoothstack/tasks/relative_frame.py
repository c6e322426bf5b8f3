"""RelativeFrameTask: the pose of a frame A in a frame B driven to a target."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError
from ..robot import Robot
from .base import Task, as_se3, current_placement, parse_mask
from .frame import offset_placement

__all__ = ["RelativeFrameTask"]


class RelativeFrameTask(Task):
    """Drive the pose of frame A relative to frame B, ``T_BA = T_B⁻¹ T_A``, to ``T*``.

    The error is the SE(3) logarithm ``e = log6(T*⁻¹ T_BA)`` (rows
    ``[v; ω]``, in the target's axes; m and rad). With the LOCAL frame Jacobians ``J_A``,
    ``J_B`` (``δT_X = T_X exp(J_X δq)``), to first order

        T_BA(q ⊕ δq) = T_BA · exp((J_A − Ad(T_BA⁻¹) J_B) δq)

    so

        J = Jlog6(T*⁻¹ T_BA) · (J_A − Ad(T_BA⁻¹) J_B).

    The task is invariant to motions that move A and B together (e.g. the free flyer
    for two frames of the same robot), which is why it suits bimanual holding.

    Args:
        name: Task name.
        robot: The robot.
        frame: Frame A (the one that moves), name or id.
        reference_frame: Frame B (the one the pose is measured in), name or id.
        target: ``pin.SE3`` or ``(4, 4)``: the desired ``T_BA``. ``None``: the current
            relative placement (at ``robot.q``, or ``robot.q0`` before the first update).
        mask: Axis selection of the 6 rows (see :func:`~smoothstack.tasks.base.parse_mask`).
        gain: ``λ ≥ 0`` (1/s).
        feedforward: Optional ``(dim,)`` feedforward.
        damping: Optional per-level damping.

    Raises:
        UnknownNameError: An unknown frame.
        InvalidInputError: A frame relative to itself, an invalid target, mask or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        frame: str | int,
        reference_frame: str | int,
        target: Any = None,
        *,
        mask: Any = None,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = self._check_robot(robot)
        self._frame_id = robot.frame_id(frame)
        self._reference_id = robot.frame_id(reference_frame)
        if self._frame_id == self._reference_id:
            raise InvalidInputError("a RelativeFrameTask needs two different frames")
        self._frame = str(robot.model.frames[self._frame_id].name)
        self._reference_frame = str(robot.model.frames[self._reference_id].name)
        self._mask = parse_mask(mask)
        self._mask.flags.writeable = False
        self._rows = np.flatnonzero(self._mask)
        super().__init__(
            name, robot, len(self._rows), gain=gain, feedforward=feedforward, damping=damping
        )
        self._target = self._current_relative() if target is None else as_se3(target)

    def _current_relative(self) -> pin.SE3:
        ta = current_placement(self.robot, self._frame_id)
        tb = current_placement(self.robot, self._reference_id)
        return tb.actInv(ta)

    @property
    def frame(self) -> str:
        """Frame A's name."""
        return self._frame

    @property
    def reference_frame(self) -> str:
        """Frame B's name."""
        return self._reference_frame

    @property
    def mask(self) -> np.ndarray:
        """The 6 selected axes (read-only)."""
        return self._mask

    @property
    def target(self) -> pin.SE3:
        """The desired ``T_BA`` (a copy)."""
        return pin.SE3(self._target)

    @target.setter
    def target(self, value: Any) -> None:
        self._target = as_se3(value)

    def set_target(self, target: Any) -> None:
        """Set the desired ``T_BA`` (``pin.SE3`` or ``(4, 4)`` matrix)."""
        self._target = as_se3(target)

    def set_target_from_current(self, offset: Any = None, reference: str = "local") -> pin.SE3:
        """Set the target to the current ``T_BA``, optionally offset.

        Args:
            offset: ``None``, a ``pin.SE3``, a ``(4, 4)`` matrix or a translation ``(3,)``.
            reference: ``"local"``: ``T* = T_BA·offset`` (in A's axes); ``"world"``: here
                the axes of B, ``T* = (R_o R_BA, p_BA + p_o)``.

        Returns:
            The new target (a copy).
        """
        self._target = offset_placement(self._current_relative(), offset, reference)
        return pin.SE3(self._target)

    def _relative(self, robot: Robot) -> pin.SE3:
        return robot.frame_placement(self._reference_id).actInv(
            robot.frame_placement(self._frame_id)
        )

    def compute_error(self, robot: Robot | None = None) -> np.ndarray:
        """Return the selected rows of ``log6(T*⁻¹ T_BA)`` (m, rad), shape ``(dim,)``."""
        robot = self._resolve(robot)
        err = pin.log6(self._target.actInv(self._relative(robot))).vector
        return np.asarray(err, dtype=np.float64)[self._rows]

    def compute_jacobian(self, robot: Robot | None = None) -> np.ndarray:
        """Return the selected rows of ``∂e/∂q``, shape ``(dim, nv)``."""
        robot = self._resolve(robot)
        rel = self._relative(robot)
        ja = robot.frame_jacobian(self._frame_id, pin.LOCAL)
        jb = robot.frame_jacobian(self._reference_id, pin.LOCAL)
        jrel = ja - rel.inverse().action @ jb
        return (pin.Jlog6(self._target.actInv(rel))[self._rows]) @ jrel

    def _repr_fields(self) -> str:
        return f"frame={self._frame!r}, reference_frame={self._reference_frame!r}"
