"""The schema of a scenario file: its sections, keys, types and units, checked field by field.

Each ``check_*`` function reads one section of the plain data (from
:func:`~smoothstack.scenario.reading.read_yaml`), records every problem in a
:class:`~smoothstack.scenario.problems.Checker` and returns what it could read: specs of
the tasks, the timeline entries, the stack settings. Nothing here needs the robot; names
of frames and joints are checked when the tasks are built
(:mod:`smoothstack.scenario.building`), the timeline's operations by a dry run of the stack
(:mod:`smoothstack.scenario.validation`).
"""

from __future__ import annotations

import enum
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from ..exceptions import InvalidInputError
from ..extras import require
from ..runner import _TIME_TOLERANCE, OPERATION_FIELDS, Operation
from ..stack import DEFAULTS, OPERATIONS
from .problems import Checker, FieldPath, Key, Problem, describe, scenario_error, suggest

TASK_TYPES = (
    "frame",
    "relative_frame",
    "posture",
    "joint",
    "com",
    "linear",
    "frame_bound",
    "com_polygon",
    "collision",
)
#: Obstacle shapes of ``obstacles:`` and the keys each needs (besides its placement).
OBSTACLE_SHAPES = {
    "sphere": ("radius",),
    "box": ("size",),
    "capsule": ("radius", "length"),
    "cylinder": ("radius", "length"),
    "halfspace": ("normal", "offset"),
}
_UNITS = ("rad", "deg")
_DAMPING_UNIT = "units of J², e.g. m²"

#: Fields of the C++ ``StackOptions`` that are not settings of a file (the event log's bound
#: is the runner's business).
_NOT_SETTINGS = ("max_events",)


def _plain(value: Any) -> Any:
    return value.value if isinstance(value, enum.Enum) else value


#: Settings of the ``stack:`` section and their defaults: every field of the C++
#: ``StackOptions`` (read through the binding, :data:`smoothstack.stack.DEFAULTS`) but
#: ``max_events``, as plain data; a new field of the options is a new setting.
STACK_DEFAULTS: dict[str, Any] = {
    name: _plain(getattr(DEFAULTS, name))
    for name, attr in vars(_core.StackOptions).items()
    if isinstance(attr, property) and name not in _NOT_SETTINGS
}
#: Old names of settings, still read (with a warning): old name -> name.
RENAMED_SETTINGS = {"transition": "duration"}
# How the numeric settings are named in messages: (what, unit, strictly positive). A
# setting missing here is "a number >= 0"; the C++ options check the value again.
_SETTING_NUMBERS = {
    "duration": ("a duration", "s", False),
    "damping": ("a damping", _DAMPING_UNIT, False),
    "compatibility_tolerance": ("a tolerance", "rad/s or m/s", False),
    "rank_threshold": ("a number", "", True),
    "limit_margin": ("a margin", "rad or m", False),
    "limit_gain": ("a gain in (0, 1]", "", True),
    "limit_acceleration": ("an acceleration", "rad/s² or m/s²", True),
}
#: The ``limits:`` section: key -> the stack setting it gives (``lower``/``upper`` are
#: bounds on q̇ of a robot-free scenario, given to :meth:`smoothstack.Stack.set_bounds`).
LIMIT_KEYS = {
    "enabled": "joint_limits",
    "margin": "limit_margin",
    "gain": "limit_gain",
    "acceleration": "limit_acceleration",
}
_ROTATION_KEYS = ("rpy_deg", "rpy_rad", "quaternion", "matrix")
_CONFIG = "a reference configuration name"
_FRAMES = ("world", "local")

# ---------------------------------------------------------------------- specs


@dataclass(frozen=True)
class TaskSpec:
    """A checked task of the ``tasks:`` section (parameters in SI units, angles in rad)."""

    name: str
    type: str
    params: dict[str, Any]
    line: int | None


@dataclass(frozen=True)
class ObstacleSpec:
    """A checked obstacle of the ``obstacles:`` section (m; the placement in the world)."""

    name: str
    shape: str
    params: dict[str, Any]  # radius, size, length, normal, offset: those of its shape
    position: np.ndarray
    rotation: np.ndarray | None
    links: tuple[str, ...]
    line: int | None


@dataclass(frozen=True)
class TimelineEntry:
    """A checked operation of the ``timeline:`` section."""

    index: int
    t: float
    op: str
    task: str | None = None
    other: str | None = None
    level: int | None = None
    duration: float | None = None
    line: int | None = None

    def operation(self, task: Any = None) -> Operation:
        """The runner's :class:`~smoothstack.runner.Operation` (``task``: instead of the name)."""
        return Operation(
            self.t,
            self.op,
            task=self.task if task is None else task,
            other=self.other,
            level=self.level,
            duration=self.duration,
        )


