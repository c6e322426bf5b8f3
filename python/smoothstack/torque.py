r"""The torque-level stack on a simulated robot: scenario, controller, run, metrics and report.

A torque scenario (``formulation: torque`` in its file) runs the torque-level stack of
:class:`smoothstack.InverseDynamics` on a robot torque-controlled in MuJoCo
(:class:`smoothstack.physics.TorqueSimulation`). Once per control step, at the measured state:

.. math::

    \text{compute}(q, v) \;\to\; x = (\dot v, f) = \text{stack.step}(dt) \;\to\;
    \tau = T x + t \;\to\; \text{simulator}

The stack is the one :class:`smoothstack.Stack` over ``nx = nv + nf`` variables:

* level 0: the floating-base rows of the dynamics (:class:`FloatingBaseTask`), then one level
  per contact, rigid (:class:`ContactTask`) or released (:class:`ZeroForceTask`: no force);
* the scenario's acceleration tasks (CoM, frames, posture), scheduled by the timeline with the
  same operations as the velocity stack: ``push``, ``insert``, ``remove``, ``swap``;
* the contact changes ``release`` and ``make``: :meth:`Stack.replace` of the contact's level,
  so the contact force goes continuously to (or from) zero over the transition;
* reference motions ``target`` (a minimum-jerk move of a task's target: smooth by itself);
* last: the force regularisation towards an even share of the weight, then the minimum norm.

Classic mode applies every operation at once, as the other libraries do: the torques jump.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from . import _core
from .exceptions import InvalidInputError, NumericalError
from .scenario.problems import Problem, field_name, scenario_error
from .scenario.reading import read_yaml

__all__ = [
    "TorqueScenario",
    "TorqueRun",
    "load_torque_scenario",
    "run_torque",
    "torque_metrics",
    "write_torque_report",
]

#: The timeline's operations: the stack's, the contact changes, and reference motions.
TORQUE_OPERATIONS = ("push", "insert", "remove", "swap", "release", "make", "target")
_TASK_TYPES = ("com", "frame", "relative_frame", "posture")
_MASKS = {
    "all": [True] * 6,
    "linear": [True] * 3 + [False] * 3,
    "angular": [False] * 3 + [True] * 3,
}
#: A run counts as a fall when the base drops this much below its initial height [m].
FALL_DROP = 0.15


# ---------------------------------------------------------------------- scenario


@dataclass(frozen=True)
class TorqueTaskSpec:
    """A task of the ``tasks:`` section: its type, gains and target (SI units, rad)."""

    name: str
    type: str
    kp: float
    kd: float
    damping: float | None = None  # of its level (None: the stack's)
    frame: str | None = None
    reference_frame: str | None = None  # a relative_frame task's frame B
    mask: tuple[bool, ...] = ()
    offset: tuple[float, ...] = (0.0, 0.0, 0.0)  # of the target from the initial pose [m]
    rotation: tuple[float, ...] = (0.0, 0.0, 0.0)  # rpy of the target from it [rad]


@dataclass(frozen=True)
class TorqueEvent:
    """One entry of the ``timeline:`` section."""

    t: float
    op: str
    task: str | None = None
    other: str | None = None
    level: int | None = None
    contact: str | None = None
    offset: tuple[float, float, float] | None = None
    over: float = 0.0
    duration: float | None = None


@dataclass
class TorqueScenario:
    """A checked torque scenario file (:func:`load_torque_scenario`)."""

    file: str
    title: str
    robot: str
    configuration: str
    rate: float
    duration: float
    timestep: float
    stack: dict[str, Any]
    contacts: dict[str, str]  # name -> frame
    tasks: dict[str, TorqueTaskSpec]
    timeline: list[TorqueEvent]
    report_joints: list[str] = field(default_factory=list)


class _Check:
    """Collects the problems of a file, each at its line."""

    def __init__(self, label: str, marks: Mapping[tuple, int]) -> None:
        self.label, self.marks, self.problems = label, marks, []

    def fail(self, path: tuple, message: str) -> None:
        line = None
        for k in range(len(path), -1, -1):
            if path[:k] in self.marks:
                line = self.marks[path[:k]]
                break
        self.problems.append(Problem(self.label, line, field_name(path), message))

    def number(
        self,
        data: Mapping,
        key: str,
        path: tuple,
        default: Any = None,
        low: float = 0.0,
        strict: bool = False,
    ) -> float:
        value = data.get(key, default)
        ok = (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        )
        if not ok or value < low or (strict and value == low):
            sign = ">" if strict else ">="
            self.fail(path + (key,), f"must be a finite number {sign} {low:g}, got {value!r}")
            return float(default) if isinstance(default, (int, float)) else 1.0
        return float(value)

    def vector(self, value: Any, n: int, path: tuple) -> tuple[float, ...]:
        if (
            not isinstance(value, list)
            or len(value) != n
            or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in value
            )
        ):
            self.fail(path, f"must be a list of {n} finite numbers, got {value!r}")
            return (0.0,) * n
        return tuple(float(v) for v in value)

    def keys(self, data: Any, path: tuple, allowed: Sequence[str], required: Sequence[str] = ()):
        if not isinstance(data, dict):
            self.fail(path, f"must be a mapping, got {data!r}")
            return {}
        for key in data:
            if key not in allowed:
                self.fail(path + (key,), f"unknown key; expected one of {', '.join(allowed)}")
        for key in required:
            if key not in data:
                self.fail(path, f"missing key {key!r}")
        return data


def load_torque_scenario(path: str | Path) -> TorqueScenario:
    """Reads and checks a torque scenario file.

    Raises:
        ScenarioError: every problem of the file, each at its line (nothing is built).
    """
    path = Path(path)
    data, marks = read_yaml(path, str(path))
    ck = _Check(str(path), marks)
    top = ck.keys(
        data,
        (),
        (
            "formulation",
            "title",
            "description",
            "robot",
            "initial",
            "rate",
            "duration",
            "simulator",
            "stack",
            "contacts",
            "tasks",
            "timeline",
            "report",
        ),
        ("formulation", "robot", "contacts", "tasks", "timeline"),
    )
    if top.get("formulation") != "torque":
        ck.fail(("formulation",), "must be 'torque' for a torque scenario")
    robot = top.get("robot", "talos")
    if not isinstance(robot, str):
        ck.fail(("robot",), "must be an example-robot-data name")
    initial = ck.keys(top.get("initial", {}), ("initial",), ("configuration",))
    rate = ck.number(top, "rate", (), 1000.0, strict=True)
    duration = ck.number(top, "duration", (), 1.0, strict=True)
    sim = ck.keys(top.get("simulator", {}), ("simulator",), ("timestep",))
    timestep = ck.number(sim, "timestep", ("simulator",), 1e-3, strict=True)
    if (
        rate > 0
        and timestep > 0
        and abs(round(1.0 / (rate * timestep)) * timestep * rate - 1) > 1e-9
    ):
        ck.fail(("simulator", "timestep"), "the control period must be a whole number of steps")
    stack = dict(ck.keys(top.get("stack", {}), ("stack",), tuple(_STACK_KEYS)))
    for key in ("duration", "damping"):
        if key in stack:
            stack[key] = ck.number(stack, key, ("stack",))
    for key in ("profile", "strategy", "mode"):
        if key in stack and not isinstance(stack[key], str):
            ck.fail(("stack", key), f"must be a name, got {stack[key]!r}")
            del stack[key]
    if "skip_compatible" in stack and not isinstance(stack["skip_compatible"], bool):
        ck.fail(("stack", "skip_compatible"), "must be true or false")
        del stack["skip_compatible"]
    try:  # the stack's own checks (ranges, names), at the file's line
        _core.Stack(1, **stack)
    except InvalidInputError as err:
        ck.fail(("stack",), f"not a valid stack setting: {err}")
    contacts: dict[str, str] = {}
    for name, frame in ck.keys(
        top.get("contacts", {}), ("contacts",), tuple(top.get("contacts", {}) or ())
    ).items():
        if not isinstance(frame, str):
            ck.fail(("contacts", name), "must be the frame's name")
        else:
            contacts[str(name)] = frame
    if not contacts:
        ck.fail(("contacts",), "needs at least one contact")
    tasks = {}
    for name, spec in (top.get("tasks") or {}).items():
        task = _check_task(ck, str(name), spec)
        if task:
            tasks[task.name] = task
    timeline = [
        _check_event(ck, i, e, tasks, contacts) for i, e in enumerate(top.get("timeline") or [])
    ]
    timeline = [e for e in timeline if e is not None]
    for i in range(1, len(timeline)):
        if timeline[i].t < timeline[i - 1].t:
            ck.fail(("timeline", i, "t"), "times must not decrease")
    report = ck.keys(top.get("report", {}), ("report",), ("joints",))
    joints = report.get("joints", [])
    if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints):
        ck.fail(("report", "joints"), "must be a list of joint names")
        joints = []
    if ck.problems:
        raise scenario_error(ck.problems)
    return TorqueScenario(
        file=str(path),
        title=str(top.get("title", path.stem)),
        robot=robot,
        configuration=str(initial.get("configuration", "half_sitting")),
        rate=rate,
        duration=duration,
        timestep=timestep,
        stack=stack,
        contacts=contacts,
        tasks=tasks,
        timeline=timeline,
        report_joints=list(joints),
    )


_STACK_KEYS = ("duration", "profile", "damping", "strategy", "skip_compatible", "mode")


def _check_task(ck: _Check, name: str, spec: Any) -> TorqueTaskSpec | None:
    path = ("tasks", name)
    spec = ck.keys(
        spec,
        path,
        ("type", "frame", "reference_frame", "kp", "kd", "damping", "mask", "offset"),
        ("type",),
    )
    kind = spec.get("type")
    if kind not in _TASK_TYPES:
        ck.fail(path + ("type",), f"must be one of {', '.join(_TASK_TYPES)}, got {kind!r}")
        return None
    kp = ck.number(spec, "kp", path, 0.0)
    kd = ck.number(spec, "kd", path, 2.0 * math.sqrt(kp))
    damping = ck.number(spec, "damping", path) if "damping" in spec else None
    frame = spec.get("frame")
    if kind in ("frame", "relative_frame") and not isinstance(frame, str):
        ck.fail(path + ("frame",), f"a {kind} task needs the frame's name")
    reference = spec.get("reference_frame")
    if kind == "relative_frame" and not isinstance(reference, str):
        ck.fail(path + ("reference_frame",), "a relative_frame task needs the frame B's name")
    mask = spec.get("mask", "all")
    if isinstance(mask, list) and len(mask) == 6 and all(isinstance(m, bool) for m in mask):
        rows = tuple(mask)
    elif isinstance(mask, str) and mask in _MASKS:
        rows = tuple(_MASKS[mask])
    else:
        ck.fail(path + ("mask",), f"must be one of {', '.join(_MASKS)} or 6 booleans")
        rows = tuple(_MASKS["all"])
    offset = ck.keys(spec.get("offset", {}), path + ("offset",), ("position", "rpy_rad"))
    position = ck.vector(offset.get("position", [0.0, 0.0, 0.0]), 3, path + ("offset", "position"))
    rpy = ck.vector(offset.get("rpy_rad", [0.0, 0.0, 0.0]), 3, path + ("offset", "rpy_rad"))
    return TorqueTaskSpec(name, kind, kp, kd, damping, frame, reference, rows, position, rpy)


def _check_event(ck, i, e, tasks, contacts) -> TorqueEvent | None:
    path = ("timeline", i)
    e = ck.keys(
        e,
        path,
        ("t", "op", "task", "other", "level", "contact", "offset", "over", "duration"),
        ("t", "op"),
    )
    op = e.get("op")
    if op not in TORQUE_OPERATIONS:
        ck.fail(path + ("op",), f"must be one of {', '.join(TORQUE_OPERATIONS)}, got {op!r}")
        return None
    t = ck.number(e, "t", path, 0.0)
    for key in ("task", "other"):
        if key in e and e[key] not in tasks:
            ck.fail(path + (key,), f"no task {e[key]!r} in tasks:")
    needs = {
        "push": ("task",),
        "insert": ("task", "level"),
        "remove": ("task",),
        "swap": ("task", "other"),
        "release": ("contact",),
        "make": ("contact",),
        "target": ("task", "offset", "over"),
    }[op]
    for key in needs:
        if key not in e:
            ck.fail(path, f"{op!r} needs {key!r}")
    if "contact" in e and e["contact"] not in contacts:
        ck.fail(path + ("contact",), f"no contact {e['contact']!r} in contacts:")
    level = e.get("level")
    if level is not None and (not isinstance(level, int) or isinstance(level, bool) or level < 0):
        ck.fail(path + ("level",), f"must be an integer >= 0, got {level!r}")
    offset = ck.vector(e["offset"], 3, path + ("offset",)) if "offset" in e else None
    over = ck.number(e, "over", path, 0.0)
    duration = ck.number(e, "duration", path, 0.0) if "duration" in e else None
    return TorqueEvent(
        t, op, e.get("task"), e.get("other"), level, e.get("contact"), offset, over, duration
    )


# ---------------------------------------------------------------------- controller


def _rpy(rpy: Sequence[float]) -> np.ndarray:
    return pin.rpy.rpyToMatrix(*[float(a) for a in rpy])


class _MinimumJerk:
    """A move of a 3-vector from a to b over [t0, t0 + T]: C2, at rest at both ends."""

    def __init__(self, a: np.ndarray, b: np.ndarray, t0: float, T: float) -> None:
        self.a, self.b, self.t0, self.T = a, b, t0, max(T, 1e-9)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = min(max((t - self.t0) / self.T, 0.0), 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / self.T
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / self.T**2
        d = self.b - self.a
        return self.a + p * d, dp * d, ddp * d


class TorqueController:
    """The torque-level stack of a scenario on a robot: its dynamics, tasks and stack.

    Args:
        scenario: The checked scenario.
        robot: The robot (a free flyer, with the scenario's contact frames).
        q0: The initial configuration (nq,): the targets are given from its poses.
        mode: ``"smooth"`` or ``"classic"``.
    """

    def __init__(self, scenario: TorqueScenario, robot: Any, q0: np.ndarray, mode: str) -> None:
        self.scenario, self.robot = scenario, robot
        dyn = _core.InverseDynamics(robot)
        for name, frame in scenario.contacts.items():
            dyn.add_contact(name, frame, _core.ContactType.FRAME_6D)
        self.weight = float(sum(inertia.mass for inertia in robot.model.inertias)) * 9.81
        self.dynamics = dyn
        options = {"duration": 0.3, "damping": 1e-6, **scenario.stack, "mode": mode}
        self.stack = _core.Stack(dyn.nx, **options)
        model = robot.model
        data = model.createData()
        pin.framesForwardKinematics(model, data, q0)
        self.com0 = pin.centerOfMass(model, data, q0).copy()
        self.soles = [
            data.oMf[model.getFrameId(f)].translation.copy() for f in scenario.contacts.values()
        ]
        self.tasks: dict[str, Any] = {}
        self.targets: dict[str, Any] = {}
        for spec in scenario.tasks.values():
            if spec.type == "com":
                task = _core.ComAccelerationTask(
                    spec.name, dyn, self.com0 + np.asarray(spec.offset), spec.kp, spec.kd
                )
                self.targets[spec.name] = self.com0 + np.asarray(spec.offset)
            elif spec.type == "frame":
                M0 = data.oMf[model.getFrameId(spec.frame)]
                T = pin.SE3(
                    M0.rotation @ _rpy(spec.rotation), M0.translation + np.asarray(spec.offset)
                )
                target = _core.FrameAccelerationTarget(T.homogeneous, kp=spec.kp, kd=spec.kd)
                task = _core.FrameAccelerationTask(
                    spec.name, dyn, spec.frame, target, list(spec.mask)
                )
                self.targets[spec.name] = T
            elif spec.type == "relative_frame":
                # The pose of A in B at q0, offset in B's axes.
                A = data.oMf[model.getFrameId(spec.frame)]
                B = data.oMf[model.getFrameId(spec.reference_frame)]
                rel = B.actInv(A)
                T = pin.SE3(
                    rel.rotation @ _rpy(spec.rotation), rel.translation + np.asarray(spec.offset)
                )
                target = _core.FrameAccelerationTarget(T.homogeneous, kp=spec.kp, kd=spec.kd)
                task = _core.RelativeFrameAccelerationTask(
                    spec.name, dyn, spec.frame, spec.reference_frame, target, list(spec.mask)
                )
                self.targets[spec.name] = T
            else:
                task = _core.PostureAccelerationTask(spec.name, dyn, q0, spec.kp, spec.kd)
            if spec.damping is not None:
                task.damping = spec.damping
            self.tasks[spec.name] = task
        # Level 0 and the contacts are exact (damping 0 in their constructors); each contact
        # has its released twin for `release`.
        self.base = _core.FloatingBaseTask("floating_base", dyn)
        self.rigid = {c: _core.ContactTask(f"contact:{c}", dyn, c) for c in scenario.contacts}
        self.free = {c: _core.ZeroForceTask(f"released:{c}", dyn, c) for c in scenario.contacts}
        self.regularisation = _core.ForceRegularisationTask("force_regularisation", dyn)
        self.stack.push(self.base, 0.0)
        for c in scenario.contacts:
            self.stack.push(self.rigid[c], 0.0)
        self.stack.push(self.regularisation, 0.0)
        self.first_user_level = 1 + len(scenario.contacts)
        self.moves: dict[str, _MinimumJerk] = {}
        self.pending = list(scenario.timeline)

    def _user_count(self) -> int:
        return len(self.stack.order) - self.first_user_level - 1

    def apply(self, event: TorqueEvent, t: float) -> None:
        """Makes one timeline request (the stack applies it at its next step)."""
        s, d = self.stack, event.duration
        if event.op == "push":
            s.insert(self.tasks[event.task], self.first_user_level + self._user_count(), d)
        elif event.op == "insert":
            level = min(int(event.level), self._user_count())
            s.insert(self.tasks[event.task], self.first_user_level + level, d)
        elif event.op == "remove":
            s.remove(event.task, d)
        elif event.op == "swap":
            s.swap(event.task, event.other, d)
        elif event.op == "release":
            s.replace(f"contact:{event.contact}", self.free[event.contact], d)
        elif event.op == "make":
            s.replace(f"released:{event.contact}", self.rigid[event.contact], d)
        else:  # target: a minimum-jerk move of the task's target position
            spec = self.scenario.tasks[event.task]
            now = self.targets[event.task]
            start = now if spec.type == "com" else now.translation
            if event.task in self.moves:
                start = self.moves[event.task](t)[0]
            self.moves[event.task] = _MinimumJerk(
                start, start + np.asarray(event.offset), t, event.over
            )

    def force_references(self, com: np.ndarray) -> None:
        """Sets each sole's share of the weight as its force reference.

        The lever rule along the segment between two soles (the CoM target projected on it),
        as vertical forces with no moment; an even share for another number of contacts. It is
        a continuous function of the CoM target, so the references never jump; a released
        contact's does not count (its force is held at zero above the regularisation).
        """
        shares = np.full(len(self.soles), 1.0 / len(self.soles))
        if len(self.soles) == 2:
            a, b = self.soles[0][:2], self.soles[1][:2]
            s = float(np.clip(np.dot(com[:2] - b, a - b) / np.dot(a - b, a - b), 0.0, 1.0))
            shares = np.array([s, 1.0 - s])
        for name, share in zip(self.scenario.contacts, shares, strict=False):
            self.dynamics.set_force_reference(name, np.r_[0.0, 0.0, share * self.weight, 0, 0, 0])

    def references(self, t: float) -> None:
        """The tasks' targets at time t (the reference motions under way)."""
        for name, move in list(self.moves.items()):
            p, dp, ddp = move(t)
            task, spec = self.tasks[name], self.scenario.tasks[name]
            if spec.type == "com":
                task.set_target(p, dp, ddp)
                self.targets[name] = p
            else:
                R = self.targets[name].rotation
                T = pin.SE3(R, p)
                task.target = _core.FrameAccelerationTarget(
                    T.homogeneous,
                    np.r_[R.T @ dp, 0, 0, 0],
                    np.r_[R.T @ ddp, 0, 0, 0],
                    spec.kp,
                    spec.kd,
                )
                self.targets[name] = T
            if t >= move.t0 + move.T:
                del self.moves[name]
        com = next(
            (self.targets[n] for n, sp in self.scenario.tasks.items() if sp.type == "com"),
            self.com0,
        )
        self.force_references(np.asarray(com))

    def step(
        self, t: float, dt: float, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control cycle at the measured state: returns (x, tau)."""
        while self.pending and self.pending[0].t <= t + 1e-9:
            self.apply(self.pending.pop(0), t)
        self.references(t)
        self.dynamics.compute(q, v)
        x = np.asarray(self.stack.step(dt))
        return x, np.asarray(self.dynamics.torque(x))


# ---------------------------------------------------------------------- run


@dataclass
class TorqueRun:
    """What a torque run records, one row per control step."""

    mode: str
    time: np.ndarray
    tau: np.ndarray  # (n, na) [N.m]
    force: np.ndarray  # (n, nf) commanded contact forces, x's f [N, N.m]
    measured: dict[str, np.ndarray]  # contact -> (n, 6) the simulator's wrench on the sole
    com: np.ndarray  # (n, 3) [m]
    base_height: np.ndarray  # (n,) [m]
    events: list[dict[str, Any]]
    fell: bool
    fall_time: float | None
    joint_names: list[str]
    contacts: list[str]
    effort_excess: float


def run_torque(
    scenario: TorqueScenario,
    mode: str = "smooth",
    duration: float | None = None,
    rate: float | None = None,
) -> TorqueRun:
    """Runs the scenario's controller on the robot in MuJoCo, from rest on both feet.

    Args:
        scenario: A checked torque scenario.
        mode: ``"smooth"`` or ``"classic"``.
        duration: Simulated time [s] (default the scenario's).
        rate: Control rate [Hz] (default the scenario's); a whole number of physics steps.

    Returns:
        The run; it stops early if the robot falls (:data:`FALL_DROP`) or the simulation
        diverges.
    """
    from .physics import TorqueSimulation, place_on_floor
    from .robot import Robot

    robot = Robot.from_example(scenario.robot)
    q0 = place_on_floor(robot, robot.q0, feet=list(scenario.contacts.values()))
    rate = scenario.rate if rate is None else float(rate)
    duration = scenario.duration if duration is None else float(duration)
    substeps = int(round(1.0 / (rate * scenario.timestep)))
    if substeps < 1 or abs(substeps * scenario.timestep * rate - 1.0) > 1e-9:
        raise InvalidInputError(
            f"the control period 1/{rate:g} s is not a whole number of physics steps"
        )
    sim = TorqueSimulation(
        robot, q0, timestep=scenario.timestep, feet=list(scenario.contacts.values())
    )
    controller = TorqueController(scenario, robot, q0, mode)
    dyn = controller.dynamics
    n = int(round(duration * rate))
    dt = 1.0 / rate
    rec_tau = np.zeros((n, dyn.na))
    rec_f = np.zeros((n, dyn.nf))
    rec_com = np.zeros((n, 3))
    rec_h = np.zeros(n)
    frames = list(scenario.contacts.values())
    measured = {c: np.zeros((n, 6)) for c in scenario.contacts}
    z0 = float(q0[2])
    fell, fall_time, excess, k = False, None, -np.inf, 0
    for k in range(n):
        t = k * dt
        q, v = sim.state()
        x, tau = controller.step(t, dt, q, v)
        rec_tau[k], rec_f[k] = tau, x[dyn.nv :]
        rec_com[k], rec_h[k] = sim.com(), q[2]
        excess = max(excess, float(dyn.effort_excess(tau)))
        try:
            sim.step(tau, substeps)
        except NumericalError:
            fell, fall_time = True, t
            break
        wrenches = sim.foot_wrenches()
        for c, frame in zip(scenario.contacts, frames, strict=False):
            measured[c][k] = wrenches[frame]
        if q[2] < z0 - FALL_DROP:
            fell, fall_time = True, t
            break
    m = k + 1
    events = [
        {"time": e.time, "kind": str(e.kind), "task": e.task, "other": e.other}
        for e in controller.stack.events
    ]
    return TorqueRun(
        mode=mode,
        time=np.arange(m) * dt,
        tau=rec_tau[:m],
        force=rec_f[:m],
        measured={c: w[:m] for c, w in measured.items()},
        com=rec_com[:m],
        base_height=rec_h[:m],
        events=events,
        fell=fell,
        fall_time=fall_time,
        joint_names=[robot.model.names[j] for j in range(2, robot.model.njoints)],
        contacts=list(scenario.contacts),
        effort_excess=excess,
    )


# ---------------------------------------------------------------------- metrics and report


def torque_metrics(run: TorqueRun, scenario: TorqueScenario) -> dict[str, Any]:
    r"""What the report compares: the torque jumps at each operation, falls, effort.

    ``jump`` of an operation: the largest per-step change of the torques,
    :math:`\max_k \|\tau_{k+1} - \tau_k\|_\infty` [N.m], from its request to the next
    operation's (reference moves, ``target``, are not operations: they are smooth by
    themselves); ``typical_change``: the median per-step change over the run.
    """
    dtau = np.abs(np.diff(run.tau, axis=0)).max(axis=1) if len(run.tau) > 1 else np.zeros(1)
    changes = [e for e in scenario.timeline if e.op != "target"]  # reference moves are smooth
    ops = []
    for i, e in enumerate(changes):
        if e.t > run.time[-1]:
            continue
        later = [c.t for c in changes[i + 1 :] if c.t > e.t + 1e-9]
        end = later[0] if later else run.time[-1] + 1.0
        window = (run.time[1:] >= e.t - 1e-9) & (run.time[1:] < end - 1e-9)
        jump = float(dtau[window].max()) if window.any() else float("nan")
        ops.append({"t": e.t, "op": e.op, "name": e.task or e.contact, "jump": jump})
    return {
        "mode": run.mode,
        "fell": run.fell,
        "fall_time": run.fall_time,
        "largest_jump": float(dtau.max()),
        "typical_change": float(np.median(dtau)),
        "operations": ops,
        "effort_excess": run.effort_excess,
        "com_range": [float(v) for v in np.ptp(run.com, axis=0)],
    }


def write_torque_report(
    runs: Mapping[str, TorqueRun], scenario: TorqueScenario, outdir: str | Path
) -> Path:
    """Figures (torques, contact forces, CoM, per-step torque change), metrics.json, index.html."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {mode: torque_metrics(run, scenario) for mode, run in runs.items()}
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    colors = {"classic": "tab:red", "smooth": "tab:blue"}
    ops = [e for e in scenario.timeline if e.op != "target"]

    def marks(ax):
        for e in ops:
            ax.axvline(e.t, color="0.8", lw=0.6, zorder=0)

    first = next(iter(runs.values()))
    joints = scenario.report_joints or first.joint_names[:3]
    fig, axes = plt.subplots(
        len(joints), 1, figsize=(9, 2.2 * len(joints)), sharex=True, squeeze=False
    )
    for ax, joint in zip(axes[:, 0], joints, strict=False):
        j = first.joint_names.index(joint) if joint in first.joint_names else None
        for mode, run in runs.items():
            if j is not None:
                ax.plot(run.time, run.tau[:, j], color=colors.get(mode), lw=0.8, label=mode)
        ax.set_ylabel(f"τ {joint} [N·m]", fontsize=8)
        marks(ax)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "torques.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(
        len(first.contacts), 1, figsize=(9, 2.6 * len(first.contacts)), sharex=True, squeeze=False
    )
    for i, (ax, contact) in enumerate(zip(axes[:, 0], first.contacts, strict=False)):
        for mode, run in runs.items():
            ax.plot(
                run.time,
                run.force[:, 6 * i + 2],
                color=colors.get(mode),
                lw=0.9,
                label=f"{mode}: commanded",
            )
            ax.plot(
                run.time,
                run.measured[contact][:, 2],
                color=colors.get(mode),
                lw=0.6,
                ls=":",
                label=f"{mode}: simulator",
            )
        ax.set_ylabel(f"f_z {contact} [N]", fontsize=8)
        marks(ax)
    axes[0, 0].legend(fontsize=7, ncol=2)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "forces.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    for a, ax in enumerate(axes):
        for mode, run in runs.items():
            ax.plot(run.time, run.com[:, a], color=colors.get(mode), lw=0.9, label=mode)
        ax.set_ylabel(f"CoM {'xyz'[a]} [m]", fontsize=8)
        marks(ax)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "com.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 3))
    for mode, run in runs.items():
        if len(run.tau) > 1:
            ax.semilogy(
                run.time[1:],
                np.abs(np.diff(run.tau, axis=0)).max(axis=1) + 1e-12,
                color=colors.get(mode),
                lw=0.6,
                label=mode,
            )
    ax.set_ylabel("max |Δτ| per step [N·m]", fontsize=8)
    ax.set_xlabel("t [s]")
    marks(ax)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "jumps.png", dpi=110)
    plt.close(fig)

    rows = []
    for mode, m in metrics.items():
        fell = f"fell at {m['fall_time']:.2f} s" if m["fell"] else "stands"
        rows.append(
            f"<tr><td>{mode}</td><td>{fell}</td><td>{m['largest_jump']:.3g}</td><td>{m['typical_change']:.3g}</td><td>{m['effort_excess']:.3g}</td></tr>"
        )
    op_rows = []
    for i, op in enumerate(next(iter(metrics.values()))["operations"]):
        cells = "".join(
            f"<td>{metrics[mode]['operations'][i]['jump']:.3g}</td>"
            if i < len(metrics[mode]["operations"])
            else "<td>-</td>"
            for mode in metrics
        )
        op_rows.append(f"<tr><td>{op['t']:.2f}</td><td>{op['op']} {op['name']}</td>{cells}</tr>")
    heads = "".join(f"<th>{mode} jump [N·m]</th>" for mode in metrics)
    intro = (
        f"Torque-level stack on the robot simulated in MuJoCo, {scenario.rate:g} Hz control. "
        "Classic applies every operation at once; smooth blends the laws (eq. 18/19), and "
        "releases or makes a contact through a blend of the stacks with the rigid contact and "
        "with its force zero."
    )
    head = (
        "<tr><th>mode</th><th>outcome</th><th>largest per-step |Δτ|∞ [N·m]</th>"
        "<th>median per-step |Δτ|∞</th><th>effort excess [N·m]</th></tr>"
    )
    images = "".join(
        f"<h2>{title}</h2><img src='{name}'>"
        for title, name in (
            ("Torques", "torques.png"),
            ("Contact forces", "forces.png"),
            ("Centre of mass", "com.png"),
            ("Per-step torque change", "jumps.png"),
        )
    )
    html = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{scenario.title}</title>"
        f"</head><body><h1>{scenario.title}</h1><p>{intro}</p>"
        f"<table border='1' cellpadding='3'>{head}{''.join(rows)}</table>"
        "<h2>Per operation: the largest per-step |Δτ|∞, from its request to the next one's</h2>"
        f"<table border='1' cellpadding='3'><tr><th>t [s]</th><th>operation</th>{heads}</tr>"
        f"{''.join(op_rows)}</table>{images}</body></html>"
    )
    (out / "index.html").write_text(html)
    return out / "index.html"
