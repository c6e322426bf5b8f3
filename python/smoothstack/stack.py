"""The task stack: the C++ scheduler, driven with one call per control step.

The C++ ``_core.Stack`` does the scheduling, the robot update and the solves. Every task is
a C++ task: :class:`smoothstack.LinearTask`, the robot tasks of :mod:`smoothstack.tasks`
(computed in C++ on Pinocchio), or a subclass of :class:`smoothstack.tasks.Task` written in
Python (called back from C++). This class only converts arguments at the boundary.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from . import _core
from ._convert import boolean, integer, optional_real, real, real_array
from ._convert import name as _name
from .exceptions import InvalidInputError

__all__ = ["DEFAULTS", "MODES", "OPERATIONS", "Stack"]

#: The default settings of a stack: the C++ ``StackOptions``, the one place they are written.
DEFAULTS = _core.StackOptions()
#: The stack's modes (:class:`smoothstack._core.Mode`), as the names files and callers use.
MODES = tuple(m.value for m in _core.Mode)
#: The stack's request methods (:class:`smoothstack._core.Operation`), by name.
OPERATIONS = tuple(op.value for op in _core.Operation)


class Stack:
    r"""A strict priority order of tasks that can change while the robot moves.

    Level 0 has the highest priority. Operations are smooth in ``mode="smooth"``: an
    insertion is an activation at the bottom (eq. 19, the contribution weighted by
    :math:`\alpha(t)`) followed by swaps upward; a removal swaps the task downward then
    deactivates it; a swap of adjacent levels blends the control laws of both orders
    (eq. 18). Swaps of compatible tasks (:math:`\|\dot q_{[i|j]} - \dot q_{[j|i]}\|_\infty
    \le` ``compatibility_tolerance``) are done at once; with damping the undamped laws are
    compared (docs/architecture.md, "Compatible swaps and damping").

    Requests may come from any thread; they are checked at once (an error leaves the stack
    untouched) and applied at the start of the next :meth:`step`.

    The defaults are those of the C++ ``StackOptions`` (:data:`DEFAULTS`). The enum
    settings may be given as their enum (:class:`smoothstack._core.Mode`...) or by name; the
    properties ``mode``, ``profile``, ``strategy`` and ``method`` return the enum, a string
    enum that compares equal to its name (``stack.mode == "smooth"``).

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
        joint_limits: Enforce the joint limits of the tasks' robot (at ``q``, or at the
            robot's last update for ``step(dt)``):
            bounds on q̇ at level 0, strict, above every task (see
            :meth:`smoothstack.Robot.velocity_bounds`). A joint already past a limit is
            brought back at bounded speed; the free flyer is never bounded.
        limit_margin: Distance kept from the position limits [rad or m], >= 0.
        limit_gain: Fraction of the distance to a position limit one step may cover, in
            (0, 1]: the bound ``gain * (q_max - q) / dt``.
        limit_acceleration: Braking deceleration [rad/s² or m/s²], > 0: the bound
            ``sqrt(2 a (q_max - q))`` lets a joint stop before its limit (``inf``: none).

    With bounds (the robot's limits, or :meth:`set_bounds`), each law that a transition
    blends (eq. 18/19) is solved under them with its own active set, and the blend of
    these feasible laws stays inside the box.
    """

    def __init__(
        self,
        nv: int,
        duration: float = DEFAULTS.duration,
        profile: str = DEFAULTS.profile,
        mode: str = DEFAULTS.mode,
        damping: float = DEFAULTS.damping,
        strategy: str = DEFAULTS.strategy,
        method: str = DEFAULTS.method,
        skip_compatible: bool = DEFAULTS.skip_compatible,
        compatibility_tolerance: float = DEFAULTS.compatibility_tolerance,
        rank_threshold: float = DEFAULTS.rank_threshold,
        max_events: int = DEFAULTS.max_events,
        joint_limits: bool = DEFAULTS.joint_limits,
        limit_margin: float = DEFAULTS.limit_margin,
        limit_gain: float = DEFAULTS.limit_gain,
        limit_acceleration: float = DEFAULTS.limit_acceleration,
    ) -> None:
        for name, value in (
            ("profile", profile),
            ("mode", mode),
            ("strategy", strategy),
            ("method", method),
        ):
            if not isinstance(value, str):  # the enums are str too
                raise InvalidInputError(f"{name} must be a string, got {value!r}")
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
            joint_limits=boolean(joint_limits, "joint_limits"),
            limit_margin=real(limit_margin, "limit_margin"),
            limit_gain=real(limit_gain, "limit_gain"),
            limit_acceleration=real(limit_acceleration, "limit_acceleration"),
        )

    # ------------------------------------------------------------------ requests

    @staticmethod
    def _core_task(task: Any) -> _core.Task:
        if not isinstance(task, _core.Task):
            raise InvalidInputError(
                f"{type(task).__name__} is not a task: use smoothstack.LinearTask, a task of "
                "smoothstack.tasks, or subclass smoothstack.tasks.Task"
            )
        return task

    def push(self, task: Any, duration: float | None = None) -> None:
        """Adds ``task`` at the lowest priority (activation at the bottom, eq. 19)."""
        self._core.push(self._core_task(task), optional_real(duration, "duration"))

    def insert(self, task: Any, level: int, duration: float | None = None) -> None:
        """Adds ``task`` at ``level`` (0 = highest): activation at the bottom, swaps upward."""
        level, duration = integer(level, "level"), optional_real(duration, "duration")
        self._core.insert(self._core_task(task), level, duration)

    def remove(self, name: str, duration: float | None = None) -> None:
        """Removes a task: swaps downward, then deactivation at the bottom."""
        self._core.remove(_name(name, "name"), optional_real(duration, "duration"))

    def swap(self, a: str, b: str, duration: float | None = None) -> None:
        """Exchanges the priorities of two tasks (successive adjacent swaps)."""
        self._core.swap(_name(a, "a"), _name(b, "b"), optional_real(duration, "duration"))

    def move(self, name: str, level: int, duration: float | None = None) -> None:
        """Moves a task to ``level`` (successive adjacent swaps)."""
        self._core.move(
            _name(name, "name"), integer(level, "level"), optional_real(duration, "duration")
        )

    def clear(self, duration: float | None = None) -> None:
        """Removes every task."""
        self._core.clear(optional_real(duration, "duration"))

    def replace(self, name: str, task: Any, duration: float | None = None) -> None:
        r"""Puts ``task`` at the level of the task ``name``, which leaves.

        One blend of the stack with ``name`` and the stack with ``task`` at that level,
        :math:`(1 - \alpha)\,\dot x_{[\ldots, name, \ldots]} + \alpha\,\dot x_{[\ldots,
        task, \ldots]}`: the levels above are the same in both, so they are undisturbed. At
        the torque level, this is how a rigid contact becomes a free frame (its force going
        continuously to zero) and back. The blend starts when no other transition runs, and
        requests made meanwhile wait for it; replacing back while it runs reverses it.

        Args:
            name: The task that leaves.
            task: The task that takes its level (a name not in the stack).
            duration: Of the blend [s]; ``None`` uses the stack's default.
        """
        self._core.replace(
            _name(name, "name"), self._core_task(task), optional_real(duration, "duration")
        )

    # ------------------------------------------------------------------ bounds

    def set_bounds(self, lower: np.ndarray, upper: np.ndarray) -> None:
        """Bounds ``lower <= q̇ <= upper`` from the next step on, above every task.

        For a stack without a robot, or bounds of one's own (e.g. a velocity budget); with a
        robot and ``joint_limits``, they are intersected with its limits (a joint where the
        two do not overlap keeps the robot's).

        Args:
            lower: (nv,) [rad/s or m/s]; ``-inf`` for none.
            upper: (nv,); ``inf`` for none.

        Raises:
            InvalidInputError: a wrong size, NaN, ``lower > upper``; nothing changes.
        """
        self._core.set_bounds(real_array(lower, "lower", 1), real_array(upper, "upper", 1))

    def clear_bounds(self) -> None:
        """Removes the bounds of :meth:`set_bounds` at the next step."""
        self._core.clear_bounds()

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(lower, upper)`` used by the last step, or None if it was not bounded."""
        return self._core.bounds

    @property
    def saturation(self) -> list[_core.Saturation]:
        """The joints held at a bound by the last step (:class:`smoothstack.Saturation`).

        Each has ``joint`` (index in q̇), ``side`` (``"lower"``/``"upper"``), ``value``,
        ``level`` (the first level whose objective the bound holds back; ``len(levels)``
        for the minimum-norm level) and ``multiplier`` (>= 0).
        """
        return list(self._core.saturation)

    @property
    def active_set_changes(self) -> int:
        """Bounds added or released by the last step's active sets."""
        return self._core.active_set_changes

    # ------------------------------------------------------------------ control loop

    def step(self, dt: float, q: np.ndarray | None = None) -> np.ndarray:
        """Returns q̇ (nv,) at the stack's current time, then advances its clock by ``dt``.

        Requests made since the last step are applied (and logged) at the current time;
        a transition started now contributes with α = 0 at this step, α advancing by
        ``dt / duration`` (through the profile) at each following step.

        Args:
            dt: Control period [s], finite and >= 0.
            q: Configuration (nq,) at which the robot tasks are evaluated: every robot of
                the stack's tasks is updated once, then each task once, then the cascade —
                the whole control cycle in one C++ call, with the GIL released (a task written
                in Python takes it back for its own evaluation). Without ``q``, robot tasks are
                evaluated at their robot's last update.

        Raises:
            InvalidInputError: bad ``dt`` or ``q``, or a task's J/ref of the wrong shape or
                not finite; the stack, its clock and its transitions are unchanged.
        """
        dt = real(dt, "dt")
        if q is None:
            return self._core.step(dt)
        if type(q) is not np.ndarray or q.dtype != np.float64 or q.ndim != 1:
            q = real_array(q, "q", 1)
        return self._core.step(dt, q)

    def step_integrate(
        self, dt: float, q: np.ndarray, robot: _core.Robot
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control cycle in one C++ call: ``step(dt, q)``, then the next configuration.

        The same as ``qdot = stack.step(dt, q); q_next = robot.integrate(q, qdot, dt)``
        (``q_next = q ⊕ q̇·dt``), with one crossing into C++ instead of two: what a
        Python control loop runs, ``qdot, q = stack.step_integrate(dt, q, robot)``.

        Args:
            dt: Control period [s], finite and >= 0.
            q: Configuration (nq,) of ``robot`` at which the tasks are evaluated.
            robot: The robot whose configuration is integrated (its nv is the stack's).

        Returns:
            ``(qdot, q_next)``: q̇ (nv,) [rad/s, m/s] and the configuration (nq,) after dt.

        Raises:
            InvalidInputError: bad ``dt`` or ``q``, a robot of another nv, or a task's J/ref
                of the wrong shape or not finite; the stack, its clock and the robots are
                unchanged.
        """
        if type(dt) is not float:
            dt = real(dt, "dt")
        if type(q) is not np.ndarray or q.dtype != np.float64 or q.ndim != 1:
            q = real_array(q, "q", 1)
        if not isinstance(robot, _core.Robot):
            kind = type(robot).__name__
            raise InvalidInputError(f"robot must be a smoothstack.Robot, got {kind}")
        return self._core.step_integrate(dt, q, robot)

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
        """The stack as computed at the last step: ``name``, ``level``, ``state``, ``weight``.

        ``state`` is a :class:`smoothstack._core.EntryState`, ``weight`` the weight of the
        level's contribution in [0, 1].
        """
        return list(self._core.active)

    @property
    def transitions(self) -> list[_core.TransitionInfo]:
        """Transitions under way: ``kind`` (a ``TransitionKind``), ``tasks``, ``alpha``, ..."""
        return list(self._core.transitions)

    @property
    def events(self) -> list[_core.Event]:
        """What happened and when: ``time``, ``kind`` (an ``EventKind``), ``task``, ``other``..."""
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
        return self._core.task(str(name))

    @property
    def tasks(self) -> dict[str, Any]:
        """Tasks requested or still in the stack, by name."""
        return {n: self._core.task(n) for n in self._core.task_names()}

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
        mode = self.mode.value
        return f"Stack(nv={self.nv}, order={self.order}, mode='{mode}', busy={self.busy})"
