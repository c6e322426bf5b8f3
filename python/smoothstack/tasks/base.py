"""The base class of the robot tasks.

A task ``i`` is a differentiable error ``e_i(q) ∈ R^m`` with its Jacobian
``J_i = ∂e_i/∂q`` taken in the tangent space (``e(q ⊕ δ) = e(q) + J δ + o(δ)``, with
``⊕`` Pinocchio's ``integrate``). The stack asks for the reference velocity of the
error

    ė* = −λ e + ė_ff,

so that a task realized exactly (``J q̇ = ė*``) converges as ``e(t) = e(0) exp(−λ t)``
when the feedforward is zero. The gain ``λ`` is in 1/s; the feedforward is in the
error's units per second.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .._convert import integer
from .._core import MAX_TASK_ROWS
from ..exceptions import InvalidInputError
from ..robot import Robot, _as_real, _as_vector

__all__ = ["Task", "parse_mask", "as_se3"]

_POSE_AXES = "xyzrpy"
_MASK_ALIASES = {
    "all": "xyzrpy",
    "pose": "xyzrpy",
    "position": "xyz",
    "translation": "xyz",
    "orientation": "rpy",
    "rotation": "rpy",
}


def parse_mask(mask: Any, axes: str = _POSE_AXES) -> np.ndarray:
    """Parse a per-axis selection into a boolean array of ``len(axes)`` entries.

    Args:
        mask: ``None`` (every axis), a sequence of ``len(axes)`` booleans, or a string of
            axis letters in the canonical order of ``axes``. For a pose (``axes="xyzrpy"``)
            the letters ``x y z`` are the translation rows and ``r p y`` the rotation rows;
            a ``y`` that follows ``z``, ``r`` or ``p`` is the yaw: ``"xy"`` is x and y,
            ``"ry"`` is roll and yaw, ``"zy"`` is z and yaw. Aliases: ``"position"`` and
            ``"translation"`` (``"xyz"``), ``"orientation"`` and ``"rotation"``
            (``"rpy"``), ``"all"`` and ``"pose"``.
        axes: The canonical axis letters.

    Returns:
        A boolean array with at least one ``True``.

    Raises:
        InvalidInputError: An invalid or empty selection.
    """
    n = len(axes)
    if mask is None:
        return np.ones(n, dtype=bool)
    if isinstance(mask, str):
        text = mask.strip().lower()
        if axes == _POSE_AXES:
            text = _MASK_ALIASES.get(text, text)
        elif text in ("all", "position"):
            text = axes
        out = np.zeros(n, dtype=bool)
        pos = 0  # letters must follow the canonical order; scan forward only
        for ch in text:
            k = axes.find(ch, pos)
            if k < 0:
                raise InvalidInputError(
                    f"invalid mask {mask!r}: letters must be a subsequence of {axes!r}"
                )
            out[k] = True
            pos = k + 1
    else:
        try:
            arr = np.asarray(mask)
        except (TypeError, ValueError):
            arr = np.asarray([None])
        is_int01 = np.issubdtype(arr.dtype, np.integer) and bool(np.isin(arr, (0, 1)).all())
        if arr.shape != (n,) or not (arr.dtype == bool or is_int01):
            raise InvalidInputError(
                f"mask must be {n} booleans or a string of {axes!r}, got {mask!r}"
            )
        out = arr.astype(bool)
    if not out.any():
        raise InvalidInputError(f"mask {mask!r} selects no axis")
    return out


def as_se3(value: Any, what: str = "target") -> pin.SE3:
    """Convert a ``pin.SE3`` or a ``(4, 4)`` homogeneous matrix to a checked ``pin.SE3`` copy.

    The rotation must be orthonormal with determinant 1 within 1e-6 and every entry finite.

    Raises:
        InvalidInputError: Any other type, shape or value.
    """
    if isinstance(value, pin.SE3):
        rot = np.array(value.rotation, dtype=np.float64)
        trans = np.array(value.translation, dtype=np.float64)
    else:
        if isinstance(value, (str, bytes)) or value is None:
            raise InvalidInputError(f"{what} must be a pin.SE3 or a (4, 4) matrix, got {value!r}")
        try:
            mat = np.array(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"{what} must be a pin.SE3 or a (4, 4) matrix, got {type(value).__name__}"
            ) from None
        if mat.shape != (4, 4):
            raise InvalidInputError(f"{what} must be a pin.SE3 or a (4, 4) matrix, got {mat.shape}")
        if not np.all(np.isfinite(mat)):
            raise InvalidInputError(f"{what} must be finite (got NaN or Inf)")
        if not np.allclose(mat[3], (0.0, 0.0, 0.0, 1.0), rtol=0.0, atol=1e-9):
            raise InvalidInputError(f"{what}: the last row of a homogeneous matrix is [0, 0, 0, 1]")
        rot, trans = mat[:3, :3], mat[:3, 3]
    if not (np.all(np.isfinite(rot)) and np.all(np.isfinite(trans))):
        raise InvalidInputError(f"{what} must be finite (got NaN or Inf)")
    if np.abs(rot.T @ rot - np.eye(3)).max() > 1e-6 or np.linalg.det(rot) < 0.0:
        raise InvalidInputError(f"{what} has a rotation that is not in SO(3)")
    return pin.SE3(rot.copy(), trans.copy())


def current_placement(robot: Robot, frame_id: int) -> pin.SE3:
    """The frame's placement at ``robot.q``, or at ``robot.q0`` before the first update.

    The ``q0`` case uses a scratch ``pin.Data``, so the robot's state is not touched.
    """
    if robot.is_updated:
        return robot.frame_placement(frame_id)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q0)
    return pin.SE3(data.oMf[frame_id])


class Task:
    """Base class of the robot tasks: the gain, feedforward and damping bookkeeping.

    Subclasses set :attr:`dim` and implement :meth:`compute_error` and
    :meth:`compute_jacobian`; this class implements :meth:`compute_reference`.

    Args:
        name: Unique name of the task in a stack (a non-empty string).
        robot: The robot whose kinematics the task reads.
        dim: Number of rows ``m`` of the task.
        gain: ``λ ≥ 0`` in 1/s.
        feedforward: Optional ``ė_ff``, shape ``(dim,)``, in error units per second.
        damping: Optional damping ``δ ≥ 0`` of this task's level (units of ``J²``);
            ``None`` uses the stack's.

    Raises:
        InvalidInputError: An invalid argument.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        dim: int,
        *,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        if not isinstance(name, str) or not name:
            raise InvalidInputError(f"a task name must be a non-empty string, got {name!r}")
        self._robot = self._check_robot(robot)
        self._name = name
        self._dim = integer(dim, "dim", 0, MAX_TASK_ROWS)
        self._gain = self._check_gain(gain)
        self._feedforward = self._check_feedforward(feedforward)
        self._damping = self._check_damping(damping)

    # ------------------------------------------------------------------ validation
    @staticmethod
    def _check_robot(robot: Any) -> Robot:
        if not isinstance(robot, Robot):
            raise InvalidInputError(
                f"a robot task needs a smoothstack.Robot, got {type(robot).__name__}"
            )
        return robot

    @staticmethod
    def _check_gain(gain: Any) -> float:
        g = _as_real(gain, "gain")
        if g < 0.0:
            raise InvalidInputError(f"gain must be >= 0, got {g}")
        return g

    def _check_feedforward(self, feedforward: Any) -> np.ndarray | None:
        if feedforward is None:
            return None
        ff = _as_vector(feedforward, self._dim, f"feedforward of task {self._name!r}")
        ff.flags.writeable = False
        return ff

    @staticmethod
    def _check_damping(damping: Any) -> float | None:
        if damping is None:
            return None
        d = _as_real(damping, "damping")
        if d < 0.0:
            raise InvalidInputError(f"damping must be >= 0, got {d}")
        return d

    def _resolve(self, robot: Robot | None) -> Robot:
        """The robot to evaluate on: ``self.robot`` or one sharing its model."""
        if robot is None or robot is self._robot:
            return self._robot
        if not isinstance(robot, Robot) or robot.model is not self._robot.model:
            raise InvalidInputError(
                f"task {self._name!r} was built for robot {self._robot.name!r}; "
                f"it cannot be evaluated on {robot!r}"
            )
        return robot

    # ------------------------------------------------------------------ attributes
    @property
    def name(self) -> str:
        """The task's name."""
        return self._name

    @property
    def robot(self) -> Robot:
        """The robot the task was built for."""
        return self._robot

    @property
    def dim(self) -> int:
        """Number of rows ``m`` of the error and of the Jacobian."""
        return self._dim

    @property
    def nv(self) -> int:
        """Number of Jacobian columns (the robot's ``nv``)."""
        return self._robot.nv

    @property
    def gain(self) -> float:
        """``λ ≥ 0`` (1/s) in ``ė* = −λ e + ė_ff``."""
        return self._gain

    @gain.setter
    def gain(self, value: float) -> None:
        self._gain = self._check_gain(value)

    @property
    def feedforward(self) -> np.ndarray | None:
        """The feedforward ``ė_ff``, shape ``(dim,)``, or ``None`` (zero); read-only array."""
        return self._feedforward

    @feedforward.setter
    def feedforward(self, value: Any) -> None:
        self._feedforward = self._check_feedforward(value)

    @property
    def damping(self) -> float | None:
        """Damping ``δ ≥ 0`` of the task's level, or ``None`` for the stack's."""
        return self._damping

    @damping.setter
    def damping(self, value: float | None) -> None:
        self._damping = self._check_damping(value)

    # ------------------------------------------------------------------ evaluation
    def compute_error(self, robot: Robot | None = None) -> np.ndarray:
        """Return the error ``e(q)``, shape ``(dim,)``, at the robot's last update."""
        raise NotImplementedError

    def compute_jacobian(self, robot: Robot | None = None) -> np.ndarray:
        """Return ``J = ∂e/∂q`` in the tangent space, shape ``(dim, nv)``."""
        raise NotImplementedError

    def compute_reference(self, robot: Robot | None = None) -> np.ndarray:
        """Return ``ė* = −λ e + ė_ff``, shape ``(dim,)``.

        Args:
            robot: The robot, already updated at the current ``q``; defaults to
                :attr:`robot`.
        """
        return self._reference_from_error(self.compute_error(robot))

    def compute(self, robot: Robot | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(J, ė*)`` together: what the stack reads at each step.

        Subclasses override it when the Jacobian and the error share work (a frame's
        placement, its SE(3) logarithm); the result equals
        ``(compute_jacobian(robot), compute_reference(robot))``.
        """
        return self.compute_jacobian(robot), self.compute_reference(robot)

    def _reference_from_error(self, error: np.ndarray) -> np.ndarray:
        ref = -self._gain * error
        if self._feedforward is not None:
            ref = ref + self._feedforward
        return ref

    def _repr_fields(self) -> str:
        return ""

    def __repr__(self) -> str:
        extra = self._repr_fields()
        extra = f", {extra}" if extra else ""
        return (
            f"{type(self).__name__}(name={self._name!r}{extra}, dim={self._dim}, "
            f"gain={self._gain:g})"
        )