@dataclass(frozen=True)
class RobotSpec:
    """Where the robot comes from: an example-robot-data name or a URDF file."""

    example: str | None = None
    urdf: str | None = None
    package_dirs: tuple[str, ...] = ()
    free_flyer: bool = False
    srdf: str | None = None
    reference: str = "half_sitting"

    def describe(self) -> str:
        """A short name for summaries."""
        return self.example if self.example else os.path.basename(str(self.urdf))


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.array(pin.rpy.rpyToMatrix(*[float(a) for a in rpy]))


def _rotation(ck: Checker, spec: Mapping[str, Any], path: FieldPath) -> np.ndarray | None:
    """The rotation of a target mapping (one of rpy_deg, rpy_rad, quaternion, matrix)."""
    given = [k for k in _ROTATION_KEYS if k in spec]
    if not given:
        return None
    if len(given) > 1:
        ck.add(path + (given[1],), f"give one rotation only, got {', '.join(given)}")
        return None
    key = given[0]
    value, kpath = spec[key], path + (key,)
    if key in ("rpy_deg", "rpy_rad"):
        unit = "deg" if key == "rpy_deg" else "rad"
        rpy = ck.vector(value, kpath, 3, unit, what="angles roll, pitch, yaw")
        if rpy is None:
            return None
        return _rpy_matrix(np.deg2rad(rpy) if key == "rpy_deg" else rpy)
    if key == "quaternion":
        quat = ck.vector(value, kpath, 4, what="numbers [x, y, z, w]")
        if quat is None:
            return None
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > 1e-3:
            ck.add(kpath, f"expected a unit quaternion [x, y, z, w], got norm {norm:.6g}")
            return None
        x, y, z, w = quat / norm
        import pinocchio as pin

        return np.array(pin.Quaternion(w, x, y, z).toRotationMatrix())
    mat = ck.matrix(value, kpath, 3, "a 3x3 rotation matrix")
    if mat is None:
        return None
    if mat.shape != (3, 3):
        ck.add(kpath, f"expected a 3x3 rotation matrix, got {mat.shape[0]} rows")
        return None
    if np.abs(mat.T @ mat - np.eye(3)).max() > 1e-6 or np.linalg.det(mat) < 0.0:
        ck.add(kpath, "expected a rotation matrix (orthonormal, determinant 1, within 1e-6)")
        return None
    return mat


_POSE_FORMS = (
    "a target is either {relative: {translation, rpy_deg, frame}} alone, or "
    "{position, rpy_deg} (or rpy_rad, quaternion, matrix) in the world frame"
)
_COM_FORMS = (
    "a CoM target is either {relative: {translation}} alone, or {position} in the world frame"
)


def _alone(
    ck: Checker, value: Mapping[str, Any], path: FieldPath, absolute: Any, forms: str
) -> None:
    """Refuse keys beside ``relative`` (a target is relative or absolute, not both)."""
    for key in value:
        if key == "relative":
            continue
        if key in absolute:
            ck.add(path + (key,), f"'{key}' cannot be combined with 'relative': {forms}")
        else:
            ck.add(
                path + (key,),
                f"unknown key next to 'relative'{suggest(key, ('relative', *absolute))}; " + forms,
            )


def _pose_target(ck: Checker, value: Any, path: FieldPath) -> tuple | None:
    """A frame target: ('absolute', position, rotation) or ('relative', t, R, frame)."""
    if not ck.mapping(value, path, "a target"):
        return None
    position = Key(partial(ck.vector, size=3, unit="m"))
    rotations = dict.fromkeys(_ROTATION_KEYS, Key())  # read by _rotation
    if "relative" in value:
        _alone(ck, value, path, ("position", *_ROTATION_KEYS), _POSE_FORMS)
        rel, rpath = value["relative"], path + ("relative",)
        if not ck.mapping(rel, rpath, "a relative target {translation, rpy_deg, frame}"):
            return None
        frame = Key(partial(ck.string, choices=_FRAMES), default="world")
        keys = {"translation": replace(position, default=np.zeros(3)), **rotations, "frame": frame}
        got = ck.section(rel, rpath, keys, "in a relative target")
        rot = _rotation(ck, rel, rpath)
        if got["translation"] is None or got["frame"] is None:
            return None
        return ("relative", got["translation"], rot, got["frame"])
    keys = {"position": position, **rotations, "relative": Key()}
    pos = ck.section(value, path, keys, "in a target").get("position")
    return ("absolute", pos, _rotation(ck, value, path))


