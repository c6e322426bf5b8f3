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
from dataclasses import dataclass, field, fields
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from . import _core
from .exceptions import InvalidInputError, NumericalError, UnknownNameError
from .robot import close_matches_message
from .scenario.problems import Checker, FieldPath, describe
from .scenario.reading import read_yaml
from .scenario.schema import check_stack, length_keys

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
#: A run counts as a fall when the base drops this much below its initial height [m].
FALL_DROP = 0.15
# The keys of each section (the top's required ones first).
_TOP_KEYS = tuple(
    "robot contacts tasks timeline formulation title description initial rate duration "
    "simulator stack report".split()
)
_STACK_KEYS = ("duration", "profile", "damping", "strategy", "skip_compatible", "mode")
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


_EVENT_KEYS = tuple(f.name for f in fields(TorqueEvent))  # the keys of a timeline entry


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
    #: ``robot.armature``: a number, one per actuated joint, or None (the robot's own).
    armature: float | tuple[float, ...] | None = None


def _substeps(rate: float, timestep: float) -> int | None:
    """Physics steps per control period [1/rate s], or None if it is not a whole number."""
    n = int(round(1.0 / (rate * timestep))) if rate * timestep > 0 else 0  # also NaN
    return n if n >= 1 and abs(n * timestep * rate - 1.0) <= 1e-9 else None


def load_torque_scenario(path: str | Path) -> TorqueScenario:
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
    stack = section("stack", "the stack settings", _STACK_KEYS)
    stack = check_stack(ck, {k: v for k, v in stack.items() if k in _STACK_KEYS}, ("stack",))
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
    timeline: list[TorqueEvent] = []
    for i, entry in enumerate(events):
        event = _check_event(ck, ("timeline", i), entry, names("tasks"), names("contacts"))
        if event is None:
            continue
        if timeline and event.t < timeline[-1].t:
            ck.add(("timeline", i, "t"), "times must not decrease")
        timeline.append(event)
    report = section("report", "the report settings", ("joints",))
    joints = report.get("joints", [])
    if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints):
        ck.add(("report", "joints"), f"expected a list of joint names, got {describe(joints)}")
    ck.raise_problems()
    return TorqueScenario(
        file=str(path),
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
    from .tasks.base import parse_mask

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
    kind = ck.string(spec.get("type"), path + ("type",), _TASK_TYPES)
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
) -> TorqueEvent | None:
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
    if not ok or any(v is None for v in got.values()):
        return None
    if "offset" in got:
        got["offset"] = tuple(map(float, got["offset"]))
    return TorqueEvent(op=op, **got)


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
        fid = model.getFrameId
        pin.framesForwardKinematics(model, data, q0)
        self.com0 = pin.centerOfMass(model, data, q0).copy()
        self.soles = [data.oMf[fid(f)].translation.copy() for f in scenario.contacts.values()]
        self.tasks: dict[str, Any] = {}
        self.targets: dict[str, Any] = {}
        for spec in scenario.tasks.values():
            if spec.type == "com":
                com = self.targets[spec.name] = self.com0 + np.asarray(spec.offset)
                task = _core.ComAccelerationTask(spec.name, dyn, com, spec.kp, spec.kd)
            elif spec.type in ("frame", "relative_frame"):
                M0, frames = data.oMf[fid(spec.frame)], [spec.frame]
                kind = _core.FrameAccelerationTask
                if spec.type == "relative_frame":  # the pose of A in B at q0, offset in B's axes
                    M0 = data.oMf[fid(spec.reference_frame)].actInv(M0)
                    frames.append(spec.reference_frame)
                    kind = _core.RelativeFrameAccelerationTask
                T = pin.SE3(
                    M0.rotation @ _rpy(spec.rotation), M0.translation + np.asarray(spec.offset)
                )
                target = _core.FrameAccelerationTarget(T.homogeneous, kp=spec.kp, kd=spec.kd)
                task = kind(spec.name, dyn, *frames, target, list(spec.mask))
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
        for task in (self.base, *self.rigid.values(), self.regularisation):
            self.stack.push(task, 0.0)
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
            name, now = event.task, self.targets[event.task]
            start = now if self.scenario.tasks[name].type == "com" else now.translation
            if name in self.moves:  # from where the move under way is
                start = self.moves[name](t)[0]
            self.moves[name] = _MinimumJerk(start, start + np.asarray(event.offset), t, event.over)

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
                T = self.targets[name] = pin.SE3(R, p)
                v, a = np.r_[R.T @ dp, 0, 0, 0], np.r_[R.T @ ddp, 0, 0, 0]  # in the target's axes
                task.target = _core.FrameAccelerationTarget(T.homogeneous, v, a, spec.kp, spec.kd)
            if t >= move.t0 + move.T:
                del self.moves[name]
        coms = [self.targets[n] for n, sp in self.scenario.tasks.items() if sp.type == "com"]
        self.force_references(np.asarray(coms[0] if coms else self.com0))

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


