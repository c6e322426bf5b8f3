"""Scenario files: a robot, its tasks and a timeline of stack operations, in YAML.

A scenario describes one experiment completely (see ``docs/scenarios.md`` for the file
format)::

    robot: ur5
    rate: 500            # Hz
    duration: 4.0        # s
    stack: {transition: 0.3, damping: 1.0e-3}
    tasks:
      tool: {type: frame, frame: tool0, mask: xyz,
             target: {relative: {translation: [0.1, 0.0, -0.1]}}}
      posture: {type: posture, gain: 1.0}
    timeline:
      - {t: 0.0, op: push, task: posture}
      - {t: 0.5, op: insert, task: tool, level: 0}

:func:`load_scenario` reads and checks a file without running anything: every problem
found (unknown keys, wrong types, unknown robot, frame or joint names, operations on
tasks that are not in the stack at that time...) is reported at once in one
:class:`~smoothstack.exceptions.ScenarioError` whose message gives, for each problem, the
file, the line, the field (e.g. ``tasks.left_hand.gain``) and what was expected.
:meth:`Scenario.build` creates the robot tasks, the stack and the schedule, and
:func:`run_scenario` runs them with :func:`smoothstack.runner.run_schedule`.
"""

from __future__ import annotations

import contextlib
import difflib
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import _convert, _core
from .exceptions import InvalidInputError, ScenarioError
from .runner import (
    _TIME_TOLERANCE,
    MAX_RECORD_BYTES,
    Operation,
    annotate_outcome,
    record_bytes,
    run_schedule,
)
from .stack import DEFAULTS, MODES, OPERATIONS

__all__ = [
    "MODES",
    "OPERATIONS",
    "STACK_DEFAULTS",
    "TASK_TYPES",
    "Problem",
    "Scenario",
    "load_scenario",
    "parse_override",
    "run_scenario",
]

TASK_TYPES = ("frame", "relative_frame", "posture", "joint", "com", "linear")

#: Settings of the ``stack:`` section and their defaults: those of :class:`smoothstack.Stack`
#: (the C++ ``StackOptions``), as plain data; the file's ``transition`` is the ``duration``.
STACK_DEFAULTS: dict[str, Any] = {
    "mode": DEFAULTS.mode.value,
    "transition": DEFAULTS.duration,
    "profile": DEFAULTS.profile.value,
    "damping": DEFAULTS.damping,
    "strategy": DEFAULTS.strategy.value,
    "method": DEFAULTS.method.value,
    "skip_compatible": DEFAULTS.skip_compatible,
    "compatibility_tolerance": DEFAULTS.compatibility_tolerance,
    "rank_threshold": DEFAULTS.rank_threshold,
}
_STACK_CHOICES = {
    "mode": MODES,
    "profile": tuple(p.value for p in _core.Profile),
    "strategy": tuple(s.value for s in _core.Strategy),
    "method": tuple(m.value for m in _core.Method),
}
_STACK_UNITS = {
    "transition": "s",
    "damping": "units of J², e.g. m²",
    "compatibility_tolerance": "rad/s or m/s",
    "rank_threshold": "",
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
    "tasks",
    "timeline",
    "report",
)
_ROBOT_KEYS = ("urdf", "package_dirs", "free_flyer", "srdf", "reference")
_REPORT_KEYS = ("joint", "velocity_task")
_ROTATION_KEYS = ("rpy_deg", "rpy_rad", "quaternion", "matrix")

# Keys of each task type: (required, optional). ``type`` and ``description`` are common.
_TASK_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "frame": (("frame",), ("target", "mask", "gain", "error", "damping")),
    "relative_frame": (("frame", "reference_frame"), ("target", "mask", "gain", "damping")),
    "posture": ((), ("configuration", "joints", "unit", "gain", "damping")),
    "joint": (("joints",), ("unit", "gain", "damping")),
    "com": ((), ("target", "mask", "gain", "damping")),
    "linear": (("J", "ref"), ("damping",)),
}

# Keys of each timeline operation besides ``t`` and ``op`` (``name`` is an alias of ``task``).
_OP_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "push": (("task",), ("duration",)),
    "insert": (("task", "level"), ("duration",)),
    "remove": (("task",), ("duration",)),
    "swap": (("task", "other"), ("duration",)),
    "move": (("task", "level"), ("duration",)),
    "clear": ((), ("duration",)),
}

#: Most control steps (rate × duration) of one run; see also runner.MAX_RECORD_BYTES.
MAX_STEPS = 10_000_000

Path_ = tuple[Any, ...]


# ---------------------------------------------------------------------- problems


@dataclass(frozen=True)
class Problem:
    """One thing wrong in a scenario.

    Attributes:
        file: The scenario file (as given), or ``"command line"`` for an override.
        line: 1-based line of the offending key or item, ``None`` if unknown.
        field: Dotted path of the field, e.g. ``tasks.left_hand.gain`` or ``timeline[2].t``.
        message: What is wrong and what was expected.
    """

    file: str
    line: int | None
    field: str
    message: str

    def __str__(self) -> str:
        where = self.file if self.line is None else f"{self.file}:{self.line}"
        return (
            f"{where}: {self.field}: {self.message}" if self.field else f"{where}: {self.message}"
        )


def _scenario_error(problems: list[Problem]) -> ScenarioError:
    if len(problems) == 1:
        text = str(problems[0])
    else:
        files = sorted({p.file for p in problems})
        head = files[0] if len(files) == 1 else "scenario"
        text = f"{head}: {len(problems)} problems:\n" + "\n".join(f"  {p}" for p in problems)
    err = ScenarioError(text)
    err.problems = list(problems)  # type: ignore[attr-defined]
    return err


def _field(path: Path_) -> str:
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _suggest(word: str, candidates: Any) -> str:
    close = difflib.get_close_matches(str(word), [str(c) for c in candidates], n=3, cutoff=0.6)
    return f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""


def _describe(value: Any) -> str:
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if value is None:
        return "nothing (null)"
    return f"{type(value).__name__} {value!r}"