def _com_target(ck: Checker, value: Any, path: FieldPath) -> tuple | None:
    """A CoM target: ('absolute', position) or ('relative', translation)."""
    if not ck.mapping(value, path, "a target"):
        return None
    if "relative" in value:
        _alone(ck, value, path, ("position",), _COM_FORMS)
        key, value, path = "translation", value["relative"], path + ("relative",)
        if not ck.mapping(value, path, "a relative target {translation}"):
            return None
        ck.keys(value, path, (key,), (), "in a CoM relative target")
    else:
        key = "position"
        ck.keys(value, path, (key,), ("relative",), "in a CoM target")
    if key not in value:
        return None
    vec = ck.vector(value[key], path + (key,), 3, "m")
    return None if vec is None else ("relative" if key == "translation" else "absolute", vec)


def _joint_values(ck: Checker, value: Any, path: FieldPath, allow_list: bool) -> Any:
    """``{name: value}`` (numbers) or, if ``allow_list``, a list of joint names."""
    if allow_list and isinstance(value, list):
        names = []
        for i, v in enumerate(value):
            n = ck.string(v, path + (i,), what="a joint name")
            if n is not None:
                names.append(n)
        if not value:
            ck.add(path, "expected at least one joint")
        return names
    what = "joints {name: value}" + (" or a list of joint names" if allow_list else "")
    if not ck.mapping(value, path, what):
        return None
    if not value:
        ck.add(path, "expected at least one joint")
    out = {}
    for name, v in value.items():
        num = ck.number(v, path + (name,), what="a joint value", unit="rad/deg per 'unit', or m")
        if num is not None:
            out[name] = num
    return out


def _mask(ck: Checker, axes: str, mask: Any, path: FieldPath) -> Any:
    """A mask as the file gives it (axis letters, axis names or booleans).

    The task checks it (:func:`smoothstack.tasks.parse_mask`).
    """
    if not (
        isinstance(mask, str)
        or isinstance(mask, list)
        and (all(isinstance(m, bool) for m in mask) or all(isinstance(m, str) for m in mask))
    ):
        names = ", axis names (x y z rx ry rz)" if axes == "xyzrpy" else ""
        ck.add(
            path,
            f"expected a string of axes in the order {axes!r} "
            f"(e.g. 'xyz'){names} or a list of {len(axes)} true/false, got {describe(mask)}",
        )
    return mask


def _kind(ck: Checker, value: Mapping[str, Any], path: FieldPath, key: str, kinds: Any) -> Any:
    """The key that says which other keys a mapping has (a task's type, an entry's op)."""
    if key not in value:
        ck.add(path + (key,), f"missing field: '{key}' is required (one of {', '.join(kinds)})")
        return None
    return ck.string(value[key], path + (key,), kinds)


def _task_keys(ck: Checker, kind: str) -> dict[str, Key]:
    """The keys of a task of type ``kind``: each key once, with the types that have it."""
    frames, targets = ("frame", "relative_frame"), ("frame", "relative_frame", "com")
    robot = tuple(t for t in TASK_TYPES if t != "linear")
    frame = Key(partial(ck.string, what="a frame name"), required=True)
    joints = partial(_joint_values, ck, allow_list=kind == "joint")
    meters = partial(ck.number, minimum=0.0, unit="m", what="a distance")
    bound = partial(ck.vector, size=3, unit="m", what="numbers x, y, z (.inf: none)", infinite=True)
    gain_unit = "m/s" if kind == "collision" else "1/s"
    table = {
        "type": (Key(required=True), TASK_TYPES),
        "frame": (frame, (*frames, "frame_bound")),
        "region": (Key(partial(_pose_target, ck)), ("frame_bound",)),
        "lower": (Key(bound), ("frame_bound",)),
        "upper": (Key(bound), ("frame_bound",)),
        "vertices": (
            Key(
                partial(ck.matrix, cols=2, what="the polygon's vertices [x, y] (m)"), required=True
            ),
            ("com_polygon",),
        ),
        "margin": (Key(meters), ("com_polygon",)),
        "pairs": (Key(partial(ck.string, choices=("all", "self", "obstacles"))), ("collision",)),
        "capacity": (Key(partial(ck.integer, minimum=1, what="a number of rows")), ("collision",)),
        "safety": (Key(meters), ("collision",)),
        "influence": (Key(meters), ("collision",)),
        "reference_frame": (frame, ("relative_frame",)),
        "J": (Key(required=True), ("linear",)),  # read with ref (one per row) in check_task
        "ref": (Key(required=True), ("linear",)),
        "configuration": (Key(partial(ck.string, what=_CONFIG)), ("posture",)),
        "joints": (Key(joints, required=kind == "joint"), ("posture", "joint")),
        "target": (Key(partial(_com_target if kind == "com" else _pose_target, ck)), targets),
        "mask": (Key(partial(_mask, ck, "xyz" if kind == "com" else "xyzrpy")), targets),
        "unit": (Key(partial(ck.string, choices=_UNITS)), ("posture", "joint")),
        "gain": (Key(partial(ck.number, minimum=0.0, unit=gain_unit, what="a gain")), robot),
        "error": (Key(partial(ck.string, choices=("log6", "decoupled"))), ("frame",)),
        "damping": (Key(partial(ck.number, minimum=0.0, unit=_DAMPING_UNIT, what="a damping")),),
        "description": (Key(),),  # free text
    }
    return {k: key for k, (key, *kinds) in table.items() if not kinds or kind in kinds[0]}


