"""A checked scenario: :func:`load_scenario` runs the checks in order, :class:`Scenario` holds them.

Loading is in three passes, each reporting every problem it finds at once: the sections
without the robot (:mod:`~smoothstack.scenario.schema`) and the timeline's dry run on a
real stack (:mod:`~smoothstack.scenario.validation`); the robot; the tasks built at the
initial configuration (:mod:`~smoothstack.scenario.building`) and the size of a run.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .building import build_tasks, initial_q, load_robot, obstacle_motion
from .problems import Checker, FieldPath, Problem, suggest
from .reading import read_yaml
from .schema import RobotSpec, TimelineEntry, check_sections, check_stack, length_keys
from .task_schema import ObstacleSpec, TaskSpec
from .validation import check_steps, replay_timeline


@dataclass
class Scenario:
    """A checked scenario (see :func:`load_scenario`); build it or run it.

    Attributes:
        path: The scenario file.
        title: ``title:`` or the file's stem.
        description: ``description:`` (free text) or ``""``.
        robot_spec: Where the robot comes from, ``None`` for a robot-free scenario.
        robot: The loaded robot (reused by every build), ``None`` if robot-free.
        nv: Number of velocity variables.
        variables: Names of the velocity variables (robot-free: ``variables:``).
        rate: Control rate [Hz].
        duration: Length of a run [s].
        stack: The stack settings, defaults filled in (see :data:`STACK_DEFAULTS`); the
            ``limits:`` section's ``enabled``, ``margin``, ``gain``, ``acceleration`` are
            its ``joint_limits``, ``limit_margin``, ``limit_gain``, ``limit_acceleration``.
        bounds: ``(lower, upper)`` on q̇ of a robot-free ``limits:`` section, or None.
        tasks: name -> :class:`TaskSpec`, in file order.
        timeline: The operations, in time order.
        initial: The ``initial:`` section, checked.
        report: The ``report:`` section (``joint``, ``velocity_task``).
        obstacles: name -> :class:`ObstacleSpec` of the ``obstacles:`` section (the world of
            the ``collision`` tasks).
        warnings: Things that are valid but probably unintended (e.g. an unused task).
    """

    path: Path
    title: str
    description: str
    robot_spec: RobotSpec | None
    robot: Any
    nv: int
    variables: list[str]
    rate: float
    duration: float
    stack: dict[str, Any]
    tasks: dict[str, TaskSpec]
    timeline: list[TimelineEntry]
    initial: dict[str, Any]
    report: dict[str, Any]
    bounds: tuple[np.ndarray, np.ndarray] | None = None
    obstacles: dict[str, ObstacleSpec] = field(default_factory=dict)
    warnings: list[Problem] = field(default_factory=list)
    _marks: dict[FieldPath, int] = field(default_factory=dict, repr=False)
    _label: str = ""
    _record_width: tuple[int, int, tuple[int, ...]] = (0, 0, ())
    formulation = "velocity"  # (a class attribute: torque scenarios are TorqueScenario)

    # -------------------------------------------------------------- settings
    def settings(self, mode: str | None = None, /, **overrides: Any) -> dict[str, Any]:
        """The stack settings with ``mode`` and ``overrides`` applied (checked).

        Raises:
            ScenarioError: An unknown setting or an invalid value (named ``command line``).
        """
        ck = Checker("command line", {})
        if mode is not None:
            overrides["mode"] = mode
        out = {**self.stack, **check_stack(ck, overrides, ("stack",), command_line=True)}
        ck.raise_problems()
        for warning in ck.warnings:  # an old name
            warnings.warn(str(warning), FutureWarning, stacklevel=2)
        return out

    def run_length(
        self, rate: float | None = None, duration: float | None = None
    ) -> tuple[float, float]:
        """``(rate [Hz], duration [s])`` with the overrides applied (checked).

        Raises:
            ScenarioError: A rate or duration that is not > 0, or too many steps
                (:data:`MAX_STEPS`, or records above ``runner.MAX_RECORD_BYTES``).
        """
        ck = Checker("command line", {})
        given = {k: v for k, v in (("rate", rate), ("duration", duration)) if v is not None}
        keys = {k: replace(key, default=getattr(self, k)) for k, key in length_keys(ck).items()}
        got = ck.section(given, (), keys)
        if not ck.problems:
            check_steps(ck, got["rate"], got["duration"], self._record_width, ("duration",))
        ck.raise_problems()
        return float(got["rate"]), float(got["duration"])

    # -------------------------------------------------------------- building
    def initial_configuration(self) -> np.ndarray:
        """The initial configuration ``q0`` (``(nq,)``; robot-free: ``(nv,)``)."""
        ck = Checker(self._label, self._marks)
        q0 = initial_q(ck, self)
        ck.raise_problems()
        return q0

    def build(
        self, mode: str | None = None, /, **overrides: Any
    ) -> tuple[Any, Any, dict, list, Any]:
        """Create the tasks, an empty stack and the schedule.

        Args:
            mode: ``"smooth"`` or ``"classic"``; ``None`` keeps ``stack.mode``.
            **overrides: Stack settings that replace the file's (keys of
                :data:`STACK_DEFAULTS`, e.g. ``damping=1e-2``, ``duration=0.5``).

        Returns:
            ``(robot, stack, tasks, operations, q0)``: the robot (``None`` if robot-free),
            a :class:`smoothstack.Stack`, name -> task (robot tasks and
            :class:`smoothstack.LinearTask`), the :class:`smoothstack.runner.Operation`
            list (tasks by name) and the initial configuration.

        Raises:
            ScenarioError: An invalid mode or override.
        """
        return self.build_run(mode, **overrides)[:5]

    def build_run(self, mode: str | None = None, /, **overrides: Any) -> tuple[Any, ...]:
        """What :meth:`build` gives, and the motion of the world.

        Returns:
            ``(robot, stack, tasks, operations, q0, before_step)``: ``before_step(t)`` moves
            the obstacles that have a ``velocity`` to their place at t [s] (``None`` if none
            moves).
        """
        from ..stack import Stack

        cfg = self.settings(mode, **overrides)
        q0 = self.initial_configuration()
        ck = Checker(self._label, self._marks)
        world: dict[str, Any] = {}
        tasks = build_tasks(ck, self, q0, world)
        ck.raise_problems()
        stack = Stack(self.nv, **cfg)
        if self.bounds is not None:
            stack.set_bounds(*self.bounds)
        ops = [e.operation() for e in self.timeline]
        before_step = obstacle_motion(self, world.get("collision"))
        return self.robot, stack, tasks, ops, q0, before_step

    def summary(self) -> str:
        """One line: robot, tasks, operations, duration, rate and stack settings."""
        who = (
            f"robot {self.robot_spec.describe()} (nv {self.nv})"
            if self.robot_spec
            else f"no robot (nv {self.nv})"
        )
        s = self.stack
        return (
            f"{self.title}: {who}, {len(self.tasks)} tasks, {len(self.timeline)} operations "
            f"over {self.duration:g} s at {self.rate:g} Hz, {s['mode']} stack "
            f"(transition {s['duration']:g} s, {s['profile']}, damping {s['damping']:g})"
        )


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and check a scenario file (nothing is run and nothing is written).

    The timeline is replayed on a real stack (a dry run, stepped along the run to warn of
    transitions that cannot finish); the robot is loaded (to check frame and joint names)
    and every task is built once at the initial configuration.

    Args:
        path: The YAML file.

    Returns:
        The :class:`Scenario`.

    Raises:
        ScenarioError: Every problem found, each with file, line, field and what was
            expected (``err.problems`` lists them as :class:`Problem`).
    """
    label = str(path)
    file = Path(path)
    data, marks = read_yaml(file, label)
    ck = Checker(label, marks)
    fields, names = check_sections(ck, data, file)
    if names is not None:
        replay_timeline(
            ck, fields["timeline"], names, fields["stack"], fields["rate"], fields["duration"]
        )
    ck.raise_problems()

    # Second pass: the robot, and what needs its model.
    spec, report = fields["robot_spec"], fields["report"]
    robot = load_robot(ck, spec) if spec is not None else None
    ck.raise_problems()
    if robot is not None:
        fields["nv"] = robot.nv
        fields["variables"] = list(robot.joint_names)
    elif not fields["variables"]:
        fields["variables"] = [f"v{i}" for i in range(fields["nv"])]  # nv is bounded by J now
    joint, names = report.get("joint"), fields["variables"]
    if joint is not None and joint not in names:
        from ..names import close_matches_message

        ck.add(
            ("report", "joint"),
            close_matches_message("joint", joint, names)
            if robot is not None
            else f"unknown variable {joint!r}{suggest(joint, names)}; the variables are: "
            + ", ".join(names),
        )
    sc = Scenario(
        path=file, robot=robot, warnings=ck.warnings, _marks=marks, _label=label, **fields
    )

    # Third pass: the tasks, built at the initial configuration, and the size of a run.
    q0 = initial_q(ck, sc)
    built = build_tasks(ck, sc, q0)
    if not ck.problems:
        nq = robot.nq if robot is not None else sc.nv
        sc._record_width = (nq, sc.nv, tuple(int(t.dim) for t in built.values()))
        check_steps(ck, sc.rate, sc.duration, sc._record_width, ("duration",))
    ck.raise_problems()
    return sc
