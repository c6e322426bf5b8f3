"""RelativeFrameTask: the pose of a frame A in a frame B driven to a target."""

from __future__ import annotations

from typing import Any

from .. import _core
from .base import PoseTarget, TaskArguments, check_robot, parse_mask

__all__ = ["RelativeFrameTask"]


class RelativeFrameTask(PoseTarget, TaskArguments, _core.RelativeFrameTask):
    """Drive the pose of frame A relative to frame B, ``T_BA = T_B⁻¹ T_A``, to ``T*``.

    Computed in C++. The error is ``e = log6(T*⁻¹ T_BA)`` (rows ``[v; ω]``, in the target's
    axes; m and rad). With the LOCAL frame Jacobians ``J_A``, ``J_B``,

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
        gain, feedforward, damping: As in :class:`~smoothstack.tasks.Task`.

    Raises:
        UnknownNameError: An unknown frame.
        InvalidInputError: A frame relative to itself, an invalid target, mask or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Any,
        frame: str | int,
        reference_frame: str | int,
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
            robot.frame_name(frame),
            robot.frame_name(reference_frame),
            self._homogeneous(target),
            parse_mask(mask).tolist(),
            gain=gain,
            feedforward=feedforward,
            damping=damping,
        )

    def _repr_fields(self) -> str:
        return f"frame={self.frame!r}, reference_frame={self.reference_frame!r}"