def check_task(ck: Checker, name: str, value: Any, robot_free: bool) -> TaskSpec | None:
    """Check the parameters of task ``name``: its spec, or ``None``."""
    path: FieldPath = ("tasks", name)
    if not ck.mapping(value, path, f"the parameters of task {name!r}"):
        return None
    kind = _kind(ck, value, path, "type", TASK_TYPES)
    if kind is None:
        return None
    keys = _task_keys(ck, kind)
    needs_robot = robot_free and kind != "linear"
    if needs_robot:  # its keys are checked, not read
        keys = {k: replace(key, read=None) for k, key in keys.items()}
    p = ck.section(value, path, keys, f"for a task of type '{kind}'")
    if needs_robot:
        ck.add(
            path + ("type",),
            f"a '{kind}' task needs a robot: add 'robot:' at the top of "
            "the file, or use type 'linear' (constant J and ref)",
        )
        return None
    for key in ("type", "description"):
        p.pop(key, None)
    if kind == "linear":  # ref has one number per row of J: both are read here
        both = "J" in value and "ref" in value
        p["J"] = (
            ck.matrix(p["J"], path + ("J",), None, "a Jacobian J (m rows of nv)") if both else None
        )
        if p["J"] is not None:
            rows = p["J"].shape[0]
            p["ref"] = ck.vector(p["ref"], path + ("ref",), rows, what="numbers (one per row of J)")
    return TaskSpec(name, kind, p, ck.line(path))


def check_stack(
    ck: Checker, value: Any, path: FieldPath, command_line: bool = False
) -> dict[str, Any]:
    """Check stack settings: the ``stack:`` section, or the command line's overrides.

    Returns:
        The settings given (name -> plain value), those with a problem left out.
    """
    out: dict[str, Any] = {}
    if not ck.mapping(value, path, "the stack settings"):
        return out
    if not command_line:
        current = {k: v for k, v in value.items() if k not in RENAMED_SETTINGS}
        ck.keys(current, path, (), tuple(STACK_DEFAULTS), "in 'stack'")
    for key, v in value.items():
        name = RENAMED_SETTINGS.get(key, key)
        if name != key:
            if name in value:
                ck.add(path + (key,), f"'{key}' is the old name of '{name}': give '{name}' only")
                continue
            ck.warn(
                path + (key,), f"'{key}' is the old name of '{name}' (still read): write '{name}'"
            )
        if name not in STACK_DEFAULTS:
            if command_line:
                ck.add(
                    path + (key,),
                    f"unknown setting{suggest(key, STACK_DEFAULTS)}; "
                    "expected one of: " + ", ".join(STACK_DEFAULTS),
                )
            continue
        parsed = _setting(ck, name, v, path + (key,))
        if parsed is not None:
            out[name] = parsed
    return out


