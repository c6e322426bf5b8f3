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
from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .. import _core
from ..exceptions import InvalidInputError
from ..runner import _TIME_TOLERANCE, OPERATION_FIELDS, Operation
from ..stack import DEFAULTS, OPERATIONS
from .problems import Checker, Path_, Problem, describe, scenario_error, suggest

TASK_TYPES = ("frame", "relative_frame", "posture", "joint", "com", "linear")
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

_TOP_KEYS = (
    "title",
    "description",
    "robot",
    "nv",
    "variables",
    "initial",
    "rate",
    "duration",
    "stack",
    "limits",
    "tasks",
    "timeline",
    "report",
)
_ROBOT_KEYS = ("urdf", "package_dirs", "free_flyer", "srdf", "reference")
_REPORT_KEYS = ("joint", "velocity_task")
_ROTATION_KEYS = ("rpy_deg", "rpy_rad", "quaternion", "matrix")
_CONFIG = "a reference configuration name"
_FRAMES = ("world", "local")

# Keys of each task type: (required, optional). ``type`` and ``description`` are common.
_TASK_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "frame": (("frame",), ("target", "mask", "gain", "error", "damping")),
    "relative_frame": (("frame", "reference_frame"), ("target", "mask", "gain", "damping")),
    "posture": ((), ("configuration", "joints", "unit", "gain", "damping")),
    "joint": (("joints",), ("unit", "gain", "damping")),
    "com": ((), ("target", "mask", "gain", "damping")),
    "linear": (("J", "ref"), ("damping",)),
}

# ---------------------------------------------------------------------- specs


@dataclass(frozen=True)
class TaskSpec:
    """A checked task of the ``tasks:`` section (parameters in SI units, angles in rad)."""

    name: str
    type: str
    params: dict[str, Any]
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


def _rotation(ck: Checker, spec: Mapping[str, Any], path: Path_) -> np.ndarray | None:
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


def _alone(ck: Checker, value: Mapping[str, Any], path: Path_, absolute: Any, forms: str) -> None:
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


def _pose_target(ck: Checker, value: Any, path: Path_) -> tuple | None:
    """A frame target: ('absolute', position, rotation) or ('relative', t, R, frame)."""
    if not ck.mapping(value, path, "a target"):
        return None
    position = partial(ck.vector, size=3, unit="m")
    if "relative" in value:
        _alone(ck, value, path, ("position", *_ROTATION_KEYS), _POSE_FORMS)
        rel, rpath = value["relative"], path + ("relative",)
        if not ck.mapping(rel, rpath, "a relative target {translation, rpy_deg, frame}"):
            return None
        ck.keys(rel, rpath, (), ("translation", *_ROTATION_KEYS, "frame"), "in a relative target")
        got = {"translation": np.zeros(3), "frame": "world"} | ck.fields(
            rel, rpath, {"translation": position, "frame": partial(ck.string, choices=_FRAMES)}
        )
        rot = _rotation(ck, rel, rpath)
        if got["translation"] is None or got["frame"] is None:
            return None
        return ("relative", got["translation"], rot, got["frame"])
    ck.keys(value, path, (), ("position", *_ROTATION_KEYS, "relative"), "in a target")
    pos = ck.fields(value, path, {"position": position}).get("position")
    return ("absolute", pos, _rotation(ck, value, path))


def _com_target(ck: Checker, value: Any, path: Path_) -> tuple | None:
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


def _joint_values(ck: Checker, value: Any, path: Path_, allow_list: bool) -> Any:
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


def _mask(ck: Checker, axes: str, mask: Any, path: Path_) -> Any:
    """A mask as the file gives it (a string of axes or booleans), checked by the task."""
    if not (
        isinstance(mask, str) or isinstance(mask, list) and all(isinstance(m, bool) for m in mask)
    ):
        ck.add(
            path,
            f"expected a string of axes in the order {axes!r} "
            f"(e.g. 'xyz') or a list of {len(axes)} true/false, got {describe(mask)}",
        )
    return mask