class _Checker:
    """Collects problems, with the line of each field from the YAML node marks."""

    def __init__(self, file: str, marks: Mapping[Path_, int]) -> None:
        self.file = file
        self.marks = marks
        self.problems: list[Problem] = []
        self.warnings: list[Problem] = []

    def line(self, path: Path_) -> int | None:
        while path not in self.marks and path:
            path = path[:-1]
        return self.marks.get(path)

    def add(self, path: Path_, message: str) -> None:
        self.problems.append(Problem(self.file, self.line(path), _field(path), message))

    def warn(self, path: Path_, message: str) -> None:
        self.warnings.append(Problem(self.file, self.line(path), _field(path), message))

    # -------------------------------------------------------------- shapes
    def mapping(self, value: Any, path: Path_, what: str) -> bool:
        if isinstance(value, Mapping):
            return True
        self.add(path, f"expected {what} (a mapping of keys), got {_describe(value)}")
        return False

    def keys(
        self,
        value: Mapping[str, Any],
        path: Path_,
        required: Any = (),
        optional: Any = (),
        context: str = "",
    ) -> bool:
        """Check the keys of a mapping; return whether every required key is present."""
        allowed = list(required) + [k for k in optional if k not in required]
        ok = True
        for key in value:
            if key not in allowed:
                where = f" {context}" if context else ""
                self.add(
                    path + (key,),
                    f"unknown key{where}{_suggest(key, allowed)}; expected one of: "
                    + ", ".join(allowed),
                )
        for key in required:
            if key not in value:
                where = f" {context}" if context else ""
                self.add(path + (key,), f"missing field{where}: '{key}' is required")
                ok = False
        return ok

    # -------------------------------------------------------------- scalars
    def number(
        self,
        value: Any,
        path: Path_,
        *,
        minimum: float | None = None,
        positive: bool = False,
        unit: str = "",
        what: str = "a number",
    ) -> float | None:
        units = f" [{unit}]" if unit else ""
        bound = " > 0" if positive else (f" >= {minimum:g}" if minimum is not None else "")
        expected = f"{what}{bound}{units}"
        number = value
        if isinstance(value, str):
            # YAML 1.1 reads 1e-6 (no dot) as a string; accept it as the number it means.
            with contextlib.suppress(ValueError):
                number = float(value)
        try:
            out = _convert.real(number, "")
        except InvalidInputError:
            self.add(path, f"expected {expected}, got {_describe(value)}")
            return None
        if not math.isfinite(out):
            noun = what.split(" ", 1)[1] if what.startswith(("a ", "an ")) else what
            self.add(path, f"expected a finite {noun}{bound}{units}, got {value!r}")
            return None
        if positive and out <= 0.0 or minimum is not None and out < minimum:
            self.add(path, f"expected {expected}, got {value!r}")
            return None
        return out

    def integer(self, value: Any, path: Path_, minimum: int = 0, what: str = "an integer") -> int:
        # A file's 1.0 is not an integer (the shared converter would take it).
        if isinstance(value, int):
            with contextlib.suppress(InvalidInputError):
                return _convert.integer(value, what, minimum=minimum)
        self.add(path, f"expected {what} >= {minimum}, got {_describe(value)}")
        return -1

    def string(self, value: Any, path: Path_, choices: Any = None, what: str = "a name") -> Any:
        try:
            value = _convert.name(value, what)
        except InvalidInputError:
            expected = f"one of {', '.join(choices)}" if choices else what
            self.add(path, f"expected {expected}, got {_describe(value)}")
            return None
        if choices is not None and value not in choices:
            self.add(
                path,
                f"unknown value {value!r}{_suggest(value, choices)}; expected one of: "
                + ", ".join(choices),
            )
            return None
        return value

    def boolean(self, value: Any, path: Path_) -> bool | None:
        try:
            return _convert.boolean(value, "")
        except InvalidInputError:
            self.add(path, f"expected true or false, got {_describe(value)}")
            return None

    def vector(
        self, value: Any, path: Path_, size: int | None, unit: str = "", what: str = "numbers"
    ) -> np.ndarray | None:
        units = f" [{unit}]" if unit else ""
        count = f"{size} " if size is not None else ""
        if not isinstance(value, list) or (size is not None and len(value) != size):
            self.add(path, f"expected a list of {count}{what}{units}, got {_describe(value)}")
            return None
        before = len(self.problems)
        out = [self.number(v, path + (i,), unit=unit) for i, v in enumerate(value)]
        if len(self.problems) > before:
            return None
        return np.array(out, dtype=np.float64)

    def matrix(self, value: Any, path: Path_, cols: int | None, what: str) -> np.ndarray | None:
        if not isinstance(value, list) or not value:
            self.add(path, f"expected {what} (a list of rows), got {_describe(value)}")
            return None
        rows = []
        for i, row in enumerate(value):
            r = self.vector(row, path + (i,), cols, what="numbers (one row)")
            if r is None:
                return None
            rows.append(r)
        if cols is None and len({len(r) for r in rows}) > 1:
            self.add(path, f"expected {what} with rows of equal length")
            return None
        return np.array(rows, dtype=np.float64)


# ---------------------------------------------------------------------- YAML with lines


#: Bounds on what a scenario file may make the parser do (far above any real scenario).
MAX_FILE_BYTES = 10_000_000
MAX_NESTING = 64
MAX_ALIAS_VALUES = 10_000


class _LimitError(Exception):
    """A bound of the YAML reader was exceeded at ``line``."""

    def __init__(self, line: int | None, message: str) -> None:
        super().__init__(message)
        self.line = line
        self.message = message