def check_limits(
    ck: Checker, value: Any, robot_free: bool, nv: int | None, stack: Any = None
) -> tuple[dict[str, Any], tuple[np.ndarray, np.ndarray] | None]:
    """Check the ``limits:`` section.

    With a robot: ``enabled`` (its joint limits, default true), ``margin`` [rad or m],
    ``gain`` in (0, 1] and ``acceleration`` [rad/s²] of the bounds made from them. Without:
    ``lower`` and ``upper``, nv numbers each (``.inf`` for none), bounds on q̇. A setting
    may not be in ``stack`` (the file's ``stack:`` section) too.

    Returns:
        The stack settings it gives, and the bounds ``(lower, upper)`` or None.
    """
    path: FieldPath = ("limits",)
    if not ck.mapping(value, path, "the limits {enabled, margin, gain, acceleration}"):
        return {}, None
    if not robot_free:
        keys = {k: Key(partial(_setting, ck, name)) for k, name in LIMIT_KEYS.items()}
        got = ck.section(value, path, keys, "in 'limits'")
        settings = {LIMIT_KEYS[k]: v for k, v in got.items() if v is not None}
        for name in settings if isinstance(stack, Mapping) else ():
            if name in stack:
                ck.add(path, f"'{name}' is given in 'stack' too: give it once")
        return settings, None
    got = ck.section(value, path, {"lower": Key(), "upper": Key()}, "in 'limits'")
    if nv is None or not got:
        return {}, None
    lower, upper = (
        np.full(nv, none)
        if got.get(key) is None
        else ck.vector(got[key], path + (key,), nv, "rad/s or m/s", infinite=True)
        for key, none in (("lower", -np.inf), ("upper", np.inf))
    )
    if lower is None or upper is None:
        return {}, None
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        ck.add(
            path, f"lower > upper at index {int(bad[0])} ({lower[bad[0]]:g} > {upper[bad[0]]:g})"
        )
        return {}, None
    return {}, (lower, upper)


def _setting(ck: Checker, name: str, value: Any, path: FieldPath) -> Any:
    """One setting, of the type of its default; then checked by the C++ options too."""
    default = getattr(DEFAULTS, name)
    if isinstance(default, enum.Enum):
        out = ck.string(value, path, tuple(m.value for m in type(default)))
    elif isinstance(default, bool):
        out = ck.boolean(value, path)
    elif isinstance(default, int):
        out = ck.integer(value, path, 0, what="an integer")
        out = None if out < 0 else out
    else:
        what, unit, positive = _SETTING_NUMBERS.get(name, ("a number", "", False))
        minimum = None if positive else 0.0
        out = ck.number(value, path, minimum=minimum, positive=positive, unit=unit, what=what)
    if out is not None:
        try:
            _core.Stack(1, **{name: out})
        except InvalidInputError as exc:
            ck.add(path, str(exc))
            return None
    return out


def check_timeline(
    ck: Checker, value: Any, duration: float | None, tasks: Sequence[str] = ()
) -> list[TimelineEntry]:
    """Check the ``timeline:`` section: its entries, in time order (bad ones left out).

    A task of ``tasks`` that no entry pushes or inserts is a warning.
    """
    path: FieldPath = ("timeline",)
    if not isinstance(value, list):
        ck.add(
            path,
            f"expected a list of operations ('- {{t: 0.0, op: push, task: NAME}}'), "
            f"got {describe(value)}",
        )
        return []
    latest = None  # the latest time so far

    def time(value: Any, tpath: FieldPath) -> float | None:
        nonlocal latest
        t = ck.number(value, tpath, minimum=0.0, unit="s", what="a time")
        if t is None:
            return None
        if latest is not None and t < latest - _TIME_TOLERANCE:
            ck.add(
                tpath,
                f"times out of order: t = {t:g} s comes after t = {latest:g} s "
                "(list the operations in time order)",
            )
        elif duration is not None and t >= duration - _TIME_TOLERANCE:
            ck.add(
                tpath,
                f"t = {t:g} s is beyond the duration ({duration:g} s): expected 0 <= t < duration",
            )
        latest = t if latest is None else max(latest, t)
        return t

    task = Key(partial(ck.string, what="a task name"))
    fields = {
        "t": Key(time),
        "op": Key(),  # read first: it says which fields the entry has
        "task": task,
        "other": task,
        "level": Key(partial(ck.integer, minimum=0, what="a level (0 = highest priority)")),
        "duration": Key(partial(ck.number, minimum=0.0, unit="s", what="a duration")),
    }
    out = []
    for i, item in enumerate(value):
        ipath = path + (i,)
        if not ck.mapping(item, ipath, "an operation {t, op, ...}"):
            continue
        item = dict(item)
        if "name" in item and "task" not in item:
            item["task"] = item.pop("name")  # 'name' is an alias of 'task'
            ck.marks = {**ck.marks, ipath + ("task",): ck.line(ipath + ("name",))}
        op = _kind(ck, item, ipath, "op", OPERATIONS)
        if op is None:
            continue
        required, optional = OPERATION_FIELDS[op]
        keys = {
            k: replace(key, required=k in ("t", "op", *required))
            for k, key in fields.items()
            if k in ("t", "op", *required, *optional)
        }
        entry = ck.section(item, ipath, keys, f"for '{op}'")
        if all(v is not None for v in entry.values()):
            out.append(TimelineEntry(i, **entry, line=ck.line(ipath)))
    if not value:
        ck.add(path, "expected at least one operation")
    used = {e.task for e in out} | {e.other for e in out}
    for name in tasks:
        if name not in used:
            ck.warn(("tasks", name), f"task {name!r} is never pushed or inserted")
    return out


