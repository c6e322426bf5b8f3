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
from ..runner import OPERATION_FIELDS, TIME_TOLERANCE, Operation
from ..stack import DEFAULTS, OPERATIONS
from .problems import Checker, FieldPath, Key, Problem, describe, scenario_error, suggest
from .task_schema import (
    CONFIG,
    DAMPING_UNIT,
    UNITS,
    TaskSpec,
    check_kind,
    check_obstacles,
    check_task,
    joint_values,
)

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
    "damping": ("a damping", DAMPING_UNIT, False),
    "compatibility_tolerance": ("a tolerance", "rad/s or m/s", False),
    "rank_threshold": ("a number", "", True),
    "null_space_fade": ("a fade ratio", "", False),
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

# ---------------------------------------------------------------------- specs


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
        if latest is not None and t < latest - TIME_TOLERANCE:
            ck.add(
                tpath,
                f"times out of order: t = {t:g} s comes after t = {latest:g} s "
                "(list the operations in time order)",
            )
        elif duration is not None and t >= duration - TIME_TOLERANCE:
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
        op = check_kind(ck, item, ipath, "op", OPERATIONS)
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
            from ..names import close_matches_message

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
        "reference": Key(partial(ck.string, what=CONFIG)),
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
            "configuration": Key(partial(ck.string, what=CONFIG)),
            "joints": Key(partial(joint_values, ck, allow_list=False)),
            "unit": Key(partial(ck.string, choices=UNITS)),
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
