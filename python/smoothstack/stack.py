"""The task stack: the C++ scheduler, plus robot tasks written in Python.

The C++ ``_core.Stack`` does the scheduling and the solves; it sees every task as a
(J, ref) pair. A Python task (anything with ``name``, ``dim``, ``compute_jacobian(robot)``
and ``compute_reference(robot)``, e.g. :class:`smoothstack.tasks.FrameTask`) is mirrored
by a :class:`smoothstack.LinearTask` that this class refreshes at each :meth:`Stack.step`,
after one kinematics update per robot.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable
from typing import Any

import numpy as np

from . import _core
from ._convert import boolean, integer, optional_real, real, real_array
from ._convert import name as _name
from .exceptions import InvalidInputError

__all__ = ["Stack"]


def _is_core_task(task: Any) -> bool:
    return isinstance(task, _core.Task)


class Stack:
    r"""A strict priority order of tasks that can change while the robot moves.

    Level 0 has the highest priority. Operations are smooth in ``mode="smooth"``: an
    insertion is an activation at the bottom (eq. 19, the contribution weighted by
    :math:`\alpha(t)`) followed by swaps upward; a removal swaps the task downward then
    deactivates it; a swap of adjacent levels blends the control laws of both orders
    (eq. 18). Swaps of compatible tasks (:math:`\|\dot q_{[i|j]} - \dot q_{[j|i]}\|_\infty
    \le` ``compatibility_tolerance``) are done at once.

    Requests may come from any thread; they are checked at once (an error leaves the stack
    untouched) and applied at the start of the next :meth:`step`.

    Args:
        nv: Number of velocity variables (tangent space of the configuration).
        duration: Default transition duration [s] (>= 0; 0 is instantaneous).
        profile: :math:`\alpha` profile: ``"linear"``, ``"smoothstep"`` (C¹) or
            ``"quintic"`` (C²).
        mode: ``"smooth"`` (the paper's method) or ``"classic"`` (instant, discontinuous).
        damping: :math:`\delta \ge 0` of eq. 7-8 for tasks without their own ``damping``.
        strategy: ``"sequential"`` (adjacent swaps, levels in between undisturbed) or
            ``"direct"`` (one blend between the old and new stacks: faster, but the levels in
            between are disturbed during it).
        method: ``"blend"`` (eq. 18) or ``"activation"`` (the eq. 15/16 baseline).
        skip_compatible: Swap compatible tasks at once (logged as ``swap_skipped``).
        compatibility_tolerance: Threshold of that test [rad/s or m/s, as q̇].
        rank_threshold: See :class:`smoothstack.HierarchicalSolver`.
        max_events: Bound of the event log (0: unbounded); past it the oldest half goes.
    """

    def __init__(
        self,
        nv: int,
        duration: float = 0.3,
        profile: str = "smoothstep",
        mode: str = "smooth",
        damping: float = 0.0,
        strategy: str = "sequential",
        method: str = "blend",
        skip_compatible: bool = True,
        compatibility_tolerance: float = 1e-6,
        rank_threshold: float = 1e-10,
        max_events: int = 100000,
    ) -> None:
        for name, value in (("profile", profile), ("mode", mode), ("strategy", strategy)):
            if not isinstance(value, str):
                raise InvalidInputError(f"{name} must be a string, got {value!r}")
        if not isinstance(method, str):
            raise InvalidInputError(f"method must be a string, got {method!r}")
        if integer(max_events, "max_events") < 0:
            raise InvalidInputError(f"max_events must be >= 0, got {max_events}")
        self._core = _core.Stack(
            integer(nv, "nv"),
            duration=real(duration, "duration"),
            profile=profile,
            mode=mode,
            damping=real(damping, "damping"),
            strategy=strategy,
            method=method,
            skip_compatible=boolean(skip_compatible, "skip_compatible"),
            compatibility_tolerance=real(compatibility_tolerance, "compatibility_tolerance"),
            rank_threshold=real(rank_threshold, "rank_threshold"),
            max_events=integer(max_events, "max_events"),
        )
        self._lock = threading.RLock()
        # name -> (python task, mirror LinearTask) for tasks written in Python
        self._mirrors: dict[str, tuple[Any, _core.LinearTask]] = {}
        self._tasks: dict[str, Any] = {}  # name -> the object the user gave

    # ------------------------------------------------------------------ requests

    def _core_task(self, task: Any) -> _core.Task:
        if _is_core_task(task):
            return task
        for attr in ("name", "dim", "compute_jacobian", "compute_reference"):
            if not hasattr(task, attr):
                raise InvalidInputError(
                    f"{type(task).__name__} is not a task: it has no '{attr}' (see "
                    "smoothstack.tasks.Task or use smoothstack.LinearTask)"
                )
        name = _name(task.name, "a task name")
        known = self._mirrors.get(name)
        if known is not None and known[0] is task:
            return known[1]  # the same task coming back: reuse its mirror (reversal)
        robot = getattr(task, "robot", None)
        nv = self.nv
        if robot is not None and getattr(robot, "nv", nv) != nv:
            raise InvalidInputError(
                f"task '{name}': its robot has nv = {robot.nv}, the stack has nv = {nv}"
            )
        dim = integer(task.dim, f"task '{name}': dim", 0, _core.MAX_TASK_ROWS)
        J, ref = np.zeros((dim, nv)), np.zeros(dim)
        if robot is not None and getattr(robot, "q", None) is not None:
            J, ref = self._evaluate(task)
        return _core.LinearTask(name, J, ref)

    @staticmethod
    def _evaluate(task: Any) -> tuple[np.ndarray, np.ndarray]:
        # compute() returns both at once (sharing work) where a task provides it.
        compute = getattr(task, "compute", None)
        if compute is not None:
            J, ref = compute(task.robot)
        else:
            J, ref = task.compute_jacobian(task.robot), task.compute_reference(task.robot)
        name = getattr(task, "name", "?")
        return real_array(J, f"task '{name}': J"), real_array(ref, f"task '{name}': ref")

    def _register(self, task: Any, core_task: _core.Task) -> None:
        # Names are unique in the core (requested or still present), so a mirror left under
        # this name belongs to a task that has left the stack: forget it.
        self._tasks[core_task.name] = task
        if _is_core_task(task):
            self._mirrors.pop(core_task.name, None)
        else:
            self._mirrors[core_task.name] = (task, core_task)

    def push(self, task: Any, duration: float | None = None) -> None:
        """Adds ``task`` at the lowest priority (activation at the bottom, eq. 19)."""
        with self._lock:
            duration = optional_real(duration, "duration")
            core_task = self._core_task(task)
            self._core.push(core_task, duration)
            self._register(task, core_task)

    def insert(self, task: Any, level: int, duration: float | None = None) -> None:
        """Adds ``task`` at ``level`` (0 = highest): activation at the bottom, swaps upward."""
        with self._lock:
            level, duration = integer(level, "level"), optional_real(duration, "duration")
            core_task = self._core_task(task)
            self._core.insert(core_task, level, duration)
            self._register(task, core_task)

    def remove(self, name: str, duration: float | None = None) -> None:
        """Removes a task: swaps downward, then deactivation at the bottom."""
        with self._lock:
            self._core.remove(_name(name, "name"), optional_real(duration, "duration"))

    def swap(self, a: str, b: str, duration: float | None = None) -> None:
        """Exchanges the priorities of two tasks (successive adjacent swaps)."""
        with self._lock:
            self._core.swap(_name(a, "a"), _name(b, "b"), optional_real(duration, "duration"))

    def move(self, name: str, level: int, duration: float | None = None) -> None:
        """Moves a task to ``level`` (successive adjacent swaps)."""
        with self._lock:
            self._core.move(
                _name(name, "name"), integer(level, "level"), optional_real(duration, "duration")
            )

    def clear(self, duration: float | None = None) -> None:
        """Removes every task."""
        with self._lock:
            self._core.clear(optional_real(duration, "duration"))

    # ------------------------------------------------------------------ control loop

    def step(self, dt: float, q: np.ndarray | None = None) -> np.ndarray:
        """Returns q̇ (nv,) at the stack's current time, then advances its clock by ``dt``.

        Requests made since the last step are applied (and logged) at the current time;
        a transition started now contributes with α = 0 at this step, α advancing by
        ``dt / duration`` (through the profile) at each following step.

        Args:
            dt: Control period [s], finite and >= 0.
            q: Configuration (nq,) at which the robot tasks are evaluated; each robot is
                updated once. Without ``q``, robot tasks keep their last Jacobian.

        Raises:
            InvalidInputError: bad ``dt`` or ``q``, or a task's J/ref of the wrong shape or
                not finite; the stack, its clock and its transitions are unchanged.
        """
        dt = real(dt, "dt")
        if not np.isfinite(dt) or dt < 0.0:
            raise InvalidInputError(f"dt must be finite and >= 0, got {dt}")
        if q is not None:
            q = real_array(q, "q", 1)
            if not np.all(np.isfinite(q)):
                raise InvalidInputError("q contains NaN or Inf")
        with self._lock:
            if self._mirrors:
                live = set(self._core.task_names())
                for name in [n for n in self._mirrors if n not in live]:
                    del self._mirrors[name]
                    self._tasks.pop(name, None)
                if q is not None:
                    robots = {id(t.robot): t.robot for t, _ in self._mirrors.values()}
                    for robot in robots.values():
                        robot.update(q)
                    # Evaluate every task, then set all the mirrors at once: the core checks
                    # them all first, so a failing task leaves the mirrors, the clock and the
                    # transitions as they were.
                    mirrors, Js, refs = [], [], []
                    for task, mirror in self._mirrors.values():
                        J, ref = self._evaluate(task)
                        mirrors.append(mirror)
                        Js.append(J)
                        refs.append(ref)
                    _core.set_linear_tasks(mirrors, Js, refs)
            return self._core.step(dt)

    # ------------------------------------------------------------------ state

    @property
    def nv(self) -> int:
        """Number of velocity variables."""
        return self._core.nv

    @property
    def order(self) -> list[str]:
        """The requested priority order (names, level 0 first)."""
        return list(self._core.order)

    @property
    def busy(self) -> bool:
        """Whether requests are pending or transitions are under way."""
        return self._core.busy

    @property
    def time(self) -> float:
        """The stack's clock [s] (the sum of the ``dt`` of every step)."""
        return self._core.time

    @property
    def active(self) -> list[_core.ActiveEntry]:
        """The stack as computed at the last step: ``name``, ``level``, ``state``, ``weight``."""
        return list(self._core.active)

    @property
    def transitions(self) -> list[_core.TransitionInfo]:
        """Transitions under way: ``kind``, ``tasks``, ``alpha``, ``progress``, ..."""
        return list(self._core.transitions)

    @property
    def events(self) -> list[_core.Event]:
        """What happened and when (``time``, ``kind``, ``task``, ``other``, ``level``)."""
        return list(self._core.events)

    def clear_events(self) -> None:
        """Forgets the event log (it grows with every operation)."""
        self._core.clear_events()

    @property
    def diagnostics(self) -> list[Any]:
        """Per level of the last step: ``rank``, ``residual``, ``nullspace_dim``."""
        return list(self._core.diagnostics)

    @property
    def qdot(self) -> np.ndarray:
        """The last step's output."""
        return self._core.qdot

    def task(self, name: str) -> Any:
        """The task object named ``name`` (as given to push/insert)."""
        core_task = self._core.task(str(name))
        return self._tasks.get(core_task.name, core_task)

    @property
    def tasks(self) -> dict[str, Any]:
        """Tasks requested or still in the stack, by name."""
        return {n: self._tasks[n] for n in self._core.task_names() if n in self._tasks}

    def __getattr__(self, name: str) -> Any:
        # duration, damping, profile, mode, strategy, method: read-only settings.
        if name in {"duration", "damping", "profile", "mode", "strategy", "method"}:
            return getattr(self._core, name)
        raise AttributeError(name)

    def __iter__(self) -> Iterable[str]:
        return iter(self.order)

    def __len__(self) -> int:
        return len(self.order)

    def __repr__(self) -> str:
        return f"Stack(nv={self.nv}, order={self.order}, mode='{self.mode}', busy={self.busy})"
