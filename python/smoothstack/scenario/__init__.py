"""Scenario files: a robot, its tasks and a timeline of stack operations, in YAML.

A scenario describes one experiment completely (see ``docs/scenarios.md`` for the file
format)::

    robot: ur5
    rate: 500            # Hz
    duration: 4.0        # s
    stack: {duration: 0.3, damping: 1.0e-3}
    tasks:
      tool: {type: frame, frame: tool0, mask: xyz,
             target: {relative: {translation: [0.1, 0.0, -0.1]}}}
      posture: {type: posture, gain: 1.0}
    timeline:
      - {t: 0.0, op: push, task: posture}
      - {t: 0.5, op: insert, task: tool, level: 0}

:func:`load_scenario` reads and checks a file without running anything: every problem
found (unknown keys, wrong types, unknown robot, frame or joint names, operations that
the stack refuses at that time...) is reported at once in one
:class:`~smoothstack.exceptions.ScenarioError` whose message gives, for each problem, the
file, the line, the field (e.g. ``tasks.left_hand.gain``) and what was expected.
:meth:`Scenario.build` creates the robot tasks, the stack and the schedule, and
:func:`run_scenario` runs them with :func:`smoothstack.runner.run_schedule`.

A file with ``formulation: torque`` is a torque scenario (:mod:`.torque`): its own schema,
read by :func:`load_torque_scenario`, run by the same :func:`run_scenario`.

The modules, in the order a file goes through them: see ``docs/architecture.md``.
"""

from ..stack import MODES, OPERATIONS
from .loading import Scenario, load_scenario
from .problems import Problem
from .reading import MAX_ALIAS_VALUES, MAX_FILE_BYTES, MAX_NESTING
from .running import LinearRecord, PointRobot, run_scenario
from .schema import STACK_DEFAULTS, RobotSpec, TimelineEntry, parse_override
from .task_schema import TASK_TYPES, TaskSpec
from .torque import TorqueScenario, load_torque_scenario, run_torque_scenario
from .validation import MAX_STEPS

__all__ = [
    "MODES",
    "OPERATIONS",
    "STACK_DEFAULTS",
    "TASK_TYPES",
    "MAX_ALIAS_VALUES",
    "MAX_FILE_BYTES",
    "MAX_NESTING",
    "MAX_STEPS",
    "LinearRecord",
    "PointRobot",
    "Problem",
    "RobotSpec",
    "Scenario",
    "TaskSpec",
    "TimelineEntry",
    "TorqueScenario",
    "load_scenario",
    "load_torque_scenario",
    "parse_override",
    "run_scenario",
    "run_torque_scenario",
]
