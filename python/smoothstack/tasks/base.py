"""The base of the robot tasks.

A task ``i`` is a differentiable error ``e_i(q) ∈ R^m`` with its Jacobian
``J_i = ∂e_i/∂q`` taken in the tangent space (``e(q ⊕ δ) = e(q) + J δ + o(δ)``, with
``⊕`` Pinocchio's ``integrate``). The stack asks for the reference velocity of the
error

    ė* = −λ e + ė_ff,

so that a task realized exactly (``J q̇ = ė*``) converges as ``e(t) = e(0) exp(−λ t)``
when the feedforward is zero. The gain ``λ`` is in 1/s; the feedforward is in the
error's units per second.

The tasks of this package are C++ classes (``smoothstack._core``) computed inside the
stack's step, with no Python call; the classes here only convert arguments (``pin.SE3``,
masks given as strings) at the boundary. :class:`Task` is the base for a task written in
Python: it implements ``compute_error()`` and ``compute_jacobian()``, which the C++ stack
calls back at every step — the slower path, for prototypes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .. import _core
from .._convert import readonly
from ..exceptions import InvalidInputError

__all__ = ["PoseTarget", "Task", "TaskArguments", "parse_mask", "as_se3", "offset_placement"]

_POSE_AXES = "xyzrpy"
_MASK_ALIASES = {
    "all": "xyzrpy",
    "pose": "xyzrpy",
    "position": "xyz",
    "translation": "xyz",
    "linear": "xyz",
    "orientation": "rpy",
    "rotation": "rpy",
    "angular": "rpy",
}
# Axis names of a pose, one token each (no letter means two things): the translation rows,
# then the rotation rows about x, y, z (roll, pitch, yaw).
_POSE_TOKENS = {
    "x": 0,
    "y": 1,
    "z": 2,
    "rx": 3,
    "ry": 4,
    "rz": 5,
    "roll": 3,
    "pitch": 4,
    "yaw": 5,
}


def _tokens(mask: Any) -> list[str] | None:
    """The axis names of a list of names, or of a string of names separated by blanks or commas.

    ``"x y rz"`` and ``["x", "yaw"]`` are names; None for any other form.
    """
    if isinstance(mask, str):
        if not any(c in mask for c in " ,"):
            return None
        return [t for t in mask.replace(",", " ").lower().split() if t]
    if isinstance(mask, (list, tuple)) and mask and all(isinstance(t, str) for t in mask):
        return [t.strip().lower() for t in mask]
    return None


def parse_mask(mask: Any, axes: str = _POSE_AXES) -> np.ndarray:
    """Parse a per-axis selection into a boolean array of ``len(axes)`` entries.

    Args:
        mask: ``None`` (every axis), a sequence of ``len(axes)`` booleans, axis names, or a
            string of axis letters in the canonical order of ``axes``. Axis names (a pose
            only), in any order: a list, or a string separated by blanks or commas, of
            ``x y z`` (translation) and ``rx ry rz`` or ``roll pitch yaw`` (rotation), e.g.
            ``"x y rz"``. Letters: for a pose (``axes="xyzrpy"``) ``x y z`` are the
            translation rows and ``r p y`` the rotation rows; a ``y`` that follows ``z``,
            ``r`` or ``p`` is the yaw: ``"xy"`` is x and y, ``"ry"`` is roll and yaw, ``"zy"``
            is z and yaw (the names say it without the rule). Aliases: ``"position"``,
            ``"translation"`` and ``"linear"`` (``"xyz"``), ``"orientation"``, ``"rotation"``
            and ``"angular"`` (``"rpy"``), ``"all"`` and ``"pose"``.
        axes: The canonical axis letters.

    Returns:
        A boolean array with at least one ``True``.

    Raises:
        InvalidInputError: An invalid or empty selection.
    """
    n = len(axes)
    if mask is None:
        return np.ones(n, dtype=bool)
    names = _tokens(mask) if axes == _POSE_AXES else None
    if names is not None:
        out = np.zeros(n, dtype=bool)
        for name in names:
            if name not in _POSE_TOKENS:
                raise InvalidInputError(
                    f"invalid mask {mask!r}: {name!r} is not an axis name "
                    f"(expected some of {', '.join(_POSE_TOKENS)})"
                )
            if out[_POSE_TOKENS[name]]:
                raise InvalidInputError(f"invalid mask {mask!r}: {name!r} given twice")
            out[_POSE_TOKENS[name]] = True
        return out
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
                hint = (
                    f", axis names ({' '.join(_POSE_TOKENS)}), one of "
                    f"{', '.join(_MASK_ALIASES)}, or {n} booleans"
                    if axes == _POSE_AXES
                    else f", or {n} booleans"
                )
                raise InvalidInputError(
                    f"invalid mask {mask!r}: expected letters of {axes!r} in that order{hint}"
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


def check_robot(robot: Any) -> _core.Robot:
    """A robot task needs a :class:`smoothstack.Robot`."""
    if not isinstance(robot, _core.Robot):
        raise InvalidInputError(
            f"a robot task needs a smoothstack.Robot, got {type(robot).__name__}"
        )
    return robot


class TaskArguments:
    """The arguments every robot task shares: the one constructor path, and the ``repr``.

    Mixed into each task class before its C++ base, which reads ``name``, ``gain`` (1/s),
    ``feedforward`` and ``damping`` with the bindings' converters (an ``InvalidInputError`` on
    a bad one) and holds them (``gain``, ``feedforward``, ``damping`` are its properties).
    """

    def _init_task(
        self,
        name: Any,
        robot: Any,
        *args: Any,
        gain: Any,
        feedforward: Any,
        damping: Any,
        **base: Any,
    ) -> None:
        """Construct the C++ base ``(name, robot, *args, gain, **base)``, then the rest."""
        super().__init__(name, robot, *args, gain, **base)
        if feedforward is not None:
            self.feedforward = feedforward
        if damping is not None:
            self.damping = damping

    def _repr_fields(self) -> str:
        return ""

    def __repr__(self) -> str:
        extra = self._repr_fields()
        extra = f", {extra}" if extra else ""
        return (
            f"{type(self).__name__}(name={self.name!r}{extra}, dim={self.dim}, gain={self.gain:g})"
        )


class PoseTarget:
    """The target, mask and offsets shared by the pose tasks (frame and relative frame).

    Mixed in before the C++ base, which provides ``_mask``, ``_target()``, ``_set_target()``
    and ``_current()`` (the pose now: at ``robot.q``, or ``robot.q0`` before an update).
    """

    @staticmethod
    def _homogeneous(target: Any) -> np.ndarray | None:
        """A constructor's target for the C++ base: ``None`` or a checked ``(4, 4)`` matrix."""
        return None if target is None else as_se3(target).homogeneous

    @property
    def mask(self) -> np.ndarray:
        """The 6 selected axes ``[x, y, z, roll, pitch, yaw]`` (read-only)."""
        return readonly(self._mask, bool)

    @property
    def target(self) -> pin.SE3:
        """The target pose (a copy)."""
        return pin.SE3(self._target())

    @target.setter
    def target(self, value: Any) -> None:
        self._set_target(as_se3(value).homogeneous)

    def set_target(self, target: Any) -> None:
        """Set the target pose (``pin.SE3`` or ``(4, 4)`` matrix)."""
        self.target = target

    def set_target_from_current(self, offset: Any = None, reference: str = "local") -> pin.SE3:
        """Set the target to the current pose, optionally offset.

        Args:
            offset: ``None``, a ``pin.SE3``, a ``(4, 4)`` matrix or a translation ``(3,)``.
            reference: ``"local"``: ``T* = T·offset`` (offset in the moving frame's axes);
                ``"world"``: translation added in the axes the pose is measured in (the world
                for a frame, frame B for a relative pose), rotation applied about them at the
                frame origin, ``T* = (R_o R, p + p_o)``.

        Returns:
            The new target (a copy).
        """
        self.target = offset_placement(pin.SE3(self._current()), offset, reference)
        return self.target