def _initial_configuration(robot: Any, name: str) -> np.ndarray:
    """The configuration ``initial.configuration`` names: the robot's q0 for its default."""
    if name == "half_sitting":  # the robot's reference configuration (q0 of example-robot-data)
        return robot.q0
    if name not in robot.configurations:
        message = close_matches_message("configuration", name, robot.configurations)
        raise UnknownNameError(f"initial.configuration: {message}")
    return np.asarray(robot.configurations[name])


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

    Raises:
        InvalidInputError: A rate whose period is not a whole number of physics steps (or not
            finite and > 0), or a duration under one control step; before anything is built.
        UnknownNameError: An ``initial.configuration`` the robot does not have, or a joint of
            ``report.joints`` it does not have; before anything runs.
        InvalidInputError: A ``robot.armature`` list whose length is not the robot's number of
            actuated joints; before anything runs.
    """
    from .physics import TorqueSimulation, place_on_floor
    from .robot import Robot

    rate = scenario.rate if rate is None else float(rate)
    duration = scenario.duration if duration is None else float(duration)
    substeps = _substeps(rate, scenario.timestep)
    if substeps is None:
        raise InvalidInputError(
            f"the control period 1/{rate:g} s is not a whole number of physics steps"
        )
    if not (math.isfinite(duration) and duration * rate >= 0.5):
        raise InvalidInputError(f"expected at least one control step, got {duration:g} s")
    robot = Robot.from_example(scenario.robot, armature=scenario.armature)
    feet = list(scenario.contacts.values())
    for joint in scenario.report_joints:  # the report's joints, before anything runs
        robot.joint_id(joint)
    q0 = place_on_floor(robot, _initial_configuration(robot, scenario.configuration), feet=feet)
    sim = TorqueSimulation(robot, q0, timestep=scenario.timestep, feet=feet)
    controller = TorqueController(scenario, robot, q0, mode)
    dyn = controller.dynamics
    n = int(round(duration * rate))
    dt = 1.0 / rate
    rec_tau = np.zeros((n, dyn.na))
    rec_f = np.zeros((n, dyn.nf))
    rec_com = np.zeros((n, 3))
    rec_h = np.zeros(n)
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
        for c, frame in scenario.contacts.items():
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
        joint_names=list(robot.model.names)[2:],
        contacts=list(scenario.contacts),
        effort_excess=excess,
    )


# ---------------------------------------------------------------------- metrics and report


def _step_changes(run: TorqueRun) -> np.ndarray:
    r"""The per-step torque change :math:`\|\tau_{k+1} - \tau_k\|_\infty` [N.m], (n - 1,)."""
    return np.abs(np.diff(run.tau, axis=0)).max(axis=1)


def torque_metrics(run: TorqueRun, scenario: TorqueScenario) -> dict[str, Any]:
    r"""What the report compares: the torque jumps at each operation, falls, effort.

    ``jump`` of an operation: the largest per-step change of the torques,
    :math:`\max_k \|\tau_{k+1} - \tau_k\|_\infty` [N.m], from its request to the next
    operation's (reference moves, ``target``, are not operations: they are smooth by
    themselves); ``typical_change``: the median per-step change over the run.
    """
    dtau = _step_changes(run) if len(run.tau) > 1 else np.zeros(1)
    changes = [e for e in scenario.timeline if e.op != "target"]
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
    from .report.figures import _save, plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {mode: torque_metrics(run, scenario) for mode, run in runs.items()}
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    colors = {"classic": "tab:red", "smooth": "tab:blue"}
    ops = [e for e in scenario.timeline if e.op != "target"]

    images = []

    def figure(ylabels: list[str], height: float) -> tuple[Any, Any]:
        n = len(ylabels)
        fig, axes = plt.subplots(n, 1, figsize=(9, height * n), sharex=True, squeeze=False)
        for ax, ylabel in zip(axes[:, 0], ylabels, strict=True):
            ax.set_ylabel(ylabel, fontsize=8)
        return fig, axes[:, 0]

    def finish(fig: Any, axes: Any, name: str, title: str, **legend: Any) -> None:
        for ax in axes:
            for e in ops:
                ax.axvline(e.t, color="0.8", lw=0.6, zorder=0)
        axes[0].legend(**legend)
        axes[-1].set_xlabel("t [s]")
        fig.tight_layout()
        _save(fig, out / name)
        images.append(f"<h2>{title}</h2><img src='{name}'>")

    first = next(iter(runs.values()))
    joints = scenario.report_joints or first.joint_names[:3]
    fig, axes = figure([f"τ {joint} [N·m]" for joint in joints], 2.2)
    for ax, joint in zip(axes, joints, strict=True):
        for mode, run in runs.items():
            if joint in first.joint_names:
                tau = run.tau[:, first.joint_names.index(joint)]
                ax.plot(run.time, tau, color=colors.get(mode), lw=0.8, label=mode)
    finish(fig, axes, "torques.png", "Torques", fontsize=8)

    fig, axes = figure([f"f_z {contact} [N]" for contact in first.contacts], 2.6)
    for i, (ax, contact) in enumerate(zip(axes, first.contacts, strict=True)):
        for mode, run in runs.items():
            c = colors.get(mode)
            ax.plot(run.time, run.force[:, 6 * i + 2], color=c, lw=0.9, label=f"{mode}: commanded")
            measured = run.measured[contact][:, 2]
            ax.plot(run.time, measured, color=c, lw=0.6, ls=":", label=f"{mode}: simulator")
    finish(fig, axes, "forces.png", "Contact forces", fontsize=7, ncol=2)

    fig, axes = figure([f"CoM {axis} [m]" for axis in "xyz"], 2.0)
    for a, ax in enumerate(axes):
        for mode, run in runs.items():
            ax.plot(run.time, run.com[:, a], color=colors.get(mode), lw=0.9, label=mode)
    finish(fig, axes, "com.png", "Centre of mass", fontsize=8)

    fig, axes = figure(["max |Δτ| per step [N·m]"], 3.0)
    for mode, run in runs.items():
        if len(run.tau) > 1:
            dtau = _step_changes(run) + 1e-12
            axes[0].semilogy(run.time[1:], dtau, color=colors.get(mode), lw=0.6, label=mode)
    finish(fig, axes, "jumps.png", "Per-step torque change", fontsize=8)

    def row(cells: Any, tag: str = "td") -> str:
        return "<tr>" + "".join(f"<{tag}>{cell}</{tag}>" for cell in cells) + "</tr>"

    head = ["mode", "outcome", "largest per-step |Δτ|∞ [N·m]", "median per-step |Δτ|∞"]
    rows = [row([*head, "effort excess [N·m]"], "th")]
    for mode, m in metrics.items():
        fell = f"fell at {m['fall_time']:.2f} s" if m["fell"] else "stands"
        numbers = (m["largest_jump"], m["typical_change"], m["effort_excess"])
        rows.append(row([mode, fell, *(f"{x:.3g}" for x in numbers)]))
    op_rows = [row(["t [s]", "operation", *(f"{mode} jump [N·m]" for mode in metrics)], "th")]
    for i, op in enumerate(next(iter(metrics.values()))["operations"]):
        own = [m["operations"][i : i + 1] for m in metrics.values()]  # [] if that run ended first
        cells = [f"{o[0]['jump']:.3g}" if o else "-" for o in own]
        op_rows.append(row([f"{op['t']:.2f}", f"{op['op']} {op['name']}", *cells]))
    intro = (
        f"Torque-level stack on the robot simulated in MuJoCo, {scenario.rate:g} Hz control. "
        "Classic applies every operation at once; smooth blends the laws (eq. 18/19), and "
        "releases or makes a contact through a blend of the stacks with the rigid contact and "
        "with its force zero."
    )
    html = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{scenario.title}</title>"
        f"</head><body><h1>{scenario.title}</h1><p>{intro}</p>"
        f"<table border='1' cellpadding='3'>{''.join(rows)}</table>"
        "<h2>Per operation: the largest per-step |Δτ|∞, from its request to the next one's</h2>"
        f"<table border='1' cellpadding='3'>{''.join(op_rows)}</table>"
        f"{''.join(images)}</body></html>"
    )
    (out / "index.html").write_text(html)
    return out / "index.html"