def check_robot_spec(ck: Checker, value: Any, base: Path) -> RobotSpec | None:
    """Check ``robot:`` (a name or a URDF mapping; paths relative to ``base``)."""
    path: FieldPath = ("robot",)
    if isinstance(value, str):
        from example_robot_data import robots_loader

        if value not in robots_loader.ROBOTS:
            from ..robot import close_matches_message

            ck.add(
                path,
                close_matches_message("robot", value, robots_loader.ROBOTS)
                + "; expected an example-robot-data name or {urdf: PATH}",
            )
            return None
        return RobotSpec(example=value)
    if not ck.mapping(value, path, "an example-robot-data name or {urdf: PATH, ...}"):
        return None

    def file(name: Any, fpath: FieldPath) -> str | None:
        name = ck.string(name, fpath, what="a file path")
        if name is None:
            return None
        full = (base / os.path.expanduser(name)).resolve()
        if not full.is_file():
            ck.add(
                fpath, f"file not found: {str(full)!r} (paths are relative to the scenario file)"
            )
            return None
        return str(full)

    def directories(raw: Any, dpath: FieldPath) -> tuple[str, ...]:
        raw = [raw] if isinstance(raw, str) else raw
        if not isinstance(raw, list):
            ck.add(dpath, f"expected a list of directories, got {describe(raw)}")
            return ()
        names = [ck.string(d, dpath + (i,), what="a directory") for i, d in enumerate(raw)]
        return tuple(str((base / os.path.expanduser(n)).resolve()) for n in names if n is not None)

    keys = {  # absent keys take RobotSpec's defaults
        "urdf": Key(file, required=True),
        "package_dirs": Key(directories),
        "free_flyer": Key(ck.boolean),
        "srdf": Key(file),
        "reference": Key(partial(ck.string, what=_CONFIG)),
    }
    before = len(ck.problems)
    got = ck.section(value, path, keys, "in 'robot'")
    return RobotSpec(**got) if len(ck.problems) == before else None