class Task(TaskArguments, _core.RobotTask):
    """Base class of a robot task written in Python (the slower path).

    Subclasses implement :meth:`compute_error` and :meth:`compute_jacobian`, reading the
    robot's last update (``self.robot.frame_placement(...)`` etc.); the stack calls them
    back once per step from C++ (with the GIL), checks their shapes and finiteness, and
    forms ``ė* = −λ e + ė_ff``. A task with ``inequality_dim > 0`` implements
    :meth:`compute_inequalities` too: rows ``lower ≤ C q̇ ≤ upper`` on the task's level (with
    ``dim = 0``, a task of inequality rows only: the other two are then not called). For
    speed, write the task in C++ (derive ``smoothstack::RobotTask``) instead.

    Args:
        name: Unique name of the task in a stack (a non-empty string).
        robot: The robot whose kinematics the task reads.
        dim: Number of rows ``m`` of the task.
        gain: ``λ ≥ 0`` in 1/s.
        feedforward: Optional ``ė_ff``, shape ``(dim,)``, in error units per second.
        damping: Optional damping ``δ ≥ 0`` of this task's level; ``None`` uses the stack's.
        inequality_dim: Number of inequality rows (0: none).
    """

    def __init__(
        self,
        name: str,
        robot: Any,
        dim: int,
        *,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
        inequality_dim: int = 0,
    ) -> None:
        self._init_task(
            name,
            check_robot(robot),
            dim,
            gain=gain,
            feedforward=feedforward,
            damping=damping,
            inequality_dim=inequality_dim,
        )

    def compute_error(self) -> np.ndarray:
        """Return the error ``e(q)``, shape ``(dim,)``, at the robot's last update."""
        raise NotImplementedError

    def compute_jacobian(self) -> np.ndarray:
        """Return ``J = ∂e/∂q`` in the tangent space, shape ``(dim, nv)``."""
        raise NotImplementedError

    def compute_inequalities(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(C, lower, upper)`` at the robot's last update.

        For ``lower ≤ C q̇ ≤ upper``: ``C`` of shape ``(inequality_dim, nv)``, the bounds
        ``(inequality_dim,)`` (±inf: no bound on that side), in the rows' units per second.
        """
        raise NotImplementedError
