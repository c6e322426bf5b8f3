r"""Torque scenario files (``formulation: torque``): schema, checks and the run.

A torque scenario runs the torque-level stack of :class:`smoothstack.torque.TorqueController`
on a robot torque-controlled in MuJoCo (:class:`smoothstack.physics.TorqueSimulation`),
through the one runner (:func:`smoothstack.runner.run_schedule` with a
:class:`smoothstack.plants.TorquePlant`): its record is a :class:`smoothstack.runner.Run`
like a velocity scenario's, with the torques and forces in ``Run.signals``. The file format
is in ``docs/scenarios.md`` ("Torque scenarios").
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import InvalidInputError, UnknownNameError
from ..names import close_matches_message
from ..plants import FALL_DROP, TORQUE_OPERATIONS
from ..runner import TIME_TOLERANCE, Operation, annotate_outcome, run_schedule
from ..torque import TORQUE_TASK_TYPES, TorqueTaskSpec
from .problems import Checker, FieldPath, describe
from .reading import read_yaml
from .schema import check_stack, length_keys

__all__ = ["TorqueScenario", "load_torque_scenario", "run_torque_scenario", "FALL_DROP"]

# The keys of each section (the top's required ones first).
_TOP_KEYS = tuple(
    "robot contacts tasks timeline formulation title description initial rate duration "
    "simulator stack report".split()
)
#: The stack settings a torque scenario takes (``stack:`` and ``--set``).
STACK_KEYS = ("duration", "profile", "damping", "strategy", "skip_compatible", "mode")
# The keys of each task type (required, optional); every key given is used.
_GAINS = ("kp", "kd", "damping")
_TASK_KEYS = {
    "com": (("type",), (*_GAINS, "offset")),
    "frame": (("type", "frame"), (*_GAINS, "mask", "offset")),
    "relative_frame": (("type", "frame", "reference_frame"), (*_GAINS, "mask", "offset")),
    "posture": (("type",), _GAINS),
}
#: The keys each operation needs besides ``t`` and ``op``.
_NEEDS = {
    "push": ("task",),
    "insert": ("task", "level"),
    "remove": ("task",),
    "swap": ("task", "other"),
    "release": ("contact",),
    "make": ("contact",),
    "target": ("task", "offset", "over"),
}
# The keys of a timeline entry.
_EVENT_KEYS = ("t", "op", "task", "other", "level", "contact", "offset", "over", "duration")


@dataclass
class TorqueScenario:
    """A checked torque scenario file (:func:`load_torque_scenario`).

    It answers what the command line asks of a velocity scenario (:meth:`settings`,
    :meth:`run_length`, :meth:`summary`), so that both run through one path.
    """

    path: Path
    title: str
    robot_name: str
    configuration: str
    rate: float
    duration: float
    timestep: float
    stack: dict[str, Any]
    contacts: dict[str, str]  # name -> frame
    tasks: dict[str, TorqueTaskSpec]
    timeline: list[Operation]
    report_joints: list[str] = field(default_factory=list)
    #: ``robot.armature``: a number, one per actuated joint, or None (the robot's own).
    armature: float | tuple[float, ...] | None = None
    formulation = "torque"
    #: No kinematic robot to replay or to track (``--tracking`` is for velocity runs).
    robot = None
    warnings: list[Any] = field(default_factory=list)

    def settings(self, mode: str | None = None, /, **overrides: Any) -> dict[str, Any]:
        """The stack settings with ``mode`` and ``overrides`` applied (checked).

        Raises:
            ScenarioError: A setting a torque stack does not take, or an invalid value
                (named ``command line``).
        """
        ck = Checker("command line", {})
        if mode is not None:
            overrides["mode"] = mode
        for key in overrides:
            if key not in STACK_KEYS:
                ck.add(
                    ("stack", key),
                    "not a setting of a torque scenario; expected one of: " + ", ".join(STACK_KEYS),
                )
        given = {k: v for k, v in overrides.items() if k in STACK_KEYS}
        out = {"mode": "smooth", **self.stack}  # (the stack's default mode)
        out |= check_stack(ck, given, ("stack",), command_line=True)
        ck.raise_problems()
        return out

    def run_length(
        self, rate: float | None = None, duration: float | None = None
    ) -> tuple[float, float]:
        """``(rate [Hz], duration [s])`` with the overrides applied (checked).

        Raises:
            InvalidInputError: A rate whose period is not a whole number of physics steps
                (or not finite and > 0), or a duration under one control step.
        """
        rate = self.rate if rate is None else float(rate)
        duration = self.duration if duration is None else float(duration)
        if _substeps(rate, self.timestep) is None:
            raise InvalidInputError(
                f"the control period 1/{rate:g} s is not a whole number of physics steps"
            )
        if not (math.isfinite(duration) and duration * rate >= 0.5):
            raise InvalidInputError(f"expected at least one control step, got {duration:g} s")
        return rate, duration

    def summary(self) -> str:
        """One line: robot, contacts, tasks, operations, duration and rate."""
        return (
            f"{self.title}: torque level, robot {self.robot_name}, {len(self.contacts)} "
            f"contacts, {len(self.tasks)} tasks, {len(self.timeline)} operations over "
            f"{self.duration:g} s at {self.rate:g} Hz"
        )


def _initial_configuration(robot: Any, name: str) -> np.ndarray:
    """The configuration ``initial.configuration`` names: the robot's q0 for its default."""
    if name == "half_sitting":  # the robot's reference configuration (q0 of example-robot-data)
        return robot.q0
    if name not in robot.configurations:
        message = close_matches_message("configuration", name, robot.configurations)
        raise UnknownNameError(f"initial.configuration: {message}")
    return np.asarray(robot.configurations[name])