class _BoundedLoader(yaml.SafeLoader):
    """pyyaml's safe loader with the nesting depth bounded (its composer is recursive)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_NESTING:
                mark = self.peek_event().start_mark
                raise _LimitError(
                    mark.line + 1,
                    f"nested more than {MAX_NESTING} levels deep (lists or mappings inside "
                    "each other); a scenario needs a few",
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _decode(raw: bytes, label: str) -> str:
    """The text of a scenario file: UTF-8 (with or without BOM) or UTF-16 with a BOM."""

    def refuse(message: str, line: int | None = None) -> ScenarioError:
        return _scenario_error([Problem(label, line, "", message)])

    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError:
            raise refuse(
                "not valid UTF-16 text (it starts with a UTF-16 byte-order mark)"
            ) from None
    if b"\x00" in raw:
        raise refuse(
            "this is not a text file (it contains NUL bytes): expected a YAML scenario, "
            "in UTF-8 or UTF-16 with a byte-order mark"
        )
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise refuse(
            f"not UTF-8 text (byte 0x{raw[exc.start]:02x} cannot be decoded): save the file "
            "as UTF-8 (or UTF-16 with a byte-order mark)",
            line,
        ) from None


def _read_yaml(path: Path, label: str) -> tuple[Any, dict[Path_, int]]:
    """Parse ``path`` into plain data and the 1-based line of every key and item.

    The reader is bounded, so that no file can hang or crash it: at most
    :data:`MAX_FILE_BYTES`, :data:`MAX_NESTING` levels of nesting, and
    :data:`MAX_ALIAS_VALUES` values repeated through YAML aliases (``*name``), which
    would otherwise let a few hundred bytes expand to billions of values.
    """
    try:
        if path.is_file() and path.stat().st_size > MAX_FILE_BYTES:
            size = path.stat().st_size / 1e6
            message = f"the file is {size:.0f} MB; a scenario file is at most "
            message += f"{MAX_FILE_BYTES / 1e6:.0f} MB"
            raise _scenario_error([Problem(label, None, "", message)])
        raw = path.read_bytes()
    except FileNotFoundError:
        raise _scenario_error([Problem(label, None, "", "file not found")]) from None
    except IsADirectoryError:
        raise _scenario_error([Problem(label, None, "", "is a folder, not a file")]) from None
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise _scenario_error(
            [Problem(label, None, "", f"cannot read the file: {reason}")]
        ) from None
    text = _decode(raw, label)
    loader = _BoundedLoader(text)
    marks: dict[Path_, int] = {}
    try:
        node = loader.get_single_node()
        if node is None:
            raise _scenario_error([Problem(label, 1, "", "the file is empty")])
        problems: list[Problem] = []
        walk = _Walk(loader, marks, problems, label)
        data = walk.data(node, ())
        if problems:
            raise _scenario_error(problems)
        return data, marks
    except _LimitError as exc:
        raise _scenario_error([Problem(label, exc.line, "", exc.message)]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = exc.problem or exc.context or "invalid YAML"
        raise _scenario_error([Problem(label, line, "", f"YAML syntax error: {what}")]) from None
    except yaml.YAMLError as exc:
        raise _scenario_error([Problem(label, None, "", f"YAML error: {exc}")]) from None
    except RecursionError:  # a last resort: the bounds above should make it unreachable
        message = "too deeply nested to be read"
        raise _scenario_error([Problem(label, None, "", message)]) from None
    finally:
        loader.dispose()


class _Walk:
    """Converts composed YAML nodes to plain data, recording lines, with aliases bounded.

    An alias is a reference to an earlier node: the node graph stays small, but its
    expansion into data can be exponential ("billion laughs"). Every node met a second
    time is counted, and a node that contains itself (``&a [*a]``) is refused.
    """

    def __init__(self, loader: Any, marks: dict[Path_, int], problems: list, label: str) -> None:
        self.loader = loader
        self.marks = marks
        self.problems = problems
        self.label = label
        self.seen: set[int] = set()
        self.repeated = 0
        self.ancestors: set[int] = set()
        self.own: dict[int, set[int]] = {}

    def data(self, node: yaml.Node, path: Path_) -> Any:
        self.marks.setdefault(path, node.start_mark.line + 1)
        if id(node) in self.ancestors:
            raise _LimitError(
                self.marks.get(path), "a YAML alias refers to a value that contains it"
            )
        if id(node) in self.seen:
            self.repeated += 1
            if self.repeated > MAX_ALIAS_VALUES:
                # An alias has no line of its own: the top-level key it is under.
                raise _LimitError(
                    self.marks.get(path[:1]),
                    f"YAML aliases (*name) repeat more than {MAX_ALIAS_VALUES} values: "
                    "refused (aliases that repeat each other can expand without end)",
                )
        self.seen.add(id(node))
        if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
            self.ancestors.add(id(node))
            try:
                if isinstance(node, yaml.MappingNode):
                    return self._mapping(node, path)
                return [self.data(item, path + (i,)) for i, item in enumerate(node.value)]
            finally:
                self.ancestors.discard(id(node))
        return self.loader.construct_object(node, deep=True)

    def _mapping(self, node: yaml.MappingNode, path: Path_) -> dict[str, Any]:
        loader, label = self.loader, self.label
        # A mapping's own keys, before its merges are flattened into it (kept: an aliased
        # mapping is met again, already flattened).
        own = self.own.setdefault(id(node), {id(k) for k, _ in node.value})
        loader.flatten_mapping(node)  # resolves "<<: *anchor" merges
        out: dict[str, Any] = {}
        merged: set[str] = set()  # keys from a merge, which the mapping's own keys override
        for key_node, value_node in node.value:
            line = key_node.start_mark.line + 1
            if not isinstance(key_node, yaml.ScalarNode):
                self.problems.append(
                    Problem(label, line, _field(path), "a key must be a plain name")
                )
                continue
            key = str(loader.construct_object(key_node))
            if id(key_node) not in own:
                merged.add(key)
            elif key in merged:
                merged.discard(key)
                out.pop(key)
            if key in out:
                self.problems.append(
                    Problem(label, line, _field(path + (key,)), "duplicate key (given twice)")
                )
                continue
            self.marks[path + (key,)] = line
            out[key] = self.data(value_node, path + (key,))
        return out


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


def _rotation(ck: _Checker, spec: Mapping[str, Any], path: Path_) -> np.ndarray | None:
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


def _alone(ck: _Checker, value: Mapping[str, Any], path: Path_, absolute: Any, forms: str) -> None:
    """Refuse keys beside ``relative`` (a target is relative or absolute, not both)."""
    for key in value:
        if key == "relative":
            continue
        if key in absolute:
            ck.add(path + (key,), f"'{key}' cannot be combined with 'relative': {forms}")
        else:
            ck.add(
                path + (key,),
                f"unknown key next to 'relative'{_suggest(key, ('relative', *absolute))}; " + forms,
            )


def _pose_target(ck: _Checker, value: Any, path: Path_) -> tuple | None:
    """A frame target: ('absolute', position, rotation) or ('relative', t, R, frame)."""
    if not ck.mapping(value, path, "a target"):
        return None
    if "relative" in value:
        _alone(ck, value, path, ("position", *_ROTATION_KEYS), _POSE_FORMS)
        rel, rpath = value["relative"], path + ("relative",)
        if not ck.mapping(rel, rpath, "a relative target {translation, rpy_deg, frame}"):
            return None
        ck.keys(rel, rpath, (), ("translation", *_ROTATION_KEYS, "frame"), "in a relative target")
        trans = np.zeros(3)
        if "translation" in rel:
            trans = ck.vector(rel["translation"], rpath + ("translation",), 3, "m")
        frame = "world"
        if "frame" in rel:
            frame = ck.string(rel["frame"], rpath + ("frame",), ("world", "local"))
        rot = _rotation(ck, rel, rpath)
        if trans is None or frame is None:
            return None
        return ("relative", trans, rot, frame)
    ck.keys(value, path, (), ("position", *_ROTATION_KEYS, "relative"), "in a target")
    pos = None
    if "position" in value:
        pos = ck.vector(value["position"], path + ("position",), 3, "m")
    return ("absolute", pos, _rotation(ck, value, path))


def _com_target(ck: _Checker, value: Any, path: Path_) -> tuple | None:
    if not ck.mapping(value, path, "a target"):
        return None
    if "relative" in value:
        _alone(ck, value, path, ("position",), _COM_FORMS)
        rel, rpath = value["relative"], path + ("relative",)
        if not ck.mapping(rel, rpath, "a relative target {translation}"):
            return None
        ck.keys(rel, rpath, ("translation",), (), "in a CoM relative target")
        if "translation" not in rel:
            return None
        trans = ck.vector(rel["translation"], rpath + ("translation",), 3, "m")
        return None if trans is None else ("relative", trans)
    ck.keys(value, path, ("position",), ("relative",), "in a CoM target")
    if "position" not in value:
        return None
    pos = ck.vector(value["position"], path + ("position",), 3, "m")
    return None if pos is None else ("absolute", pos)


def _joint_values(ck: _Checker, value: Any, path: Path_, allow_list: bool) -> Any:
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


def _check_task(ck: _Checker, name: str, value: Any, robot_free: bool) -> TaskSpec | None:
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
    p: dict[str, Any] = {}
    if "gain" in value:
        p["gain"] = ck.number(
            value["gain"], path + ("gain",), minimum=0.0, unit="1/s", what="a gain"
        )
    if "damping" in value:
        p["damping"] = ck.number(
            value["damping"],
            path + ("damping",),
            minimum=0.0,
            unit="units of J², e.g. m²",
            what="a damping",
        )
    for key in ("frame", "reference_frame"):
        if key in value:
            p[key] = ck.string(value[key], path + (key,), what="a frame name")
    if "mask" in value:
        mask = value["mask"]
        ok = isinstance(mask, str) or (
            isinstance(mask, list) and all(isinstance(m, bool) for m in mask)
        )
        if not ok:
            axes = "xyz" if kind == "com" else "xyzrpy"
            ck.add(
                path + ("mask",),
                f"expected a string of axes in the order {axes!r} "
                f"(e.g. 'xyz') or a list of {len(axes)} true/false, got {_describe(mask)}",
            )
        p["mask"] = mask
    if "error" in value:
        p["error"] = ck.string(value["error"], path + ("error",), ("log6", "decoupled"))
    if "unit" in value:
        p["unit"] = ck.string(value["unit"], path + ("unit",), ("rad", "deg"))
    if "target" in value:
        target = value["target"]
        if kind == "com":
            p["target"] = _com_target(ck, target, path + ("target",))
        else:
            p["target"] = _pose_target(ck, target, path + ("target",))
    if "joints" in value:
        p["joints"] = _joint_values(ck, value["joints"], path + ("joints",), kind == "joint")
    if "configuration" in value:
        p["configuration"] = ck.string(
            value["configuration"], path + ("configuration",), what="a reference configuration name"
        )
    if kind == "linear" and "J" in value and "ref" in value:
        p["J"] = ck.matrix(value["J"], path + ("J",), None, "a Jacobian J (m rows of nv)")
        if p["J"] is not None:
            p["ref"] = ck.vector(
                value["ref"], path + ("ref",), p["J"].shape[0], what="numbers (one per row of J)"
            )
    return TaskSpec(name, kind, p, ck.line(path))


def _check_stack(ck: _Checker, value: Any, path: Path_) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if not ck.mapping(value, path, "the stack settings"):
        return out
    ck.keys(value, path, (), tuple(STACK_DEFAULTS), "in 'stack'")
    for key, v in value.items():
        if key not in STACK_DEFAULTS:
            continue
        parsed = _stack_value(ck, key, v, path + (key,))
        if parsed is not None:
            out[key] = parsed
    return out


def _stack_value(ck: _Checker, key: str, value: Any, path: Path_) -> Any:
    if key in _STACK_CHOICES:
        return ck.string(value, path, _STACK_CHOICES[key])
    if key == "skip_compatible":
        return ck.boolean(value, path)
    if key == "rank_threshold":
        return ck.number(value, path, positive=True)
    what = {"transition": "a duration", "damping": "a damping"}.get(key, "a tolerance")
    return ck.number(value, path, minimum=0.0, unit=_STACK_UNITS[key], what=what)


def _check_timeline(ck: _Checker, value: Any, duration: float | None) -> list[TimelineEntry]:
    path: Path_ = ("timeline",)
    if not isinstance(value, list):
        ck.add(
            path,
            f"expected a list of operations ('- {{t: 0.0, op: push, task: NAME}}'), "
            f"got {_describe(value)}",
        )
        return []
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
        required, optional = _OP_KEYS[op]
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
        entry: dict[str, Any] = {}
        for key in ("task", "other"):
            if key in item:
                entry[key] = ck.string(item[key], ipath + (key,), what="a task name")
        if "level" in item:
            entry["level"] = ck.integer(
                item["level"], ipath + ("level",), 0, what="a level (0 = highest priority)"
            )
        if "duration" in item:
            entry["duration"] = ck.number(
                item["duration"], ipath + ("duration",), minimum=0.0, unit="s", what="a duration"
            )
        if any(v is None for v in entry.values()):
            continue
        out.append(TimelineEntry(i, t, op, line=ck.line(ipath), **entry))
    return out


def _simulate_order(ck: _Checker, entries: list[TimelineEntry], names: Any) -> None:
    """Replay the requested priority order along the timeline and check each operation."""
    order: list[str] = []
    gone: dict[str, float] = {}  # task -> when it left the stack
    for e in entries:
        ipath: Path_ = ("timeline", e.index)
        now = f"at t = {e.t:g} s"
        stack_now = f"(stack then, top first: [{', '.join(order)}])"

        def absent(
            task: str, key: str, ipath: Path_ = ipath, now: str = now, stack_now: str = stack_now
        ) -> bool:
            if task not in names:
                ck.add(
                    ipath + (key,),
                    f"unknown task {task!r}{_suggest(task, names)}; the tasks are: "
                    + ", ".join(names),
                )
                return True
            if task not in order:
                left = f"; it left the stack at t = {gone[task]:g} s" if task in gone else ""
                ck.add(ipath + (key,), f"task {task!r} is not in the stack {now}{left} {stack_now}")
                return True
            return False

        if e.op in ("push", "insert"):
            if e.task not in names:
                ck.add(
                    ipath + ("task",),
                    f"unknown task {e.task!r}{_suggest(e.task, names)}; "
                    "the tasks are: " + ", ".join(names),
                )
                continue
            if e.task in order:
                ck.add(
                    ipath + ("task",), f"task {e.task!r} is already in the stack {now} {stack_now}"
                )
                continue
            level = len(order) if e.op == "push" else e.level
            if level > len(order):
                ck.add(
                    ipath + ("level",),
                    f"level {level} out of range {now}: expected 0 to {len(order)} {stack_now}",
                )
                continue
            order.insert(level, e.task)
        elif e.op == "remove":
            if not absent(e.task, "task"):
                order.remove(e.task)
                gone[e.task] = e.t
        elif e.op == "swap":
            if absent(e.task, "task") | absent(e.other, "other"):
                continue
            if e.task == e.other:
                ck.add(ipath + ("other",), f"cannot swap task {e.task!r} with itself")
                continue
            a, b = order.index(e.task), order.index(e.other)
            order[a], order[b] = order[b], order[a]
        elif e.op == "move":
            if absent(e.task, "task"):
                continue
            if e.level > len(order) - 1:
                ck.add(
                    ipath + ("level",),
                    f"level {e.level} out of range {now}: expected 0 to "
                    f"{len(order) - 1} {stack_now}",
                )
                continue
            order.remove(e.task)
            order.insert(e.level, e.task)
        else:
            for task in order:
                gone[task] = e.t
            order.clear()


# ---------------------------------------------------------------------- robot-free runs


class _PointRobot:
    """A stand-in robot for scenarios without one: ``q`` in R^nv, ``q ⊕ v·dt = q + v·dt``.

    It lets :func:`smoothstack.runner.run_schedule` integrate and record a robot-free
    scenario exactly as a robot one (the linear tasks do not read ``q``).
    """

    free_flyer = False

    def __init__(self, nv: int, names: list[str], q0: np.ndarray) -> None:
        self.nq = self.nv = int(nv)
        self.name = "linear"
        self.joint_names = list(names)
        self.q_indices = self.v_indices = np.arange(nv, dtype=np.intp)
        self.lower_limits = np.full(nv, -np.inf)
        self.upper_limits = np.full(nv, np.inf)
        self.q0 = np.array(q0, dtype=np.float64)

    def update(self, q: Any) -> None:
        """Nothing to compute."""

    def integrate(self, q: Any, v: Any, dt: float = 1.0) -> np.ndarray:
        """Return ``q + v·dt``."""
        return np.asarray(q, dtype=np.float64) + np.asarray(v, dtype=np.float64) * float(dt)


class _LinearRecord:
    """Records a linear task: its Jacobian, and as its error the residual ``J q̇ − ė*``.

    A linear task is a velocity target with no position error; its residual says how
    well the stack's last output realizes it (zero for a task on top of a feasible stack).
    """

    def __init__(self, task: Any, stack: Any) -> None:
        self._task = task
        self._stack = stack
        self.name = task.name
        self.dim = int(task.dim)

    def compute_jacobian(self) -> np.ndarray:
        """Return the constant ``J``, shape ``(dim, nv)``."""
        return np.array(self._task.J, dtype=np.float64)

    def compute_error(self) -> np.ndarray:
        """Return ``J q̇ − ė*`` for the stack's last ``q̇``, shape ``(dim,)``."""
        J = np.asarray(self._task.J)
        return J @ np.asarray(self._stack.qdot) - np.asarray(self._task.ref)


