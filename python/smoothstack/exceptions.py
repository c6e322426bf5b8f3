"""The exception hierarchy of smoothstack.

Every error raised by smoothstack, from the C++ core or from Python, is a
:class:`SmoothstackError`. Errors caused by a caller's input are also
:class:`ValueError`, so ``except ValueError`` keeps working for code that does
not know about smoothstack. Errors are raised *before* any state changes: a
stack, its clock and its transitions are exactly as before a call that raised.
"""

from __future__ import annotations

__all__ = [
    "SmoothstackError",
    "InvalidInputError",
    "UnknownTaskError",
    "DuplicateTaskError",
    "UnknownNameError",
    "ScenarioError",
    "NumericalError",
    "NotUpdatedError",
    "MissingExtraError",
]


class SmoothstackError(Exception):
    """Base class of every error raised by smoothstack."""


class InvalidInputError(SmoothstackError, ValueError):
    """An argument has the wrong shape, type or value (NaN, Inf, negative gain...)."""


class UnknownTaskError(InvalidInputError):
    """A task name that is not in the stack (at the time of the request)."""


class DuplicateTaskError(InvalidInputError):
    """A task name that is already in the stack."""


class UnknownNameError(InvalidInputError):
    """A frame, joint or robot name that the model does not have.

    The message lists the closest matching names.
    """


class ScenarioError(InvalidInputError):
    """A scenario file that does not validate (names the file, line and field)."""


class NumericalError(SmoothstackError, ArithmeticError):
    """A computation produced a non-finite value (never returned to the caller)."""


class NotUpdatedError(SmoothstackError, RuntimeError):
    """A kinematic query on a :class:`~smoothstack.Robot` before its first ``update(q)``."""


class MissingExtraError(SmoothstackError, ImportError):
    """A feature whose optional dependencies (an extra of the package) are not installed.

    ``import smoothstack`` and the library need numpy and Pinocchio only; scenario files,
    reports and the command line need the ``app`` extra, the MuJoCo plant the ``physics``
    one. The message names the missing packages and the ``pip install`` command.
    """
