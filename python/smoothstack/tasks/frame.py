"""FrameTask: the pose of a robot frame driven to a target placement."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError
from ..robot import Robot
from .base import Task, as_se3, current_placement, parse_mask

__all__ = ["FrameTask"]

_ERRORS = ("log6", "decoupled")


def offset_placement(current: pin.SE3, offset: Any, reference: str) -> pin.SE3:
    """Apply ``offset`` to the placement ``current``.

    Args:
        current: The placement ``T`` to offset.
        offset: A ``pin.SE3``, a ``(4, 4)`` homogeneous matrix, or a translation ``(3,)``.
        reference: ``"local"``: ``T·offset``, the offset expressed in the frame itself;
            ``"world"``: the offset expressed in world-aligned axes at the frame origin,
            ``(R_o R, p + p_o)`` — a world-axis displacement and a rotation about world
            axes that keeps the origin in place.

    Raises:
        InvalidInputError: An invalid offset or reference.
    """
    if reference not in ("local", "world"):
        raise InvalidInputError(f"reference must be 'local' or 'world', got {reference!r}")
    if offset is None:
        return pin.SE3(current)
    if not isinstance(offset, pin.SE3) and np.shape(offset) == (3,):
        arr = np.asarray(offset, dtype=np.float64)
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError("offset must be finite (got NaN or Inf)")
        off = pin.SE3(np.eye(3), arr)
    else:
        off = as_se3(offset, "offset")
    if reference == "local":
        return current * off
    return pin.SE3(off.rotation @ current.rotation, current.translation + off.translation)


class FrameTask(Task):
    """Drive the placement ``T(q) = (R, p)`` of a frame to a target ``T* = (R*, p*)``.

    Two error conventions (``error=``):

    * ``"log6"`` (pink, mink): ``e = log6(T*⁻¹ T) ∈ R⁶``, the
      twist ``[v; ω]`` taking ``T*`` to ``T`` in unit time, expressed in the target frame
      (equivalently the current frame, the twist being invariant under its own
      exponential). With the LOCAL frame Jacobian ``J_L`` (``δT = T exp(J_L δq)``):

          J = Jlog6(T*⁻¹ T) · J_L

      where ``J_log6`` is Pinocchio's ``Jlog6`` (the inverse right Jacobian of SE(3)).

    * ``"decoupled"`` (TSID, PlaCo): translation and rotation handled separately,

          e = [ p − p*          ]      J = [ R · J_L,v               ]
              [ log3(R*ᵀ R)     ]          [ Jlog3(R*ᵀ R) · J_L,ω    ]

      The position error is in world axes (m); the rotation error is the rotation vector
      of ``R*ᵀR`` in the target axes (rad). ``R · J_L,v`` is the LOCAL_WORLD_ALIGNED
      linear Jacobian; ``δR = R exp(J_L,ω δq)`` gives the ``Jlog3`` factor.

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
        gain: ``λ ≥ 0`` (1/s).
        feedforward: Optional ``(dim,)`` feedforward of the selected rows.
        damping: Optional per-level damping, ``None`` for the stack's.

    Raises:
        UnknownNameError: An unknown frame.
        InvalidInputError: An invalid target, error convention, mask or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        frame: str | int,
        target: Any = None,
        *,
        error: str = "log6",
        mask: Any = None,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = self._check_robot(robot)
        if error not in _ERRORS:
            raise InvalidInputError(f"error must be one of {_ERRORS}, got {error!r}")
        self._frame_id = robot.frame_id(frame)
        self._frame = str(robot.model.frames[self._frame_id].name)
        self._error = error
        self._mask = parse_mask(mask)
        self._mask.flags.writeable = False
        self._rows = np.flatnonzero(self._mask)
        super().__init__(
            name, robot, len(self._rows), gain=gain, feedforward=feedforward, damping=damping
        )
        if target is None:
            self._target = current_placement(robot, self._frame_id)
        else:
            self._target = as_se3(target)

    # ------------------------------------------------------------------ attributes
    @property
    def frame(self) -> str:
        """The frame's name."""
        return self._frame

    @property
    def frame_id(self) -> int:
        """The frame's Pinocchio id."""
        return self._frame_id

    @property
    def error(self) -> str:
        """The error convention, ``"log6"`` or ``"decoupled"``."""
        return self._error

    @property
    def mask(self) -> np.ndarray:
        """The 6 selected axes ``[x, y, z, roll, pitch, yaw]`` (read-only)."""
        return self._mask

    @property
    def target(self) -> pin.SE3:
        """The target placement in the world (a copy)."""
        return pin.SE3(self._target)

    @target.setter
    def target(self, value: Any) -> None:
        self._target = as_se3(value)

    def set_target(self, target: Any) -> None:
        """Set the target placement (``pin.SE3`` or ``(4, 4)`` matrix, world frame)."""
        self._target = as_se3(target)

    def set_target_from_current(self, offset: Any = None, reference: str = "local") -> pin.SE3:
        """Set the target to the current placement, optionally offset.

        Args:
            offset: ``None``, a ``pin.SE3``, a ``(4, 4)`` matrix or a translation ``(3,)``.
            reference: ``"local"``: ``T* = T·offset`` (offset in the frame's axes);
                ``"world"``: translation added in world axes and rotation applied about
                world axes at the frame origin, ``T* = (R_o R, p + p_o)``.

        Returns:
            The new target (a copy).
        """
        current = current_placement(self.robot, self._frame_id)
        self._target = offset_placement(current, offset, reference)
        return pin.SE3(self._target)

    # ------------------------------------------------------------------ evaluation
    def compute_error(self, robot: Robot | None = None) -> np.ndarray:
        """Return the selected rows of the pose error (m, rad), shape ``(dim,)``."""
        robot = self._resolve(robot)
        pose = robot.frame_placement(self._frame_id)
        if self._error == "log6":
            err = pin.log6(self._target.actInv(pose)).vector
        else:
            err = np.concatenate(
                (
                    pose.translation - self._target.translation,
                    pin.log3(self._target.rotation.T @ pose.rotation),
                )
            )
        return np.asarray(err, dtype=np.float64)[self._rows]

    def compute_jacobian(self, robot: Robot | None = None) -> np.ndarray:
        """Return the selected rows of ``∂e/∂q``, shape ``(dim, nv)``."""
        robot = self._resolve(robot)
        pose = robot.frame_placement(self._frame_id)
        jac = robot.frame_jacobian(self._frame_id, pin.LOCAL)
        if self._error == "log6":
            full = pin.Jlog6(self._target.actInv(pose)) @ jac
            return full[self._rows]
        out = np.empty((self.dim, jac.shape[1]))
        lin = self._rows[self._rows < 3]
        ang = self._rows[self._rows >= 3] - 3
        if lin.size:
            out[: lin.size] = (pose.rotation @ jac[:3])[lin]
        if ang.size:
            jlog = pin.Jlog3(self._target.rotation.T @ pose.rotation)
            out[lin.size :] = (jlog[ang]) @ jac[3:]
        return out

    def compute(self, robot: Robot | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(J, ė*)``, sharing the placement and its logarithm between them."""
        robot = self._resolve(robot)
        if self._error != "log6":
            return self.compute_jacobian(robot), self.compute_reference(robot)
        # The hot path of a control step: read the kinematics the robot computed once, with
        # no copy and no re-validation of the frame id (checked at construction).
        robot._require_update("FrameTask.compute")
        data = robot.data
        relative = self._target.actInv(data.oMf[self._frame_id])
        jac = pin.getFrameJacobian(robot.model, data, self._frame_id, pin.LOCAL)
        J = pin.Jlog6(relative) @ jac
        error = pin.log6(relative).vector
        if self.dim < 6:
            J, error = J[self._rows], error[self._rows]
        return J, self._reference_from_error(error)

    def _repr_fields(self) -> str:
        return f"frame={self._frame!r}, error={self._error!r}"