def check_task(ck: Checker, name: str, value: Any, robot_free: bool) -> TaskSpec | None:
    """Check the parameters of task ``name``: its spec, or ``None``."""
    path: Path_ = ("tasks", name)
    if not ck.mapping(value, path, f"the parameters of task {name!r}"):
        return None
    if "type" not in value:
        ck.add(
            path + ("type",),
            "missing field: 'type' is required (one of " + ", ".join(TASK_TYPES) + ")",
        )
        return None
    kind = ck.string(value["type"], path + ("type",), TASK_TYPES)
    if kind is None:
        return None
    required, optional = _TASK_KEYS[kind]
    ck.keys(
        value, path, ("type", *required), (*optional, "description"), f"for a task of type '{kind}'"
    )
    if robot_free and kind != "linear":
        ck.add(
            path + ("type",),
            f"a '{kind}' task needs a robot: add 'robot:' at the top of "
            "the file, or use type 'linear' (constant J and ref)",
        )
        return None
    frame_name = partial(ck.string, what="a frame name")
    p = ck.fields(
        value,
        path,
        {
            "gain": partial(ck.number, minimum=0.0, unit="1/s", what="a gain"),
            "damping": partial(ck.number, minimum=0.0, unit=_DAMPING_UNIT, what="a damping"),
            "frame": frame_name,
            "reference_frame": frame_name,
            "mask": partial(_mask, ck, "xyz" if kind == "com" else "xyzrpy"),
            "error": partial(ck.string, choices=("log6", "decoupled")),
            "unit": partial(ck.string, choices=_UNITS),
            "target": partial(_com_target if kind == "com" else _pose_target, ck),
            "joints": partial(_joint_values, ck, allow_list=kind == "joint"),
            "configuration": partial(ck.string, what=_CONFIG),
        },
    )
    if kind == "linear" and "J" in value and "ref" in value:
        p["J"] = ck.matrix(value["J"], path + ("J",), None, "a Jacobian J (m rows of nv)")
        if p["J"] is not None:
            p["ref"] = ck.vector(
                value["ref"], path + ("ref",), p["J"].shape[0], what="numbers (one per row of J)"
            )
    return TaskSpec(name, kind, p, ck.line(path))


def check_stack(ck: Checker, value: Any, path: Path_, command_line: bool = False) -> dict[str, Any]:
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
    ck: Checker, value: Any, robot_free: bool, nv: int | None
) -> tuple[dict[str, Any], tuple[np.ndarray, np.ndarray] | None]:
    """Check the ``limits:`` section.

    With a robot: ``enabled`` (its joint limits, default true), ``margin`` [rad or m],
    ``gain`` in (0, 1] and ``acceleration`` [rad/s²] of the bounds made from them. Without:
    ``lower`` and ``upper``, nv numbers each (``.inf`` for none), bounds on q̇.

    Returns:
        The stack settings it gives, and the bounds ``(lower, upper)`` or None.
    """
    path: Path_ = ("limits",)
    settings: dict[str, Any] = {}
    bounds = None
    if not ck.mapping(value, path, "the limits {enabled, margin, gain, acceleration}"):
        return settings, bounds
    allowed = ("lower", "upper") if robot_free else tuple(LIMIT_KEYS)
    ck.keys(value, path, (), allowed, "in 'limits'")
    if not robot_free:
        got = ck.fields(value, path, {k: partial(_setting, ck, n) for k, n in LIMIT_KEYS.items()})
        return {LIMIT_KEYS[k]: v for k, v in got.items() if v is not None}, bounds
    if nv is None or not ("lower" in value or "upper" in value):
        return settings, bounds
    sides = []
    for key, default in (("lower", -np.inf), ("upper", np.inf)):
        if value.get(key) is None:
            sides.append(np.full(nv, default))
            continue
        side = ck.vector(value[key], path + (key,), nv, "rad/s or m/s", infinite=True)
        if side is None:
            return settings, bounds
        sides.append(side)
    lower, upper = sides
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        ck.add(
            path, f"lower > upper at index {int(bad[0])} ({lower[bad[0]]:g} > {upper[bad[0]]:g})"
        )
        return settings, bounds
    return settings, (lower, upper)


def _setting(ck: Checker, name: str, value: Any, path: Path_) -> Any:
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