def run_torque_scenario(
    scenario: TorqueScenario,
    mode: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    rate: float | None = None,
    duration: float | None = None,
    label: str | None = None,
    settings: Mapping[str, Any] | None = None,
) -> Any:
    """Runs the scenario's controller on the robot in MuJoCo, from rest on its contacts.

    Args:
        scenario: A checked torque scenario.
        mode: ``"smooth"`` or ``"classic"``; None keeps the file's.
        progress: Called as ``progress(k, N)`` after each step.
        rate: Control rate [Hz] (default the scenario's); a whole number of physics steps.
        duration: Simulated time [s] (default the scenario's); later operations are left out.
        label: Stored as ``run.meta["label"]``; defaults to the mode.
        settings: Stack settings replacing the file's (:data:`STACK_KEYS`).

    Returns:
        The :class:`smoothstack.runner.Run` (``meta["formulation"] == "torque"``); it stops
        early if the robot falls (``meta["fell"]``, :data:`FALL_DROP`) or the simulation
        diverges.

    Raises:
        InvalidInputError: A bad rate or duration (:meth:`TorqueScenario.run_length`), a
            ``robot.armature`` list whose length is not the robot's number of actuated
            joints; before anything runs.
        UnknownNameError: An ``initial.configuration`` the robot does not have, or a joint of
            ``report.joints`` it does not have; before anything runs.
        ScenarioError: A bad setting.
    """
    from ..physics import TorqueSimulation, place_on_floor
    from ..plants import TorquePlant
    from ..robot import Robot
    from ..torque import TorqueController

    rate, duration = scenario.run_length(rate, duration)
    cfg = scenario.settings(mode, **dict(settings or {}))
    substeps = _substeps(rate, scenario.timestep)
    robot = Robot.from_example(scenario.robot_name, armature=scenario.armature)
    feet = list(scenario.contacts.values())
    for joint in scenario.report_joints:  # the report's joints, before anything runs
        robot.joint_id(joint)
    q0 = place_on_floor(robot, _initial_configuration(robot, scenario.configuration), feet=feet)
    sim = TorqueSimulation(robot, q0, timestep=scenario.timestep, feet=feet)
    controller = TorqueController(robot, q0, scenario.contacts, scenario.tasks, cfg)
    plant = TorquePlant(controller, sim, substeps)
    # As a velocity run's: operations at or after the end are left out, and listed.
    schedule = [op for op in scenario.timeline if op.time < duration - TIME_TOLERANCE]
    skipped = [op.as_dict() for op in scenario.timeline if op.time >= duration - TIME_TOLERANCE]
    mode = str(cfg.get("mode", "smooth"))
    meta = {
        "mode": mode,
        "label": label or mode,
        "scenario": str(scenario.path),
        "title": scenario.title,
        "settings": cfg,
        "skipped_operations": skipped,
        "robot": scenario.robot_name,
        "report_joints": scenario.report_joints,
        "velocity_unit": "rad/s",
    }
    recorded = {**controller.tasks}
    run = run_schedule(
        robot,
        controller.stack,
        recorded,
        schedule,
        rate=rate,
        duration=duration,
        progress=progress,
        meta=meta,
        plant=plant,
    )
    return annotate_outcome(run, controller.stack)


