"""JointTask: a subset of joints driven to target values."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError
from ..robot import NotUpdatedError, Robot, _as_vector
from .base import Task

__all__ = ["JointTask"]


class JointSpaceTask(Task):
    """Shared implementation of :class:`JointTask` and :class:`PostureTask`.

    For the joints ``j`` of the task, the error is the configuration difference

        e = difference(q*, q)[rows of the joints]

    (``q ⊖ q*`` in the tangent space: ``q − q*`` for revolute and prismatic joints, the
    wrapped angle for continuous joints). The Jacobian of the difference with respect
    to ``q`` is block diagonal; its block is the identity for every joint whose tangent
    space is Euclidean or SO(2), so then ``J`` is a selection of identity rows. Other
    joints (spherical, planar, a free flyer) use Pinocchio's ``dDifference``.

    Units: rad (revolute) or m (prismatic); gain in 1/s.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        joint_ids: Sequence[int],
        *,
        gain: float,
        feedforward: Any,
        damping: float | None,
    ) -> None:
        model = robot.model
        self._joint_ids = [int(j) for j in joint_ids]
        self._joint_names = [str(model.names[j]) for j in self._joint_ids]
        q_cols: list[int] = []
        v_rows: list[int] = []
        self._identity = True
        for j in self._joint_ids:
            jm = model.joints[j]
            q_cols.extend(range(jm.idx_q, jm.idx_q + jm.nq))
            v_rows.extend(range(jm.idx_v, jm.idx_v + jm.nv))
            if not (jm.nq == jm.nv or (jm.nq == 2 and jm.nv == 1)):
                self._identity = False
        self._q_cols = np.array(q_cols, dtype=np.intp)
        self._v_rows = np.array(v_rows, dtype=np.intp)
        super().__init__(
            name, robot, len(v_rows), gain=gain, feedforward=feedforward, damping=damping
        )
        self._selection = np.zeros((self.dim, robot.nv))
        self._selection[np.arange(self.dim), self._v_rows] = 1.0
        self._selection.flags.writeable = False
        self._q_target = robot.q0  # full configuration; only the task's joints matter

    @property
    def joints(self) -> list[str]:
        """The task's joints, in row order."""
        return list(self._joint_names)

    @property
    def q_indices(self) -> np.ndarray:
        """Indices in ``q`` of the joints' coordinates (target order)."""
        return self._q_cols.copy()

    @property
    def v_indices(self) -> np.ndarray:
        """Indices in ``v`` of the task's rows."""
        return self._v_rows.copy()

    def _current_q(self, robot: Robot) -> np.ndarray:
        q = robot.q
        if q is None:
            raise NotUpdatedError(
                f"task {self.name!r} evaluated before the first Robot.update(q) of "
                f"robot {robot.name!r}"
            )
        return q

    def _set_joint_values(self, values: np.ndarray) -> None:
        """Validate ``values`` (over :attr:`q_indices`) and store them in the target."""
        q_target = self._q_target.copy()
        q_target[self._q_cols] = values
        self._q_target = self.robot.validate_configuration(q_target, f"target of {self.name!r}")

    def set_target_from_current(self) -> None:
        """Set the target to the joints' current values (``robot.q``, or ``q0``)."""
        robot = self.robot
        q = robot.q if robot.is_updated else robot.q0
        self._set_joint_values(q[self._q_cols])

    def compute_error(self, robot: Robot | None = None) -> np.ndarray:
        """Return ``difference(q*, q)`` on the task's rows, shape ``(dim,)``."""
        robot = self._resolve(robot)
        q = self._current_q(robot)
        return np.asarray(pin.difference(robot.model, self._q_target, q))[self._v_rows]

    def compute_jacobian(self, robot: Robot | None = None) -> np.ndarray:
        """Return ``∂e/∂q``, shape ``(dim, nv)`` (identity rows for simple joints)."""
        robot = self._resolve(robot)
        q = self._current_q(robot)
        if self._identity:
            return self._selection.copy()
        full = pin.dDifference(robot.model, self._q_target, q, pin.ArgumentPosition.ARG1)
        return np.asarray(full)[self._v_rows]


class JointTask(JointSpaceTask):
    """Drive a subset of joints, by name, to target values.

    The rows are the joints' velocities (``nv`` of each, in the order given); see
    :class:`JointSpaceTask` for the error and the Jacobian.

    Args:
        name: Task name.
        robot: The robot.
        joints: A joint name or a sequence of distinct names (any joint but the universe).
        target: ``None`` (the joints' values in ``robot.q0``); an array of the joints'
            coordinates concatenated in the given order (``nq`` of each, e.g. one angle
            per revolute joint); a scalar for a single one-coordinate joint; or a mapping
            ``{joint name: value}`` (joints left out keep their ``q0`` values).
        gain: ``λ ≥ 0`` (1/s).
        feedforward: Optional ``(dim,)`` feedforward (rad/s or m/s).
        damping: Optional per-level damping.

    Raises:
        UnknownNameError: An unknown joint (the message lists the close matches).
        InvalidInputError: Duplicate joints or an invalid target or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        joints: str | Sequence[str],
        target: Any = None,
        *,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = self._check_robot(robot)
        if isinstance(joints, str):
            names = [joints]
        elif isinstance(joints, Iterable) and not isinstance(joints, (bytes, Mapping)):
            names = list(joints)
        else:
            raise InvalidInputError(f"joints must be a name or a sequence of names, got {joints!r}")
        if not names:
            raise InvalidInputError("a JointTask needs at least one joint")
        ids = [robot.joint_id(n) for n in names]
        if len(set(ids)) != len(ids):
            raise InvalidInputError(f"duplicate joints in {names!r}")
        super().__init__(name, robot, ids, gain=gain, feedforward=feedforward, damping=damping)
        if target is not None:
            self.set_target(target)

    @property
    def target(self) -> np.ndarray:
        """The joints' target coordinates, concatenated (shape ``(len(q_indices),)``)."""
        return self._q_target[self._q_cols].copy()

    @target.setter
    def target(self, value: Any) -> None:
        self.set_target(value)

    def set_target(self, target: Any) -> None:
        """Set the target (see the class arguments for the accepted forms)."""
        if isinstance(target, Mapping):
            values = self._q_target[self._q_cols].copy()
            offset = 0
            slots = {}
            for j, jname in zip(self._joint_ids, self._joint_names, strict=True):
                nq = self.robot.model.joints[j].nq
                slots[jname] = (offset, nq)
                offset += nq
            for key, value in target.items():
                if key not in slots:
                    self.robot.joint_id(key)  # raises UnknownNameError for unknown joints
                    raise InvalidInputError(f"joint {key!r} is not a joint of task {self.name!r}")
                start, nq = slots[key]
                values[start : start + nq] = _as_vector(
                    np.atleast_1d(value) if np.ndim(value) == 0 else value,
                    nq,
                    f"target of joint {key!r}",
                )
        else:
            size = len(self._q_cols)
            if np.ndim(target) == 0 and size == 1 and not isinstance(target, (str, bytes)):
                target = [target]
            values = _as_vector(target, size, f"target of task {self.name!r}")
        self._set_joint_values(values)

    def _repr_fields(self) -> str:
        return f"joints={self._joint_names!r}"