def check_timeline(ck: Checker, value: Any, duration: float | None) -> list[TimelineEntry]:
    """Check the ``timeline:`` section: its entries, in time order (bad ones left out)."""
    path: Path_ = ("timeline",)
    if not isinstance(value, list):
        ck.add(
            path,
            f"expected a list of operations ('- {{t: 0.0, op: push, task: NAME}}'), "
            f"got {describe(value)}",
        )
        return []
    task = partial(ck.string, what="a task name")
    readers = {
        "task": task,
        "other": task,
        "level": partial(ck.integer, minimum=0, what="a level (0 = highest priority)"),
        "duration": partial(ck.number, minimum=0.0, unit="s", what="a duration"),
    }
    out = []
    last = None
    for i, item in enumerate(value):
        ipath = path + (i,)
        if not ck.mapping(item, ipath, "an operation {t, op, ...}"):
            continue
        item = dict(item)
        if "name" in item and "task" not in item:
            item["task"] = item.pop("name")  # 'name' is an alias of 'task'
            ck.marks = {**ck.marks, ipath + ("task",): ck.line(ipath + ("name",))}
        if "op" not in item:
            ck.add(
                ipath + ("op",),
                "missing field: 'op' is required (one of " + ", ".join(OPERATIONS) + ")",
            )
            continue
        op = ck.string(item["op"], ipath + ("op",), OPERATIONS)
        if op is None:
            continue
        required, optional = OPERATION_FIELDS[op]
        if not ck.keys(item, ipath, ("t", "op", *required), optional, f"for '{op}'"):
            continue
        t = ck.number(item["t"], ipath + ("t",), minimum=0.0, unit="s", what="a time")
        if t is None:
            continue
        if last is not None and t < last - _TIME_TOLERANCE:
            ck.add(
                ipath + ("t",),
                f"times out of order: t = {t:g} s comes after t = {last:g} s "
                "(list the operations in time order)",
            )
        elif duration is not None and t >= duration - _TIME_TOLERANCE:
            ck.add(
                ipath + ("t",),
                f"t = {t:g} s is beyond the duration ({duration:g} s): expected 0 <= t < duration",
            )
        last = t if last is None else max(last, t)
        entry = ck.fields(item, ipath, readers)
        if any(v is None for v in entry.values()):
            continue
        out.append(TimelineEntry(i, t, op, line=ck.line(ipath), **entry))
    return out


def check_robot_spec(ck: Checker, value: Any, base: Path) -> RobotSpec | None:
    """Check ``robot:`` (a name or a URDF mapping; paths relative to ``base``)."""
    path: Path_ = ("robot",)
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
    if not ck.keys(value, path, ("urdf",), _ROBOT_KEYS, "in 'robot'"):
        return None

    def file(name: Any, fpath: Path_) -> str | None:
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

    def directories(raw: Any, dpath: Path_) -> tuple[str, ...]:
        raw = [raw] if isinstance(raw, str) else raw
        if not isinstance(raw, list):
            ck.add(dpath, f"expected a list of directories, got {describe(raw)}")
            return ()
        names = [ck.string(d, dpath + (i,), what="a directory") for i, d in enumerate(raw)]
        return tuple(str((base / os.path.expanduser(n)).resolve()) for n in names if n is not None)

    got = ck.fields(
        value,
        path,
        {
            "urdf": file,
            "srdf": file,
            "package_dirs": directories,
            "free_flyer": ck.boolean,
            "reference": partial(ck.string, what=_CONFIG),
        },
    )
    if got["urdf"] is None or got.get("srdf", "") is None:
        return None
    return RobotSpec(
        urdf=got["urdf"],
        package_dirs=got.get("package_dirs", ()),
        free_flyer=bool(got.get("free_flyer")),
        srdf=got.get("srdf"),
        reference=got.get("reference") or "half_sitting",
    )


