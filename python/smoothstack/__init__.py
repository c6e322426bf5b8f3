"""smoothstack: prioritized task-space control with continuous task scheduling.

The solver and the scheduler live in the C++ core (``smoothstack._core``); this
package adds robot tasks on Pinocchio (the library: numpy and Pinocchio only) and the
application: scenario files, figures, reports and the command line, which need the ``app``
extra (``pip install 'smoothstack[app]'``, :mod:`smoothstack.extras`).
Heavy submodules are imported on first use, so ``import smoothstack`` stays fast.
"""

from __future__ import annotations

import importlib
from typing import Any

from .exceptions import (
    DuplicateTaskError,
    InvalidInputError,
    MissingExtraError,
    NotUpdatedError,
    NumericalError,
    ScenarioError,
    SmoothstackError,
    UnknownNameError,
    UnknownTaskError,
)

__version__ = "0.1.0"

# name -> module that defines it (imported lazily, PEP 562).
_LAZY = {
    "Stack": ".stack",
    "Robot": ".robot",
    "tasks": ".tasks",
}

# The C++ classes and functions as they are, from the extension (their arguments are read by
# the bindings, bindings/arguments.hpp): the solvers, the linear task, the torque level.
_CORE = (
    "solve",
    "solve_weighted",
    "solve_activation",
    "HierarchicalSolver",
    "LevelDiagnostics",
    "InequalityDiagnostics",
    "Saturation",
    "BlendLaw",
    "BlendLevel",
    "LinearTask",
    "InverseDynamics",
    "ContactType",
    "FrameAccelerationTarget",
    "FloatingBaseTask",
    "ContactTask",
    "ZeroForceTask",
    "FrameAccelerationTask",
    "RelativeFrameAccelerationTask",
    "ComAccelerationTask",
    "PostureAccelerationTask",
    "ForceRegularisationTask",
    "CollisionModel",
    "CollisionTask",
    "FramePositionBoundTask",
    "ComPolygonTask",
    "PairDistance",
    "SUGGESTED_NULL_SPACE_FADE",
)
_LAZY.update(dict.fromkeys(_CORE, "._core"))

__all__ = [
    "DuplicateTaskError",
    "InvalidInputError",
    "MissingExtraError",
    "NotUpdatedError",
    "NumericalError",
    "ScenarioError",
    "SmoothstackError",
    "UnknownNameError",
    "UnknownTaskError",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module = importlib.import_module(_LAZY[name], __name__)
        value = module if name == "tasks" else getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'smoothstack' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
