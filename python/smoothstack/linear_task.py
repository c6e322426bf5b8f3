"""LinearTask: a task with a constant J and reference, set by its user."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from ._convert import real_array

__all__ = ["LinearTask"]


class LinearTask(_core.LinearTask):
    r"""A task with a Jacobian J (dim, nv) and a reference ė* (dim,) that you set.

    For Jacobians computed outside smoothstack, and for tests. The shapes are fixed at
    construction; :meth:`set` changes both at once (validated first: on error nothing
    changes).

    Args:
        name: Unique name in a stack.
        J: Jacobian, shape (dim, nv).
        ref: Reference velocity ė* of the task, shape (dim,).
    """

    def __init__(self, name: str, J: Any, ref: Any) -> None:
        super().__init__(str(name), real_array(J, "J", 2), real_array(ref, "ref", 1))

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