def _substeps(rate: float, timestep: float) -> int | None:
    """Physics steps per control period [1/rate s], or None if it is not a whole number."""
    n = int(round(1.0 / (rate * timestep))) if rate * timestep > 0 else 0  # also NaN
    return n if n >= 1 and abs(n * timestep * rate - 1.0) <= 1e-9 else None


def load_torque_scenario(path: str | os.PathLike[str]) -> TorqueScenario:
    """Reads and checks a torque scenario file.

    Raises:
        ScenarioError: every problem of the file, each at its line (nothing is built).
    """
    path = Path(path)
    data, marks = read_yaml(path, str(path))
    ck = Checker(str(path), marks)
    if not ck.mapping(data, (), "the sections of a torque scenario"):
        ck.raise_problems()
    ck.keys(data, (), _TOP_KEYS[:4], _TOP_KEYS)
    if data.get("formulation") != "torque":
        ck.add(("formulation",), "must be 'torque' for a torque scenario")

    def section(key: str, what: str, keys: Any = None) -> Mapping:
        # The section if it is a mapping (its keys checked against `keys` if given), else {}.
        value = data.get(key, {})
        if not ck.mapping(value, (key,), what):
            return {}
        if keys is not None:
            ck.keys(value, (key,), (), keys)
        return value

    def names(key: str) -> tuple[str, ...] | None:
        # The file's names (also those with a problem), None if the section is not a mapping:
        # the timeline's names are unknown then, not wrong.
        return tuple(str(k) for k in data[key]) if isinstance(data.get(key), Mapping) else None

    top = {"robot": "talos", "armature": None, "rate": 1000.0, "duration": 1.0}
    lengths = {key: spec.read for key, spec in length_keys(ck).items()}
    top |= ck.fields(data, (), {"robot": partial(_robot, ck), **lengths})
    if isinstance(top["robot"], tuple):
        top["robot"], top["armature"] = top["robot"]
    text = partial(ck.string, what="a text")
    about = ck.fields(data, (), {"title": text, "description": text})
    initial = section("initial", "the initial state", ("configuration",))
    name = partial(ck.string, what="a configuration name")
    initial = {"configuration": "half_sitting"} | ck.fields(
        initial, ("initial",), {"configuration": name}
    )
    sim = section("simulator", "the simulator settings", ("timestep",))
    seconds = partial(ck.number, positive=True, unit="s", what="a timestep")
    timestep = ck.fields(sim, ("simulator",), {"timestep": seconds}).get("timestep", 1e-3)
    if top["rate"] and timestep and _substeps(top["rate"], timestep) is None:
        ck.add(("simulator", "timestep"), "the control period must be a whole number of steps")
    # The stack settings the torque level takes, read as the velocity scenarios' are.
    stack = section("stack", "the stack settings", STACK_KEYS)
    stack = check_stack(ck, {k: v for k, v in stack.items() if k in STACK_KEYS}, ("stack",))
    contacts: dict[str, str] = {}
    for name, frame in section("contacts", "the contacts {name: frame}").items():
        if ck.string(frame, ("contacts", name), what="the frame's name") is not None:
            contacts[str(name)] = frame
    if not contacts:
        ck.add(("contacts",), "needs at least one contact")
    tasks = {}
    for name, spec in section("tasks", "the tasks {name: {type: ...}}").items():
        task = _check_task(ck, str(name), spec)
        if task:
            tasks[task.name] = task
    events = data.get("timeline", [])
    if not isinstance(events, list):
        ck.add(("timeline",), f"expected a list of operations, got {describe(events)}")
        events = []
    timeline: list[Operation] = []
    for i, entry in enumerate(events):
        event = _check_event(ck, ("timeline", i), entry, names("tasks"), names("contacts"))
        if event is None:
            continue
        if timeline and event.time < timeline[-1].time:
            ck.add(("timeline", i, "t"), "times must not decrease")
        timeline.append(event)
    report = section("report", "the report settings", ("joints",))
    joints = report.get("joints", [])
    if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints):
        ck.add(("report", "joints"), f"expected a list of joint names, got {describe(joints)}")
    ck.raise_problems()
    top["robot_name"] = top.pop("robot")
    return TorqueScenario(
        path=path,
        warnings=list(ck.warnings),
        title=about.get("title") or path.stem,
        configuration=initial["configuration"],
        timestep=timestep,
        stack=stack,
        contacts=contacts,
        tasks=tasks,
        timeline=timeline,
        report_joints=list(joints),
        **top,
    )


