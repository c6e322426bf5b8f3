"""The task stack: the C++ scheduler (:class:`smoothstack._core.Stack`), one call per step.

The C++ ``Stack`` does the scheduling, the robot update and the solves, and reads its arguments
the way the whole package does (``bindings/arguments.hpp``: a bad one is an
:class:`~smoothstack.exceptions.InvalidInputError`, raised before anything changes). Every task
is a C++ task: :class:`smoothstack.LinearTask`, the robot tasks of :mod:`smoothstack.tasks`
(computed in C++ on Pinocchio), or a subclass of :class:`smoothstack.tasks.Task` written in
Python (called back from C++).
"""

from __future__ import annotations

from . import _core

__all__ = ["DEFAULTS", "MODES", "OPERATIONS", "SOLVER_DEFAULTS", "Stack"]

#: A strict priority order of tasks that can change while the robot moves (see its docstring).
Stack = _core.Stack
#: The default settings of a stack: the C++ ``StackOptions``, the one place they are written.
DEFAULTS = _core.StackOptions()
#: The default settings of a :class:`smoothstack.HierarchicalSolver` (the C++ ``SolverOptions``).
SOLVER_DEFAULTS = _core.SolverOptions()
#: The stack's modes (:class:`smoothstack._core.Mode`), as the names files and callers use.
MODES = tuple(m.value for m in _core.Mode)
#: The stack's request methods (:class:`smoothstack._core.Operation`), by name.
OPERATIONS = tuple(op.value for op in _core.Operation)
