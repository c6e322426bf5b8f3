"""JointTask: a subset of joints driven to target values."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .. import _core
from .._convert import vector
from ..exceptions import InvalidInputError
from .base import TaskArguments, check_robot

__all__ = ["JointTask", "JointSpaceTask"]

JointSpaceTask = _core.JointSpaceTask


class JointTask(TaskArguments, _core.JointTask):
    """Drive a subset of joints, by name, to target values.

    Computed in C++. For the task's joints, ``e = difference(q*, q)`` on their velocity rows
    (``q − q*`` for revolute and prismatic joints, the wrapped angle for continuous joints);
    ``J`` is a selection of identity rows for joints whose tangent space is Euclidean or
    SO(2), Pinocchio's ``dDifference`` otherwise. Rows: the joints' velocities (``nv`` of
    each, in the order given). Units: rad or m; gain in 1/s.

    Args:
        name: Task name.
        robot: The robot.
        joints: A joint name or a sequence of distinct names (any joint but the universe).
        target: ``None`` (the joints' values in ``robot.q0``); an array of the joints'
            coordinates concatenated in the given order (``nq`` of each, e.g. one angle
            per revolute joint); a scalar for a single one-coordinate joint; or a mapping
            ``{joint name: value}`` (joints left out keep their ``q0`` values).
        gain, feedforward (rad/s, m/s), damping: As in :class:`~smoothstack.tasks.Task`.

    Raises:
        UnknownNameError: An unknown joint (the message lists the close matches).
        InvalidInputError: Duplicate joints or an invalid target or gain.
    """

    def __init__(
        self,
        name: str,
        robot: Any,
        joints: str | Sequence[str],
        target: Any = None,
        *,
        gain: float = 1.0,
        feedforward: Any = None,
        damping: float | None = None,
    ) -> None:
        robot = check_robot(robot)
        if isinstance(joints, str):
            names = [joints]
        elif isinstance(joints, Iterable) and not isinstance(joints, (bytes, Mapping)):
            names = list(joints)
        else:
            raise InvalidInputError(f"joints must be a name or a sequence of names, got {joints!r}")
        for n in names:
            if not isinstance(n, str):
                raise InvalidInputError(f"joint names must be strings, got {n!r}")
        self._init_task(
            name, robot, names, None, gain=gain, feedforward=feedforward, damping=damping
        )
        if target is not None:
            self.set_target(target)

    @property
    def target(self) -> np.ndarray:
        """The joints' target coordinates, concatenated (shape ``(len(q_indices),)``)."""
        return self._joint_values()

    @target.setter
    def target(self, value: Any) -> None:
        self.set_target(value)

    def set_target(self, target: Any) -> None:
        """Set the target (see the class arguments for the accepted forms)."""
        size = len(self.q_indices)
        if isinstance(target, Mapping):
            values = self._joint_values()
            slots, offset = {}, 0
            for jname in self.joints:
                nq = self.robot.joint_nq(jname)
                slots[jname] = (offset, nq)
                offset += nq
            for key, value in target.items():
                if key not in slots:
                    self.robot.joint_id(key)  # raises UnknownNameError for unknown joints
                    raise InvalidInputError(f"joint {key!r} is not a joint of task {self.name!r}")
                start, nq = slots[key]
                values[start : start + nq] = vector(
                    np.atleast_1d(value) if np.ndim(value) == 0 else value,
                    nq,
                    f"target of joint {key!r}",
                )
        else:
            if np.ndim(target) == 0 and size == 1 and not isinstance(target, (str, bytes)):
                target = [target]
            values = vector(target, size, f"target of task {self.name!r}")
        self._set_joint_values(values)

    def _repr_fields(self) -> str:
        return f"joints={self.joints!r}"