def _robot(ck: Checker, value: Any, path: FieldPath) -> str | tuple | None:
    """``robot:``: an example-robot-data name, or ``{name, armature}``.

    ``armature`` [kg·m²] is the motors' inertia at the joints of the simulated robot and of the
    controller's model: a number ≥ 0 for every actuated joint, or a list of them, one per
    actuated joint (its length checked when the robot is loaded); absent, the robot's own (the
    SRDF's rotor parameters, e.g. TALOS's 0.1 kg·m²).
    """
    name = partial(ck.string, what="an example-robot-data name")
    if not isinstance(value, Mapping):
        return name(value, path)
    ck.keys(value, path, ("name",), ("name", "armature"), "in 'robot'")
    inertia = partial(ck.number, minimum=0.0, unit="kg·m²", what="an armature")

    def armature(item: Any, apath: FieldPath) -> Any:
        if isinstance(item, list):
            got = ck.vector(item, apath, None, unit="kg·m²")
            if got is not None and not np.all(got >= 0.0):
                ck.add(apath, "expected armatures >= 0 [kg·m²]")
                return None
            return None if got is None else tuple(map(float, got))
        return inertia(item, apath)

    got = ck.fields(value, path, {"name": name, "armature": armature})
    if "name" not in got or any(v is None for v in got.values()):
        return None
    return got["name"], got.get("armature")


def _mask(ck: Checker, value: Any, path: FieldPath) -> tuple[bool, ...] | None:
    """A mask in the velocity level's dialect (:func:`smoothstack.tasks.parse_mask`).

    Letters of ``xyzrpy``, axis names (``x y z rx ry rz``), ``all``/``linear``/``angular`` and
    the other aliases, or 6 booleans (x, y, z, then the rotations).
    """
    from ..tasks.base import parse_mask

    if isinstance(value, str) or (
        isinstance(value, list)
        and (all(isinstance(m, bool) for m in value) or all(isinstance(m, str) for m in value))
    ):
        try:
            return tuple(bool(b) for b in parse_mask(value))
        except InvalidInputError as exc:
            ck.add(path, str(exc))
            return None
    ck.add(
        path,
        "expected axis letters of 'xyzrpy', axis names (x y z rx ry rz), all, linear, angular "
        f"or 6 booleans, got {describe(value)}",
    )
    return None