# ---------------------------------------------------------------------- the scenario


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` (the value as YAML, e.g. ``damping=1e-2``, ``mode=classic``).

    Raises:
        ScenarioError: No ``=`` or no key.
    """
    key, sep, raw = str(text).partition("=")
    key = key.strip()
    if not sep or not key:
        raise _scenario_error(
            [Problem("command line", None, "", f"expected key=value, got {text!r}")]
        )
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    return key, value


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
        stack: The stack settings, defaults filled in (see :data:`STACK_DEFAULTS`).
        tasks: name -> :class:`TaskSpec`, in file order.
        timeline: The operations, in time order.
        initial: The ``initial:`` section, checked.
        report: The ``report:`` section (``joint``, ``velocity_task``).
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
    warnings: list[Problem] = field(default_factory=list)
    _marks: dict[Path_, int] = field(default_factory=dict, repr=False)
    _label: str = ""
    _record_width: tuple[int, int, tuple[int, ...]] = (0, 0, ())

    # -------------------------------------------------------------- settings
    def settings(self, mode: str | None = None, **overrides: Any) -> dict[str, Any]:
        """The stack settings with ``mode`` and ``overrides`` applied (checked).

        Raises:
            ScenarioError: An unknown setting or an invalid value (named ``command line``).
        """
        ck = _Checker("command line", {})
        if mode is not None:
            overrides["mode"] = mode
        out = dict(self.stack)
        for key, value in overrides.items():
            if key not in STACK_DEFAULTS:
                ck.add(
                    ("stack", key),
                    f"unknown setting{_suggest(key, STACK_DEFAULTS)}; "
                    "expected one of: " + ", ".join(STACK_DEFAULTS),
                )
                continue
            parsed = _stack_value(ck, key, value, ("stack", key))
            if parsed is not None:
                out[key] = parsed
        if ck.problems:
            raise _scenario_error(ck.problems)
        return out

    def run_length(
        self, rate: float | None = None, duration: float | None = None
    ) -> tuple[float, float]:
        """``(rate [Hz], duration [s])`` with the overrides applied (checked).

        Raises:
            ScenarioError: A rate or duration that is not > 0, or too many steps
                (:data:`MAX_STEPS`, or records above ``runner.MAX_RECORD_BYTES``).
        """
        ck = _Checker("command line", {})
        r = (
            self.rate
            if rate is None
            else ck.number(rate, ("rate",), positive=True, unit="Hz", what="a rate")
        )
        d = (
            self.duration
            if duration is None
            else ck.number(duration, ("duration",), positive=True, unit="s", what="a duration")
        )
        if not ck.problems:
            _check_steps(ck, float(r), float(d), self._record_width, ("duration",))
        if ck.problems:
            raise _scenario_error(ck.problems)
        return float(r), float(d)

    # -------------------------------------------------------------- building
    def initial_configuration(self) -> np.ndarray:
        """The initial configuration ``q0`` (``(nq,)``; robot-free: ``(nv,)``)."""
        if self.robot is None:
            return np.array(self.initial.get("q", np.zeros(self.nv)), dtype=np.float64)
        ck = _Checker(self._label, self._marks)
        q0 = _initial_q(ck, self)
        if ck.problems:
            raise _scenario_error(ck.problems)
        return q0

    def build(self, mode: str | None = None, **overrides: Any) -> tuple[Any, Any, dict, list, Any]:
        """Create the tasks, an empty stack and the schedule.

        Args:
            mode: ``"smooth"`` or ``"classic"``; ``None`` keeps ``stack.mode``.
            **overrides: Stack settings that replace the file's (keys of
                :data:`STACK_DEFAULTS`, e.g. ``damping=1e-2``, ``transition=0.5``).

        Returns:
            ``(robot, stack, tasks, operations, q0)``: the robot (``None`` if robot-free),
            a :class:`smoothstack.Stack`, name -> task (robot tasks and
            :class:`smoothstack.LinearTask`), the :class:`smoothstack.runner.Operation`
            list (tasks by name) and the initial configuration.

        Raises:
            ScenarioError: An invalid mode or override.
        """
        from .stack import Stack

        cfg = self.settings(mode, **overrides)
        q0 = self.initial_configuration()
        ck = _Checker(self._label, self._marks)
        tasks = _build_tasks(ck, self, q0)
        if ck.problems:
            raise _scenario_error(ck.problems)
        stack = Stack(
            self.nv,
            duration=cfg["transition"],
            profile=cfg["profile"],
            mode=cfg["mode"],
            damping=cfg["damping"],
            strategy=cfg["strategy"],
            method=cfg["method"],
            skip_compatible=cfg["skip_compatible"],
            compatibility_tolerance=cfg["compatibility_tolerance"],
            rank_threshold=cfg["rank_threshold"],
        )
        ops = []
        for e in self.timeline:
            if e.op in ("push", "insert"):
                ops.append(Operation(e.t, e.op, task=e.task, level=e.level, duration=e.duration))
            else:
                ops.append(
                    Operation(
                        e.t, e.op, name=e.task, other=e.other, level=e.level, duration=e.duration
                    )
                )
        return self.robot, stack, tasks, ops, q0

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
            f"(transition {s['transition']:g} s, {s['profile']}, damping {s['damping']:g})"
        )


def _check_steps(
    ck: _Checker,
    rate: float,
    duration: float,
    width: tuple[int, int, tuple[int, ...]],
    path: Path_,
) -> None:
    """Refuse runs of more than :data:`MAX_STEPS` steps or too large a record."""
    steps = rate * duration
    if steps > MAX_STEPS:
        ck.add(
            path,
            f"duration {duration:g} s at rate {rate:g} Hz is {steps:.3g} control steps; at "
            f"most {MAX_STEPS:,} per run: lower the rate or the duration",
        )
        return
    nq, nv, dims = width
    size = record_bytes(max(1, round(steps)), nq, nv, dims)
    if size > MAX_RECORD_BYTES:
        ck.add(
            path,
            f"{round(steps):,} control steps of {nq + nv} variables and {len(dims)} tasks "
            f"would record {size / 1e9:.1f} GB; at most {MAX_RECORD_BYTES / 1e9:g} GB: lower "
            "the rate or the duration",
        )


def _load_robot(ck: _Checker, spec: RobotSpec) -> Any:
    from .exceptions import UnknownNameError
    from .robot import Robot

    try:
        if spec.example is not None:
            return Robot.from_example(spec.example)
        return Robot.from_urdf(
            spec.urdf,
            package_dirs=list(spec.package_dirs),
            free_flyer=spec.free_flyer,
            srdf=spec.srdf,
            reference=spec.reference,
        )
    except UnknownNameError as exc:
        key = ("robot",) if spec.example is not None else ("robot", "reference")
        ck.add(key, str(exc))
    except InvalidInputError as exc:
        key = ("robot",) if spec.example is not None else ("robot", "urdf")
        ck.add(key, str(exc))
    except Exception as exc:  # noqa: BLE001 - a loader failure is the user's robot's problem
        ck.add(("robot",), f"cannot load the robot: {type(exc).__name__}: {exc}")
    return None


def _check_robot_spec(ck: _Checker, value: Any, base: Path) -> RobotSpec | None:
    path: Path_ = ("robot",)
    if isinstance(value, str):
        from example_robot_data import robots_loader

        if value not in robots_loader.ROBOTS:
            from .robot import close_matches_message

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

    def file(key: str) -> str | None:
        name = ck.string(value[key], path + (key,), what="a file path")
        if name is None:
            return None
        full = (base / os.path.expanduser(name)).resolve()
        if not full.is_file():
            ck.add(
                path + (key,),
                f"file not found: {str(full)!r} (paths are relative to the scenario file)",
            )
            return None
        return str(full)

    urdf = file("urdf")
    srdf = file("srdf") if "srdf" in value else None
    dirs: list[str] = []
    if "package_dirs" in value:
        raw = value["package_dirs"]
        raw = [raw] if isinstance(raw, str) else raw
        if not isinstance(raw, list):
            ck.add(
                path + ("package_dirs",), f"expected a list of directories, got {_describe(raw)}"
            )
        else:
            for i, d in enumerate(raw):
                name = ck.string(d, path + ("package_dirs", i), what="a directory")
                if name is not None:
                    dirs.append(str((base / os.path.expanduser(name)).resolve()))
    free_flyer = False
    if "free_flyer" in value:
        free_flyer = bool(ck.boolean(value["free_flyer"], path + ("free_flyer",)))
    reference = "half_sitting"
    if "reference" in value:
        reference = (
            ck.string(
                value["reference"], path + ("reference",), what="a reference configuration name"
            )
            or reference
        )
    if urdf is None or ("srdf" in value and srdf is None):
        return None
    return RobotSpec(
        urdf=urdf, package_dirs=tuple(dirs), free_flyer=free_flyer, srdf=srdf, reference=reference
    )


def _joint_coordinates(
    ck: _Checker, robot: Any, name: str, value: float, unit: str, path: Path_
) -> np.ndarray | None:
    """The coordinates of a 1-dof joint for a value (rad or deg for revolute joints, m)."""
    from .exceptions import UnknownNameError

    try:
        jid = robot.joint_id(name)
    except UnknownNameError as exc:
        ck.add(path, str(exc))
        return None
    jm = robot.model.joints[jid]
    kind = jm.shortname()
    if jm.nv != 1 or jm.nq not in (1, 2):
        ck.add(
            path,
            f"joint {name!r} ({kind}) has {jm.nv} degrees of freedom; only 1-dof "
            "joints can be set by value",
        )
        return None
    # Pinocchio names prismatic joints JointModelP* (PX, PY, PZ, PrismaticUnaligned); every
    # other 1-dof joint is an angle (RX, RY, RZ, RevoluteUnaligned, RUB* continuous...).
    prismatic = kind.startswith("JointModelP")
    angle = math.radians(value) if unit == "deg" and not prismatic else value
    if jm.nq == 2:  # continuous joint stored as (cos, sin)
        return np.array([math.cos(angle), math.sin(angle)])
    lo = float(robot.model.lowerPositionLimit[jm.idx_q])
    hi = float(robot.model.upperPositionLimit[jm.idx_q])
    if not lo - 1e-9 <= angle <= hi + 1e-9:
        units = "m" if prismatic else "rad"
        shown = f"{value:g} {unit}" if unit == "deg" and not prismatic else f"{value:g} {units}"
        hint = "" if prismatic or unit == "deg" else " (angles are in rad unless unit: deg)"
        ck.add(
            path,
            f"{shown} is outside the limits of joint {name!r}: expected "
            f"{lo:.4g} to {hi:.4g} {units}{hint}",
        )
        return None
    return np.array([angle])


def _set_joints(
    ck: _Checker, robot: Any, q: np.ndarray, values: Mapping[str, float], unit: str, path: Path_
) -> np.ndarray:
    q = q.copy()
    for name, value in values.items():
        coords = _joint_coordinates(ck, robot, name, value, unit, path + (name,))
        if coords is not None:
            jm = robot.model.joints[robot.joint_id(name)]
            q[jm.idx_q : jm.idx_q + jm.nq] = coords
    return q


def _reference_configuration(ck: _Checker, robot: Any, name: str, path: Path_) -> Any:
    configs = robot.configurations
    if name in configs:
        return configs[name]
    from .robot import close_matches_message

    ck.add(path, close_matches_message("reference configuration", name, configs))
    return None


def _initial_q(ck: _Checker, sc: Scenario) -> np.ndarray:
    robot = sc.robot
    q = robot.q0
    if "configuration" in sc.initial:
        ref = _reference_configuration(
            ck, robot, sc.initial["configuration"], ("initial", "configuration")
        )
        if ref is not None:
            q = np.array(ref, dtype=np.float64)
    if "joints" in sc.initial:
        q = _set_joints(
            ck, robot, q, sc.initial["joints"], sc.initial.get("unit", "rad"), ("initial", "joints")
        )
    return q


def _build_tasks(ck: _Checker, sc: Scenario, q0: np.ndarray) -> dict[str, Any]:
    """Create every task at ``q0``; problems are recorded against the task's fields."""
    import pinocchio as pin

    from .exceptions import UnknownNameError
    from .linear_task import LinearTask
    from .tasks import ComTask, FrameTask, JointTask, PostureTask, RelativeFrameTask
    from .tasks.frame import offset_placement

    robot = sc.robot
    data = None
    if robot is not None:
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q0)

    def frame_id(spec: TaskSpec, key: str) -> int | None:
        try:
            return robot.frame_id(spec.params[key])
        except UnknownNameError as exc:
            ck.add(("tasks", spec.name, key), str(exc))
            return None

    def pose(current: Any, target: tuple | None) -> Any:
        if target is None:
            return pin.SE3(current)
        if target[0] == "absolute":
            _, pos, rot = target
            return pin.SE3(
                current.rotation if rot is None else rot,
                current.translation if pos is None else pos,
            )
        _, trans, rot, frame = target
        return offset_placement(current, pin.SE3(np.eye(3) if rot is None else rot, trans), frame)

    out: dict[str, Any] = {}
    for spec in sc.tasks.values():
        p = spec.params
        path: Path_ = ("tasks", spec.name)
        common = {k: p[k] for k in ("gain", "damping") if k in p}
        try:
            if spec.type == "linear":
                J, ref = p["J"], p["ref"]
                if J.shape[1] != sc.nv:
                    ck.add(
                        path + ("J",), f"expected rows of nv = {sc.nv} numbers, got {J.shape[1]}"
                    )
                    continue
                task = LinearTask(spec.name, J, ref)
                if "damping" in p:
                    task.damping = p["damping"]
            elif spec.type == "frame":
                fid = frame_id(spec, "frame")
                if fid is None:
                    continue
                target = pose(data.oMf[fid], p.get("target"))
                task = FrameTask(
                    spec.name,
                    robot,
                    fid,
                    target,
                    error=p.get("error", "log6"),
                    mask=p.get("mask"),
                    **common,
                )
            elif spec.type == "relative_frame":
                fa, fb = frame_id(spec, "frame"), frame_id(spec, "reference_frame")
                if fa is None or fb is None:
                    continue
                if fa == fb:
                    ck.add(path + ("reference_frame",), "expected a frame other than 'frame'")
                    continue
                current = data.oMf[fb].actInv(data.oMf[fa])
                task = RelativeFrameTask(
                    spec.name,
                    robot,
                    fa,
                    fb,
                    pose(current, p.get("target")),
                    mask=p.get("mask"),
                    **common,
                )
            elif spec.type == "com":
                com = np.array(pin.centerOfMass(robot.model, robot.model.createData(), q0))
                target = p.get("target")
                if target is not None:
                    com = target[1] if target[0] == "absolute" else com + target[1]
                task = ComTask(spec.name, robot, com, mask=p.get("mask"), **common)
            elif spec.type == "posture":
                base = q0
                if "configuration" in p:
                    base = _reference_configuration(
                        ck, robot, p["configuration"], path + ("configuration",)
                    )
                    if base is None:
                        continue
                before = len(ck.problems)
                target = _set_joints(
                    ck,
                    robot,
                    np.asarray(base),
                    p.get("joints", {}),
                    p.get("unit", "rad"),
                    path + ("joints",),
                )
                if len(ck.problems) > before:
                    continue
                task = PostureTask(spec.name, robot, target, **common)
            else:  # joint
                joints = p["joints"]
                before = len(ck.problems)
                if isinstance(joints, list):
                    names = joints
                    for i, n in enumerate(names):
                        try:
                            robot.joint_id(n)
                        except UnknownNameError as exc:
                            ck.add(path + ("joints", i), str(exc))
                    target_q = q0
                else:
                    names = list(joints)
                    target_q = _set_joints(
                        ck, robot, q0, joints, p.get("unit", "rad"), path + ("joints",)
                    )
                if len(ck.problems) > before:
                    continue
                cols = np.concatenate(
                    [
                        np.arange(
                            robot.model.joints[robot.joint_id(n)].idx_q,
                            robot.model.joints[robot.joint_id(n)].idx_q
                            + robot.model.joints[robot.joint_id(n)].nq,
                        )
                        for n in names
                    ]
                )
                task = JointTask(spec.name, robot, names, target_q[cols], **common)
        except InvalidInputError as exc:
            text = str(exc)
            key = "mask" if "mask" in text and "mask" in p else None
            ck.add(path + ((key,) if key else ()), text)
            continue
        out[spec.name] = task
    return out


def _check_initial(ck: _Checker, value: Any, robot_free: bool, nv: int | None) -> dict[str, Any]:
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
    if "configuration" in value:
        out["configuration"] = ck.string(
            value["configuration"], path + ("configuration",), what="a reference configuration name"
        )
    if "unit" in value:
        out["unit"] = ck.string(value["unit"], path + ("unit",), ("rad", "deg"))
    if "joints" in value:
        out["joints"] = _joint_values(ck, value["joints"], path + ("joints",), False)
    return {k: v for k, v in out.items() if v is not None}


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and check a scenario file (nothing is run and nothing is written).

    The robot is loaded (to check frame and joint names) and every task is built once at
    the initial configuration; the timeline is replayed on the requested priority order.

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
    data, marks = _read_yaml(file, label)
    ck = _Checker(label, marks)
    if not isinstance(data, Mapping):
        ck.add(
            (),
            f"expected a mapping of sections (robot, rate, duration, stack, tasks, "
            f"timeline) at the top of the file, got {_describe(data)}",
        )
        raise _scenario_error(ck.problems)
    ck.keys(data, (), ("duration", "tasks", "timeline"), _TOP_KEYS, "at the top level")

    title = file.stem
    if "title" in data:
        title = ck.string(data["title"], ("title",), what="a title") or title
    description = ""
    if "description" in data:
        description = ck.string(data["description"], ("description",), what="text") or ""

    robot_free = "robot" not in data
    robot_spec = None
    nv: int | None = None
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
        robot_spec = _check_robot_spec(ck, data["robot"], file.resolve().parent)
        if "nv" in data:
            ck.add(
                ("nv",),
                "'nv' is for robot-free scenarios; with 'robot' it is the robot's (remove it)",
            )
        if "variables" in data:
            ck.add(("variables",), "'variables' is for robot-free scenarios (remove it)")
    variables: list[str] = []
    if robot_free and nv is not None:
        if "variables" in data:
            raw = data["variables"]
            if (
                not isinstance(raw, list)
                or len(raw) != nv
                or not all(isinstance(v, str) and v for v in raw)
            ):
                ck.add(
                    ("variables",),
                    f"expected a list of {nv} names (one per variable), got {_describe(raw)}",
                )
            elif len(set(raw)) != nv:
                ck.add(("variables",), "expected distinct names")
            else:
                variables = list(raw)

    rate = 500.0
    if "rate" in data:
        rate = ck.number(data["rate"], ("rate",), positive=True, unit="Hz", what="a rate") or rate
    duration = None
    if "duration" in data:
        duration = ck.number(
            data["duration"], ("duration",), positive=True, unit="s", what="a duration"
        )
    stack = dict(STACK_DEFAULTS)
    if "stack" in data:
        stack.update(_check_stack(ck, data["stack"], ("stack",)))

    tasks: dict[str, TaskSpec] = {}
    if "tasks" in data:
        raw_tasks = data["tasks"]
        if isinstance(raw_tasks, list):
            ck.add(
                ("tasks",),
                "expected a mapping of tasks by name, got a list: write "
                "'tasks:' then one 'NAME: {type: ..., ...}' per line, without '- '",
            )
        elif ck.mapping(raw_tasks, ("tasks",), "the tasks {name: {type: ..., ...}}"):
            if not raw_tasks:
                ck.add(("tasks",), "expected at least one task")
            for name, spec in raw_tasks.items():
                checked = _check_task(ck, name, spec, robot_free)
                if checked is not None:
                    tasks[name] = checked
    if robot_free and nv is not None:
        # Checked before anything of size nv is allocated: J bounds nv by the file's content.
        for spec in tasks.values():
            J = spec.params.get("J")
            if J is not None and J.shape[1] != nv:
                ck.add(
                    ("tasks", spec.name, "J"),
                    f"expected rows of nv = {nv} numbers, got {J.shape[1]}",
                )
    timeline: list[TimelineEntry] = []
    if "timeline" in data:
        timeline = _check_timeline(ck, data["timeline"], duration)
        if isinstance(data["timeline"], list) and not data["timeline"]:
            ck.add(("timeline",), "expected at least one operation")
        names = list(data["tasks"]) if isinstance(data.get("tasks"), Mapping) else list(tasks)
        if isinstance(data.get("tasks"), Mapping):  # else the names are unknown, not wrong
            _simulate_order(ck, timeline, names)
        used = {e.task for e in timeline} | {e.other for e in timeline}
        for name in tasks:
            if name not in used:
                ck.warn(("tasks", name), f"task {name!r} is never pushed or inserted")
    initial: dict[str, Any] = {}
    if "initial" in data:
        initial = _check_initial(ck, data["initial"], robot_free, nv)
    report: dict[str, Any] = {}
    if "report" in data and ck.mapping(data["report"], ("report",), "the report settings"):
        ck.keys(data["report"], ("report",), (), _REPORT_KEYS, "in 'report'")
        for key in _REPORT_KEYS:
            if key in data["report"]:
                report[key] = ck.string(data["report"][key], ("report", key), what="a name")
        task = report.get("velocity_task")
        if task is not None and isinstance(data.get("tasks"), Mapping) and task not in tasks:
            ck.add(("report", "velocity_task"), f"unknown task {task!r}{_suggest(task, tasks)}")
    if ck.problems:
        raise _scenario_error(ck.problems)

    if robot_free and not variables:
        variables = [f"v{i}" for i in range(int(nv))]  # nv is bounded by J now
    # Second pass: everything that needs the robot model.
    robot = _load_robot(ck, robot_spec) if robot_spec is not None else None
    if ck.problems:
        raise _scenario_error(ck.problems)
    if robot is not None:
        nv = robot.nv
        variables = list(robot.joint_names)
        joint = report.get("joint")
        if joint is not None and joint not in robot.joint_names:
            from .robot import close_matches_message

            ck.add(("report", "joint"), close_matches_message("joint", joint, robot.joint_names))
    elif report.get("joint") is not None and report["joint"] not in variables:
        ck.add(
            ("report", "joint"),
            f"unknown variable {report['joint']!r}"
            f"{_suggest(report['joint'], variables)}; the variables are: " + ", ".join(variables),
        )
    sc = Scenario(
        path=file,
        title=title,
        description=description,
        robot_spec=robot_spec,
        robot=robot,
        nv=int(nv),
        variables=variables,
        rate=float(rate),
        duration=float(duration),
        stack=stack,
        tasks=tasks,
        timeline=timeline,
        initial=initial,
        report=report,
        warnings=ck.warnings,
        _marks=marks,
        _label=label,
    )
    q0 = _initial_q(ck, sc) if robot is not None else sc.initial_configuration()
    built = _build_tasks(ck, sc, q0)
    if not ck.problems:
        _check_with_stack(ck, sc, built)
    if not ck.problems:
        nq = robot.nq if robot is not None else sc.nv
        sc._record_width = (nq, sc.nv, tuple(int(t.dim) for t in built.values()))
        _check_steps(ck, sc.rate, sc.duration, sc._record_width, ("duration",))
    if not ck.problems:
        unfinished = unfinished_transitions(sc)
        if unfinished is not None:
            ck.warn(("timeline", unfinished[0]), unfinished[1])
    if ck.problems:
        raise _scenario_error(ck.problems)
    return sc


# The completion check steps a stand-in stack at most this many times.
_COMPLETION_STEPS = 5000


def unfinished_transitions(
    sc: Scenario,
    rate: float | None = None,
    duration: float | None = None,
    settings: Mapping[str, Any] | None = None,
) -> tuple[int, str] | None:
    """Whether the stack may still be changing when the run ends.

    The timeline is replayed on a stand-in stack (one variable, 1-row tasks, the file's
    mode, profile, strategy and method) stepped over the run, with compatible swaps *not*
    skipped: the elementary transitions are those of the worst case, so a run that
    passes this check finishes its transitions. The stand-in's step is ``1 / rate`` up to
    :data:`_COMPLETION_STEPS` steps (coarser for longer runs).

    Returns:
        ``None`` if every transition ends before the run does; else the index of the
        timeline operation whose transitions are still under way, and a message.
    """
    cfg = dict(sc.stack if settings is None else settings)
    rate = sc.rate if rate is None else float(rate)
    length = sc.duration if duration is None else float(duration)
    if cfg["mode"] == _core.Mode.CLASSIC or not sc.timeline:
        return None
    stack = _core.Stack(
        1,
        duration=cfg["transition"],
        profile=cfg["profile"],
        mode=cfg["mode"],
        strategy=cfg["strategy"],
        method=cfg["method"],
        skip_compatible=False,
        max_events=16,
    )
    dummies = {n: _core.LinearTask(n, np.ones((1, 1)), np.ones(1)) for n in sc.tasks}
    dt = max(1.0 / rate, length / _COMPLETION_STEPS)
    entries = [e for e in sc.timeline if e.t < length - _TIME_TOLERANCE]
    i = 0
    culprit = None  # the first operation applied since the stack was last at rest
    n = max(1, int(math.ceil(length / dt - 1e-9)))
    for k in range(n):
        t = k * dt
        if not stack.busy:
            culprit = None
        while i < len(entries) and entries[i].t <= t + _TIME_TOLERANCE:
            e = entries[i]
            try:
                _apply_entry(stack, e, dummies)
            except (InvalidInputError, KeyError):
                return None  # reported by the checks
            if culprit is None:
                culprit = e
            i += 1
        stack.step(min(dt, length - t))
    if not stack.busy or culprit is None:
        return None
    states = ", ".join(
        f"{a.name} {a.state.value}" for a in stack.active if a.state != _core.EntryState.ACTIVE
    )
    message = (
        f"the transitions requested from t = {culprit.t:g} s may not finish before the run "
        f"ends at t = {length:g} s (still under way then: {states}); the final stack may "
        "differ from the one asked: leave more time after the operation, or shorten the "
        "transitions ('duration' of the operation, or stack.transition)"
    )
    return culprit.index, message


def _apply_entry(stack: Any, e: Any, tasks: Mapping[str, Any]) -> None:
    """Apply one timeline entry to a stack (tasks by name for push and insert)."""
    kw = {} if e.duration is None else {"duration": e.duration}
    if e.op == "push":
        stack.push(tasks[e.task], **kw)
    elif e.op == "insert":
        stack.insert(tasks[e.task], e.level, **kw)
    elif e.op == "remove":
        stack.remove(e.task, **kw)
    elif e.op == "swap":
        stack.swap(e.task, e.other, **kw)
    elif e.op == "move":
        stack.move(e.task, e.level, **kw)
    else:
        stack.clear(**kw)


def _check_with_stack(ck: _Checker, sc: Scenario, tasks: Mapping[str, Any]) -> None:
    """Replay the timeline on a real (empty, never stepped) stack: the core's own checks."""
    stack = _core.Stack(sc.nv, duration=sc.stack["transition"])
    dummies = {
        n: _core.LinearTask(n, np.zeros((t.dim, sc.nv)), np.zeros(t.dim)) for n, t in tasks.items()
    }
    for e in sc.timeline:
        try:
            _apply_entry(stack, e, dummies)
        except (InvalidInputError, KeyError) as exc:
            ck.add(("timeline", e.index), f"the stack refuses this operation: {exc}")
            return


# ---------------------------------------------------------------------- running


def run_scenario(
    scenario: Scenario,
    mode: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    rate: float | None = None,
    duration: float | None = None,
    label: str | None = None,
    **overrides: Any,
) -> Any:
    """Run a scenario with :func:`smoothstack.runner.run_schedule`.

    A robot-free scenario runs on a stand-in robot whose configuration is ``q ∈ R^nv``
    integrated as ``q + q̇·dt``; its linear tasks record as error the residual
    ``J q̇ − ė*``.

    Args:
        scenario: A scenario from :func:`load_scenario`.
        mode: ``"smooth"`` or ``"classic"``; ``None`` keeps the file's.
        progress: Called as ``progress(k, N)`` after each step.
        rate: Control rate [Hz] replacing the file's.
        duration: Run length [s] replacing the file's; operations at or after it are
            left out (and listed in ``run.meta["skipped_operations"]``).
        label: Stored as ``run.meta["label"]``; defaults to the mode.
        **overrides: Stack settings (see :meth:`Scenario.build`).

    Returns:
        The :class:`smoothstack.runner.Run`; ``meta`` holds the mode, the settings, the
        scenario and, for example-robot-data robots, ``robot`` (used by the replay and the
        tracking simulation).

    Raises:
        ScenarioError: Invalid overrides.
    """
    rate_hz, length = scenario.run_length(rate, duration)
    robot, stack, tasks, ops, q0 = scenario.build(mode, **overrides)
    settings = scenario.settings(mode, **overrides)
    kept = [op for op in ops if op.time < length - _TIME_TOLERANCE]
    skipped = [op.as_dict() for op in ops if op.time >= length - _TIME_TOLERANCE]

    record: dict[str, Any] = dict(tasks)
    for name, task in tasks.items():
        if isinstance(task, _core.LinearTask):
            record[name] = _LinearRecord(task, stack)
    # Linear tasks are pushed as the core objects themselves, recorded through _LinearRecord.
    schedule = []
    for op in kept:
        if op.op in ("push", "insert") and isinstance(tasks.get(op.task), _core.LinearTask):
            op = Operation(
                op.time, op.op, task=tasks[op.task], level=op.level, duration=op.duration
            )
        schedule.append(op)
    runner_robot = robot if robot is not None else _PointRobot(scenario.nv, scenario.variables, q0)
    meta: dict[str, Any] = {
        "mode": settings["mode"],
        "label": label or settings["mode"],
        "scenario": str(scenario.path),
        "title": scenario.title,
        "settings": settings,
        "skipped_operations": skipped,
    }
    if robot is None:
        meta["velocity_unit"] = "units of q per s"
    else:
        kinds = [robot.model.joints[robot.joint_id(n)].shortname() for n in robot.joint_names]
        prismatic = any(k.startswith("JointModelP") for k in kinds)
        meta["velocity_unit"] = "rad/s, m/s" if prismatic else "rad/s"
    if scenario.robot_spec is not None and scenario.robot_spec.example:
        meta["robot"] = scenario.robot_spec.example
    elif scenario.robot_spec is not None:
        meta["urdf"] = scenario.robot_spec.urdf
    for key, meta_key in (("joint", "chest_joint"), ("velocity_task", "velocity_task")):
        if scenario.report.get(key):
            meta[meta_key] = scenario.report[key]
    run = run_schedule(
        runner_robot,
        stack,
        record,
        schedule,
        rate=rate_hz,
        duration=length,
        q0=q0,
        progress=progress,
        meta=meta,
    )
    run = annotate_outcome(run, stack)
    if stack.busy:
        run.meta["unfinished"] = [
            {"task": e.name, "state": e.state.value}
            for e in stack.active
            if e.state != _core.EntryState.ACTIVE
        ]
    return run
