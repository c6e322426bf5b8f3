"""LinearTask: a task with a constant J and reference, set by its user."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from ._convert import name as _name
from ._convert import optional_real, real_array

__all__ = ["LinearTask"]


class Damped:
    """The ``damping`` of a task's level (here and in the robot tasks): a real or ``None``.

    The type is checked here (no ``"0.1"``, no ``True``), the value (finite, >= 0) by the core.
    """

    @property
    def damping(self) -> float | None:
        """Damping ``δ ≥ 0`` of the task's level (units of ``J²``), or ``None`` for the stack's."""
        return _core.Task.damping.__get__(self)

    @damping.setter
    def damping(self, value: float | None) -> None:
        _core.Task.damping.__set__(self, optional_real(value, "damping"))


class LinearTask(Damped, _core.LinearTask):
    r"""A task with a Jacobian J (dim, nv) and a reference ė* (dim,) that you set.

    For Jacobians computed outside smoothstack, and for tests. The shapes are fixed at
    construction; :meth:`set` changes both at once (validated first: on error nothing
    changes).

    Args:
        name: Unique name in a stack, a non-empty str.
        J: Jacobian, shape (dim, nv), dim <= ``_core.MAX_TASK_ROWS`` (1024) and
            nv <= ``_core.MAX_VARIABLES`` (2048).
        ref: Reference velocity ė* of the task, shape (dim,).

    Raises:
        InvalidInputError: a name that is not a non-empty str, J or ref not numeric arrays
            (strings refused), of the wrong shapes or sizes, or with NaN/Inf.
    """

    def __init__(self, name: str, J: Any, ref: Any) -> None:
        super().__init__(
            _name(name, "a task name"), real_array(J, "J", 2), real_array(ref, "ref", 1)
        )

    @property
    def J(self) -> np.ndarray:
        """The Jacobian (a copy), shape (dim, nv)."""
        return _core.LinearTask.J.__get__(self)

    @J.setter
    def J(self, value: Any) -> None:
        _core.LinearTask.J.__set__(self, real_array(value, "J", 2))

    @property
    def ref(self) -> np.ndarray:
        """The reference ė* (a copy), shape (dim,)."""
        return _core.LinearTask.ref.__get__(self)

    @ref.setter
    def ref(self, value: Any) -> None:
        _core.LinearTask.ref.__set__(self, real_array(value, "ref", 1))

    def set(self, J: Any, ref: Any) -> None:
        """Sets J and ref together (validated first: on error nothing changes)."""
        super().set(real_array(J, "J", 2), real_array(ref, "ref", 1))
