"""
smoothstack C++ core: hierarchical solver and continuous task scheduling
"""

from collections.abc import Sequence
from typing import Annotated

import numpy
from numpy.typing import NDArray

from smoothstack.exceptions import (
    SmoothstackError as SmoothstackError
)


MAX_VARIABLES: int = 2048

MAX_TASK_ROWS: int = 1024

class LevelDiagnostics:
    """Per-level result of a solve."""

    @property
    def rank(self) -> int:
        """Rank of the projected Jacobian J_i P_{i-1}."""

    @property
    def residual(self) -> float:
        """||J_i qdot - ref_i|| for the final qdot."""

    @property
    def nullspace_dim(self) -> int:
        """Dimension of the null space left after the level."""

    def __repr__(self) -> str: ...

class HierarchicalSolver:
    def __init__(self, nv: int, damping: float = 0.0, rank_threshold: float = 1e-10) -> None: ...

    def set_weight(self, W: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]) -> None: ...

    def clear_weight(self) -> None: ...

    @property
    def nv(self) -> int: ...

    def solve(self, Js: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]], refs: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]], dampings: Sequence[float] = []) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def diagnostics(self) -> list[LevelDiagnostics]: ...

def solve_weighted(Js: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]], refs: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]], nv: int, epsilon: float) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

def solve_activation(Js: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]], refs: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]], nv: int, activation: Sequence[float], damping: float = 0.0) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

class Task:
    """A named (J, ref) pair as the stack sees it."""

    @property
    def name(self) -> str: ...

    @property
    def dim(self) -> int:
        """Number of rows of J."""

    @property
    def nv(self) -> int:
        """Number of columns of J."""

    @property
    def damping(self) -> float | None:
        """Damping of this task's level (None: the stack's)."""

    @damping.setter
    def damping(self, arg: float | None, /) -> None: ...

    @property
    def J(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """Current Jacobian (copy)."""

    @property
    def ref(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Current reference e_dot* (copy)."""

class LinearTask(Task):
    """
    A task with a constant Jacobian J (dim x nv) and reference ref, settable at any time.
    """

    def __init__(self, name: str, J: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], ref: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> None: ...

    @property
    def J(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @J.setter
    def J(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def ref(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @ref.setter
    def ref(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    def set(self, J: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], ref: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> None:
        """Sets J and ref together (validated first: on error nothing changes)."""

    def __repr__(self) -> str: ...

def set_linear_tasks(tasks: Sequence[LinearTask], Js: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]], refs: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]]) -> None:
    """
    Sets several LinearTasks at once; checks them all first (on error none changes).
    """

class Event:
    """Something that happened in the stack."""

    @property
    def time(self) -> float: ...

    @property
    def kind(self) -> str: ...

    @property
    def task(self) -> str: ...

    @property
    def other(self) -> str: ...

    @property
    def level(self) -> int: ...

    @property
    def duration(self) -> float: ...

    def __repr__(self) -> str: ...

class ActiveEntry:
    """One level of the stack as computed now."""

    @property
    def name(self) -> str: ...

    @property
    def level(self) -> int: ...

    @property
    def state(self) -> str: ...

    @property
    def alpha(self) -> float:
        """Weight of the level's contribution at the last step (alpha of eq. 19)."""

    @property
    def weight(self) -> float:
        """Same as alpha."""

    def __repr__(self) -> str: ...

class TransitionInfo:
    """A transition under way."""

    @property
    def kind(self) -> str: ...

    @property
    def tasks(self) -> list[str]: ...

    @property
    def level(self) -> int: ...

    @property
    def alpha(self) -> float: ...

    @property
    def progress(self) -> float: ...

    @property
    def start_time(self) -> float: ...

    @property
    def duration(self) -> float: ...

    @property
    def reversed(self) -> bool: ...

    def __repr__(self) -> str: ...

class Stack:
    def __init__(self, nv: int, duration: float = 0.3, profile: str = 'smoothstep', mode: str = 'smooth', damping: float = 0.0, strategy: str = 'sequential', method: str = 'blend', skip_compatible: bool = True, compatibility_tolerance: float = 1e-06, rank_threshold: float = 1e-10, max_events: int = 100000) -> None: ...

    def push(self, task: Task, duration: float | None = None) -> None: ...

    def insert(self, task: Task, level: int, duration: float | None = None) -> None: ...

    def remove(self, name: str, duration: float | None = None) -> None: ...

    def swap(self, a: str, b: str, duration: float | None = None) -> None: ...

    def move(self, name: str, level: int, duration: float | None = None) -> None: ...

    def clear(self, duration: float | None = None) -> None: ...

    def step(self, dt: float) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def order(self) -> list[str]: ...

    @property
    def busy(self) -> bool: ...

    @property
    def time(self) -> float: ...

    @property
    def active(self) -> list[ActiveEntry]: ...

    @property
    def transitions(self) -> list[TransitionInfo]: ...

    @property
    def events(self) -> list[Event]: ...

    def clear_events(self) -> None: ...

    @property
    def diagnostics(self) -> list[LevelDiagnostics]: ...

    @property
    def qdot(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def nv(self) -> int: ...

    def task(self, name: str) -> Task: ...

    def task_names(self) -> list[str]: ...

    @property
    def duration(self) -> float: ...

    @property
    def damping(self) -> float: ...

    @property
    def profile(self) -> str: ...

    @property
    def mode(self) -> str: ...

    @property
    def strategy(self) -> str: ...

    @property
    def method(self) -> str: ...

def profile_value(profile: str, s: float) -> float:
    """alpha(s) of a transition profile."""

def profile_max_slope(profile: str) -> float:
    """max |d alpha/ds| of a profile."""