def _check_task(ck: Checker, name: str, spec: Any) -> TorqueTaskSpec | None:
    path = ("tasks", name)
    if not ck.mapping(spec, path, f"the parameters of task {name!r}"):
        return None
    kind = ck.string(spec.get("type"), path + ("type",), TORQUE_TASK_TYPES)
    context = f"for a task of type '{kind}'" if kind else ""
    required, optional = _TASK_KEYS.get(kind, (("type",), ()))
    ck.keys(spec, path, required, optional, context)
    if kind is None:
        return None
    frame = partial(ck.string, what="a frame name")
    readers = {
        "kp": partial(ck.number, minimum=0.0, unit="1/s²", what="a gain"),
        "kd": partial(ck.number, minimum=0.0, unit="1/s", what="a gain"),
        "damping": partial(ck.number, minimum=0.0, unit="units of J²", what="a damping"),
        "frame": frame,
        "reference_frame": frame,
        "mask": partial(_mask, ck),
        "offset": partial(_offset, ck),
    }
    got = {"kp": 0.0, "mask": (True,) * 6, **ck.fields(spec, path, readers)}
    if any(v is None for v in got.values()):
        return None
    got.setdefault("kd", 2.0 * math.sqrt(got["kp"]))
    got["offset"], got["rotation"] = got.get("offset", ((0.0, 0.0, 0.0),) * 2)
    return TorqueTaskSpec(name, kind, **got)


def _offset(ck: Checker, value: Any, path: FieldPath) -> tuple | None:
    """A task's ``offset``: (position [m], rpy [rad]) of its target from the initial pose."""
    if not ck.mapping(value, path, "an offset {position, rpy_rad}"):
        return None
    ck.keys(value, path, (), ("position", "rpy_rad"))
    vector = partial(ck.vector, size=3)
    readers = {"position": partial(vector, unit="m"), "rpy_rad": partial(vector, unit="rad")}
    got = {"position": np.zeros(3), "rpy_rad": np.zeros(3), **ck.fields(value, path, readers)}
    if any(v is None for v in got.values()):
        return None
    return tuple(map(float, got["position"])), tuple(map(float, got["rpy_rad"]))


def _check_event(
    ck: Checker,
    path: FieldPath,
    e: Any,
    tasks: Sequence[str] | None,
    contacts: Sequence[str] | None,
) -> Operation | None:
    """A timeline entry (names among ``tasks`` and ``contacts``), None if it has a problem."""
    if not ck.mapping(e, path, "an operation {t, op, ...}"):
        return None
    op = ck.string(e.get("op"), path + ("op",), TORQUE_OPERATIONS)
    ck.keys(e, path, ("t", *_NEEDS.get(op, ())), _EVENT_KEYS, f"for '{op}'" if op else "")
    seconds = partial(ck.number, minimum=0.0, unit="s", what="a duration")
    readers = {
        "t": partial(ck.number, minimum=0.0, unit="s", what="a time"),
        "task": partial(ck.string, choices=tasks),
        "other": partial(ck.string, choices=tasks),
        "level": partial(ck.integer, minimum=0, what="a level"),
        "contact": partial(ck.string, choices=contacts),
        "offset": partial(ck.vector, size=3, unit="m"),
        "over": seconds,
        "duration": seconds,
    }
    got = ck.fields(e, path, readers)
    ok = op is not None and "t" in e and got.get("level", 0) >= 0
    ok = ok and all(key in e for key in _NEEDS.get(op, ()))  # (a missing one is a problem)
    if not ok or any(v is None for v in got.values()):
        return None
    if "offset" in got:
        got["offset"] = tuple(map(float, got["offset"]))
    got["time"], got["name"] = got.pop("t"), got.pop("contact", None)
    return Operation(op=op, **got)