def check_initial(ck: Checker, value: Any, robot_free: bool, nv: int | None) -> dict[str, Any]:
    """Check the ``initial:`` section (robot-free: ``q``)."""
    path: Path_ = ("initial",)
    out: dict[str, Any] = {}
    if not ck.mapping(value, path, "the initial state"):
        return out
    if robot_free:
        ck.keys(value, path, (), ("q",), "in 'initial' of a robot-free scenario")
        if "q" in value and nv is not None:
            q = ck.vector(value["q"], path + ("q",), nv, what="numbers (one per variable)")
            if q is not None:
                out["q"] = q
        return out
    ck.keys(value, path, (), ("configuration", "joints", "unit"), "in 'initial'")
    readers = {
        "configuration": partial(ck.string, what=_CONFIG),
        "unit": partial(ck.string, choices=_UNITS),
        "joints": partial(_joint_values, ck, allow_list=False),
    }
    return {k: v for k, v in ck.fields(value, path, readers).items() if v is not None}


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` (the value as YAML, e.g. ``damping=1e-2``, ``mode=classic``).

    Raises:
        ScenarioError: No ``=`` or no key.
    """
    key, sep, raw = str(text).partition("=")
    key = key.strip()
    if not sep or not key:
        raise scenario_error(
            [Problem("command line", None, "", f"expected key=value, got {text!r}")]
        )
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    return key, value


def length_readers(ck: Checker) -> dict[str, Any]:
    """The readers (see :meth:`Checker.fields`) of a run's ``rate`` [Hz] and ``duration`` [s]."""
    return {
        "rate": partial(ck.number, positive=True, unit="Hz", what="a rate"),
        "duration": partial(ck.number, positive=True, unit="s", what="a duration"),
    }


def check_sections(ck: Checker, data: Any, file: Path) -> tuple[dict[str, Any], list[str]]:
    """Check every section of a file that needs no robot.

    Returns:
        The fields of a :class:`~smoothstack.scenario.loading.Scenario` that could be read
        (``title``, ``description``, ``robot_spec``, ``nv``, ``variables``, ``rate``,
        ``duration``, ``stack``, ``tasks``, ``timeline``, ``initial``, ``report``), and the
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
    ck.keys(data, (), ("duration", "tasks", "timeline"), _TOP_KEYS, "at the top level")
    text = {
        "title": partial(ck.string, what="a title"),
        "description": partial(ck.string, what="text"),
    }
    fields: dict[str, Any] = {"title": file.stem, "description": ""}
    fields.update({k: v for k, v in ck.fields(data, (), text).items() if v})

    robot_free = "robot" not in data
    fields["robot_spec"], nv = None, None
    if robot_free:
        if "nv" not in data:
            ck.add(
                ("nv",),
                "missing field: without 'robot', 'nv' (the number of variables) is required",
            )
        else:
            nv = ck.integer(data["nv"], ("nv",), 1, what="a number of variables")
            nv = None if nv < 1 else nv
    else:
        fields["robot_spec"] = check_robot_spec(ck, data["robot"], file.resolve().parent)
        if "nv" in data:
            ck.add(
                ("nv",),
                "'nv' is for robot-free scenarios; with 'robot' it is the robot's (remove it)",
            )
        if "variables" in data:
            ck.add(("variables",), "'variables' is for robot-free scenarios (remove it)")
    fields["nv"] = nv
    fields["variables"] = (
        _variables(ck, data["variables"], nv) if nv and "variables" in data else []
    )

    got = ck.fields(data, (), length_readers(ck))
    fields["rate"] = float(got.get("rate") or 500.0)
    fields["duration"] = duration = got.get("duration")
    fields["stack"] = stack = dict(STACK_DEFAULTS)
    if "stack" in data:
        stack.update(check_stack(ck, data["stack"], ("stack",)))
    fields["bounds"] = None
    if "limits" in data:
        limit_settings, fields["bounds"] = check_limits(ck, data["limits"], robot_free, nv)
        for name in limit_settings:
            if isinstance(data.get("stack"), Mapping) and name in data["stack"]:
                ck.add(("limits",), f"'{name}' is given in 'stack' too: give it once")
        stack.update(limit_settings)

    fields["tasks"] = tasks = _tasks(ck, data["tasks"], robot_free, nv) if "tasks" in data else {}
    fields["timeline"] = []
    if "timeline" in data:
        fields["timeline"] = timeline = check_timeline(ck, data["timeline"], duration)
        if isinstance(data["timeline"], list) and not data["timeline"]:
            ck.add(("timeline",), "expected at least one operation")
        used = {e.task for e in timeline} | {e.other for e in timeline}
        for name in tasks:
            if name not in used:
                ck.warn(("tasks", name), f"task {name!r} is never pushed or inserted")
    fields["initial"] = {}
    if "initial" in data:
        fields["initial"] = check_initial(ck, data["initial"], robot_free, nv)
    fields["report"] = _report(ck, data, tasks)
    # The file's task names, also those whose parameters are wrong (None if the section is
    # not a mapping: then the timeline's names are unknown, not wrong).
    names = list(data["tasks"]) if isinstance(data.get("tasks"), Mapping) else None
    return fields, names


def _variables(ck: Checker, raw: Any, nv: int) -> list[str]:
    """The ``variables:`` of a robot-free scenario: ``nv`` distinct names."""
    if (
        not isinstance(raw, list)
        or len(raw) != nv
        or not all(isinstance(v, str) and v for v in raw)
    ):
        ck.add(
            ("variables",),
            f"expected a list of {nv} names (one per variable), got {describe(raw)}",
        )
    elif len(set(raw)) != nv:
        ck.add(("variables",), "expected distinct names")
    else:
        return list(raw)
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


def _report(ck: Checker, data: Mapping[str, Any], tasks: Mapping[str, TaskSpec]) -> dict[str, Any]:
    """The ``report:`` section: the ``joint`` of Figs. 7-8, the ``velocity_task`` of Figs. 3/5."""
    if "report" not in data or not ck.mapping(data["report"], ("report",), "the report settings"):
        return {}
    ck.keys(data["report"], ("report",), (), _REPORT_KEYS, "in 'report'")
    name = partial(ck.string, what="a name")
    report = ck.fields(data["report"], ("report",), dict.fromkeys(_REPORT_KEYS, name))
    task = report.get("velocity_task")
    if task is not None and isinstance(data.get("tasks"), Mapping) and task not in tasks:
        ck.add(("report", "velocity_task"), f"unknown task {task!r}{suggest(task, tasks)}")
    return report