def check_initial(ck: Checker, value: Any, robot_free: bool, nv: int | None) -> dict[str, Any]:
    """Check the ``initial:`` section (robot-free: ``q``)."""
    path: FieldPath = ("initial",)
    if not ck.mapping(value, path, "the initial state"):
        return {}
    if robot_free:
        q = partial(ck.vector, size=nv, what="numbers (one per variable)")
        keys = {"q": Key(q if nv is not None else lambda v, p: None)}
        got = ck.section(value, path, keys, "in 'initial' of a robot-free scenario")
    else:
        keys = {
            "configuration": Key(partial(ck.string, what=_CONFIG)),
            "joints": Key(partial(_joint_values, ck, allow_list=False)),
            "unit": Key(partial(ck.string, choices=_UNITS)),
        }
        got = ck.section(value, path, keys, "in 'initial'")
    return {k: v for k, v in got.items() if v is not None}


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` (the value as YAML, e.g. ``damping=1e-2``, ``mode=classic``).

    Raises:
        ScenarioError: No ``=`` or no key.
        MissingExtraError: pyyaml (the ``app`` extra) is not installed.
    """
    key, sep, raw = str(text).partition("=")
    key = key.strip()
    if not sep or not key:
        raise scenario_error(
            [Problem("command line", None, "", f"expected key=value, got {text!r}")]
        )
    yaml = require("yaml", "reading a KEY=VALUE setting")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    return key, value


def length_keys(ck: Checker) -> dict[str, Key]:
    """The keys of a run's length: ``rate`` [Hz] (default 500) and ``duration`` [s]."""
    return {
        "rate": Key(partial(ck.number, positive=True, unit="Hz", what="a rate"), default=500.0),
        "duration": Key(partial(ck.number, positive=True, unit="s", what="a duration")),
    }


def check_sections(ck: Checker, data: Any, file: Path) -> tuple[dict[str, Any], list[str]]:
    """Check every section of a file that needs no robot.

    Returns:
        The fields of a :class:`~smoothstack.scenario.loading.Scenario` that could be read
        (``title``, ``description``, ``robot_spec``, ``nv``, ``variables``, ``rate``,
        ``duration``, ``stack``, ``tasks``, ``timeline``, ``initial``, ``report``,
        ``obstacles``), and the
        task names of the file (also those whose parameters are wrong; none if ``tasks:``
        is not a mapping), against which the timeline is replayed.
    """
    if not isinstance(data, Mapping):
        ck.add(
            (),
            f"expected a mapping of sections (robot, rate, duration, stack, tasks, "
            f"timeline) at the top of the file, got {describe(data)}",
        )
        raise scenario_error(ck.problems)
    robot_free = "robot" not in data
    # The file's task names, also those whose parameters are wrong (None if the section is
    # not a mapping: then the timeline's names are unknown, not wrong).
    names = list(data["tasks"]) if isinstance(data.get("tasks"), Mapping) else None
    got: dict[str, Any] = {}  # the sections read so far, which the later ones use
    length = length_keys(ck)
    keys = {
        "title": Key(partial(ck.string, what="a title"), default=file.stem),
        "description": Key(partial(ck.string, what="text"), default=""),
        "robot": Key(lambda v, p: check_robot_spec(ck, v, file.resolve().parent), default=None),
        "nv": Key(
            partial(_nv, ck, robot_free),
            required=robot_free,
            default=None,
            missing="missing field: without 'robot', 'nv' (the number of variables) is required",
        ),
        "variables": Key(lambda v, p: _variables(ck, v, got["nv"], robot_free), default=[]),
        "initial": Key(lambda v, p: check_initial(ck, v, robot_free, got["nv"]), default={}),
        "rate": length["rate"],
        "duration": replace(length["duration"], required=True),
        "stack": Key(partial(check_stack, ck), default={}),
        "limits": Key(
            lambda v, p: check_limits(ck, v, robot_free, got["nv"], data.get("stack")),
            default=({}, None),
        ),
        "tasks": Key(lambda v, p: _tasks(ck, v, robot_free, got["nv"]), required=True, default={}),
        "timeline": Key(
            lambda v, p: check_timeline(ck, v, got["duration"], got["tasks"]),
            required=True,
            default=[],
        ),
        "report": Key(lambda v, p: _report(ck, v, got["tasks"], names is not None), default={}),
        "obstacles": Key(lambda v, p: check_obstacles(ck, v, robot_free), default={}),
    }
    ck.section(data, (), keys, "at the top level", got)
    limit_settings, got["bounds"] = got.pop("limits")
    got["stack"] = {**STACK_DEFAULTS, **got["stack"], **limit_settings}
    got["robot_spec"] = got.pop("robot")
    return got, names


def _nv(ck: Checker, robot_free: bool, raw: Any, path: FieldPath) -> int | None:
    """The ``nv:`` of a robot-free scenario (a robot has its own)."""
    if not robot_free:
        ck.add(path, "'nv' is for robot-free scenarios; with 'robot' it is the robot's (remove it)")
        return None
    nv = ck.integer(raw, path, 1, what="a number of variables")
    return None if nv < 1 else nv


def _variables(ck: Checker, raw: Any, nv: int | None, robot_free: bool) -> list[str]:
    """The ``variables:`` of a robot-free scenario: ``nv`` distinct names."""
    names = raw if isinstance(raw, list) and all(isinstance(v, str) and v for v in raw) else []
    if not robot_free:
        ck.add(("variables",), "'variables' is for robot-free scenarios (remove it)")
    elif nv and len(names) != nv:  # no nv: a problem already
        ck.add(
            ("variables",), f"expected a list of {nv} names (one per variable), got {describe(raw)}"
        )
    elif nv and len(set(names)) != nv:
        ck.add(("variables",), "expected distinct names")
    elif nv:
        return list(names)
    return []


def _tasks(ck: Checker, raw: Any, robot_free: bool, nv: int | None) -> dict[str, TaskSpec]:
    """The ``tasks:`` section: name -> spec of the tasks whose parameters could be read."""
    tasks: dict[str, TaskSpec] = {}
    if isinstance(raw, list):
        ck.add(
            ("tasks",),
            "expected a mapping of tasks by name, got a list: write "
            "'tasks:' then one 'NAME: {type: ..., ...}' per line, without '- '",
        )
    elif ck.mapping(raw, ("tasks",), "the tasks {name: {type: ..., ...}}"):
        if not raw:
            ck.add(("tasks",), "expected at least one task")
        for name, spec in raw.items():
            checked = check_task(ck, name, spec, robot_free)
            if checked is not None:
                tasks[name] = checked
    # Checked before anything of size nv is allocated: J bounds nv by the file's content.
    for spec in tasks.values() if robot_free and nv is not None else ():
        J = spec.params.get("J")
        if J is not None and J.shape[1] != nv:
            ck.add(
                ("tasks", spec.name, "J"), f"expected rows of nv = {nv} numbers, got {J.shape[1]}"
            )
    return tasks


def check_obstacles(ck: Checker, value: Any, robot_free: bool) -> dict[str, ObstacleSpec]:
    """The ``obstacles:`` section: name -> {shape, its sizes, position, rotation, links}.

    Shapes (:data:`OBSTACLE_SHAPES`): ``sphere`` (radius), ``box`` (size: full side lengths),
    ``capsule`` and ``cylinder`` (radius, length along their z axis), ``halfspace`` (the
    points x with normal . x <= offset, in the world). ``position`` [m] and a rotation
    (``rpy_deg``, ``rpy_rad``, ``quaternion`` or ``matrix``) place it; ``links`` pairs it with
    those links' geometries only (default: every robot geometry).
    """
    path: FieldPath = ("obstacles",)
    out: dict[str, ObstacleSpec] = {}
    if not ck.mapping(value, path, "the obstacles {name: {shape: ..., ...}}"):
        return out
    if robot_free:
        ck.add(path, "obstacles need a robot: add 'robot:' at the top of the file")
        return out
    positive = partial(ck.number, positive=True, unit="m", what="a size")
    for name, spec in value.items():
        opath = path + (name,)
        if not ck.mapping(spec, opath, f"the obstacle {name!r} {{shape: ..., ...}}"):
            continue
        shape = _kind(ck, spec, opath, "shape", tuple(OBSTACLE_SHAPES))
        if shape is None:
            continue
        needs = OBSTACLE_SHAPES[shape]
        sizes = {
            "radius": Key(positive),
            "length": Key(positive),
            "size": Key(partial(ck.vector, size=3, unit="m", what="side lengths x, y, z")),
            "normal": Key(partial(ck.vector, size=3, what="numbers (a direction)")),
            "offset": Key(partial(ck.number, unit="m", what="an offset")),
        }
        keys = {
            "shape": Key(),
            **{k: replace(sizes[k], required=True) for k in needs},
            "position": Key(partial(ck.vector, size=3, unit="m"), default=np.zeros(3)),
            **dict.fromkeys(_ROTATION_KEYS, Key()),  # read by _rotation
            "links": Key(partial(_names, ck, "a link name")),
            "description": Key(),
        }
        if shape == "halfspace":  # in the world: no placement
            keys = {k: v for k, v in keys.items() if k not in ("position", *_ROTATION_KEYS)}
        before = len(ck.problems)
        got = ck.section(spec, opath, keys, f"for an obstacle of shape '{shape}'")
        rotation = _rotation(ck, spec, opath) if shape != "halfspace" else None
        size = got.get("size")
        if size is not None and np.any(size <= 0.0):
            ck.add(opath + ("size",), "expected side lengths > 0 m")
        normal = got.get("normal")
        if normal is not None and not np.linalg.norm(normal) > 0.0:
            ck.add(opath + ("normal",), "expected a non-zero normal")
        if len(ck.problems) > before:
            continue
        out[name] = ObstacleSpec(
            name,
            shape,
            {k: got[k] for k in needs},
            got.get("position", np.zeros(3)),
            rotation,
            tuple(got.get("links") or ()),
            ck.line(opath),
        )
    return out


def _names(ck: Checker, what: str, value: Any, path: FieldPath) -> list[str] | None:
    """A non-empty list of names."""
    if not isinstance(value, list) or not value:
        ck.add(path, f"expected a list of names, got {describe(value)}")
        return None
    names = [ck.string(v, path + (i,), what=what) for i, v in enumerate(value)]
    return None if None in names else names


def _report(ck: Checker, value: Any, tasks: Mapping[str, TaskSpec], known: bool) -> dict[str, Any]:
    """The ``report:`` section: the ``joint`` of Figs. 7-8, the ``velocity_task`` of Figs. 3/5.

    ``known``: whether the file's task names are known (``tasks:`` is a mapping).
    """
    path: FieldPath = ("report",)
    if not ck.mapping(value, path, "the report settings"):
        return {}
    name = Key(partial(ck.string, what="a name"))
    report = ck.section(value, path, {"joint": name, "velocity_task": name}, "in 'report'")
    task = report.get("velocity_task")
    if task is not None and known and task not in tasks:
        ck.add(path + ("velocity_task",), f"unknown task {task!r}{suggest(task, tasks)}")
    return report
