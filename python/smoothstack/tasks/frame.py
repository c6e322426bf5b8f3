"""FrameTask: the pose of a robot frame driven to a target placement."""

from __future__ import annotations

from typing import Any

from .. import _core
from ..exceptions import InvalidInputError
from .base import PoseTarget, TaskArguments, check_robot, offset_placement, parse_mask

__all__ = ["FrameTask", "offset_placement"]

_ERRORS = ("log6", "decoupled")


class FrameTask(PoseTarget, TaskArguments, _core.FrameTask):
    """Drive the placement ``T(q) = (R, p)`` of a frame to a target ``T* = (R*, p*)``.

    Computed in C++ (``smoothstack::FrameTask``). Two error conventions (``error=``):

    * ``"log6"`` (pink, mink): ``e = log6(T*⁻¹ T) ∈ R⁶``, the twist ``[v; ω]`` taking ``T*``
      to ``T`` in unit time, in the target frame. With the LOCAL frame Jacobian ``J_L``
      (``δT = T exp(J_L δq)``): ``J = Jlog6(T*⁻¹ T) · J_L``.
    * ``"decoupled"`` (TSID, PlaCo): ``e = [p − p*; log3(R*ᵀ R)]`` and
      ``J = [R · J_L,v; Jlog3(R*ᵀ R) · J_L,ω]``: the position error in world axes (m), the
      rotation error in the target axes (rad).

    Rows are ``[x, y, z, roll, pitch, yaw]`` = ``[linear; angular]``; ``mask`` keeps a
    subset (see :func:`smoothstack.tasks.base.parse_mask`) and ``dim`` is its size. Units:
    e in m (linear rows) and rad (angular rows), gain in 1/s.

    Args:
        name: Task name.
        robot: The robot.
        frame: Frame name (or id), checked now.
        target: ``pin.SE3`` or ``(4, 4)`` matrix in the world frame. ``None``: the frame's
            current placement (at ``robot.q``, or ``robot.q0`` before the first update).
        error: ``"log6"`` or ``"decoupled"``.
        mask: Axis selection, e.g. ``"xyz"``, ``"rpy"``, ``"position"``, 6 booleans.
        gain, feedforward (selected rows), damping: As in :class:`~smoothstack.tasks.Task`.

    Raises:
        UnknownNameError: An unknown frame.
        InvalidInputError: An invalid target, error convention, mask or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Any,
        frame: str | int,
        target: Any = None,
        *,
        error: str = "log6",
        mask: Any = None,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = check_robot(robot)
        if error not in _ERRORS:
            raise InvalidInputError(f"error must be one of {_ERRORS}, got {error!r}")
        self._init_task(
            name,
            robot,
            robot.frame_name(frame),
            self._homogeneous(target),
            error,
            parse_mask(mask).tolist(),
            gain=gain,
            feedforward=feedforward,
            damping=damping,
        )

    def _repr_fields(self) -> str:
        return f"frame={self.frame!r}, error={self.error!r}"
