"""The extension's own types: enums for kinds and states, defaults defined once, docstrings."""

from __future__ import annotations

import enum
import json
import re

import numpy as np
import pytest

import smoothstack as ss
from smoothstack import _core
from smoothstack.scenario import STACK_DEFAULTS
from smoothstack.stack import DEFAULTS, MODES, OPERATIONS

ENUMS = [
    _core.Profile,
    _core.Mode,
    _core.Strategy,
    _core.Method,
    _core.EntryState,
    _core.TransitionKind,
    _core.Operation,
    _core.EventKind,
]


@pytest.mark.parametrize("kind", ENUMS, ids=lambda e: e.__name__)
def test_enums_are_string_enums_named_as_in_files(kind):
    assert issubclass(kind, enum.Enum) and issubclass(kind, str)
    for member in kind:
        # The value is the name written in files; str() and f-strings give it too.
        assert member.name == member.value.upper()
        assert str(member) == f"{member}" == member.value == member
        assert kind(member.value) is member


def test_stack_reports_enums():
    stack = ss.Stack(2, duration=0.1)
    for name, ref in (("a", 1.0), ("b", -1.0)):  # conflicting: the swap is a blend
        stack.push(ss.LinearTask(name, np.eye(2)[:1], np.array([ref])))
    for _ in range(3):
        stack.step(0.05)
    stack.swap("a", "b")
    stack.step(0.05)
    entries = stack.active
    assert all(type(e.state) is _core.EntryState for e in entries)
    assert {e.name: e.state for e in entries} == {
        "a": _core.EntryState.SWAPPING,
        "b": _core.EntryState.SWAPPING,
    }
    assert [type(t.kind) for t in stack.transitions] == [_core.TransitionKind]
    assert stack.transitions[0].kind is _core.TransitionKind.SWAP
    kinds = [e.kind for e in stack.events]
    assert all(type(k) is _core.EventKind for k in kinds)
    assert _core.EventKind.SWAP_STARTED in kinds and _core.EventKind.REQUESTED in kinds
    assert not hasattr(entries[0], "alpha")  # one name for the weight


def test_settings_accept_enums_or_names_and_report_enums():
    by_name = ss.Stack(2, mode="classic", profile="quintic", strategy="direct", method="blend")
    by_enum = ss.Stack(
        2,
        mode=_core.Mode.CLASSIC,
        profile=_core.Profile.QUINTIC,
        strategy=_core.Strategy.DIRECT,
        method=_core.Method.BLEND,
    )
    for stack in (by_name, by_enum):
        assert stack.mode is _core.Mode.CLASSIC and stack.profile is _core.Profile.QUINTIC
        assert stack.strategy is _core.Strategy.DIRECT and stack.method is _core.Method.BLEND
    assert "mode='classic'" in repr(by_name)
    with pytest.raises(ss.InvalidInputError, match="unknown profile 'cubic'"):
        _core.Stack(2, profile="cubic")
    assert _core.profile_value("linear", 0.25) == _core.profile_value(_core.Profile.LINEAR, 0.25)


def test_defaults_come_from_the_cpp_options():
    options = _core.StackOptions()
    names = [
        "duration",
        "profile",
        "mode",
        "damping",
        "strategy",
        "method",
        "skip_compatible",
        "compatibility_tolerance",
        "rank_threshold",
        "max_events",
        "joint_limits",
        "limit_margin",
        "limit_gain",
        "limit_acceleration",
        "null_space_fade",
    ]
    python = _defaults(ss.Stack.__init__)
    core = _core.Stack(3).options
    for name in names:
        expected = getattr(options, name)
        assert python[name] == expected, name
        assert getattr(DEFAULTS, name) == expected and getattr(core, name) == expected, name
    # The scenario schema: the same names and values, as plain data.
    file_names = [n for n in names if n != "max_events"]
    for name in file_names:
        value = STACK_DEFAULTS[name]
        assert value == getattr(options, name) and type(value) in (str, float, bool), name
    assert set(STACK_DEFAULTS) == set(file_names)


def _defaults(fn):
    """The default values of a bound function, by name (from nanobind's signature)."""
    signature, _, values = fn.__nb_signature__[0]
    return {name: values[int(i)] for name, i in re.findall(r"(\w+): [^,]*? = \\(\d+)", signature)}


def test_solver_defaults_come_from_the_cpp_options():
    from smoothstack.stack import SOLVER_DEFAULTS

    options = _core.SolverOptions()
    assert SOLVER_DEFAULTS.damping == options.damping == DEFAULTS.damping
    assert SOLVER_DEFAULTS.rank_threshold == options.rank_threshold == DEFAULTS.rank_threshold
    for fn in (ss.HierarchicalSolver, ss.solve):
        params = _defaults(fn.__init__ if isinstance(fn, type) else fn)
        assert params["rank_threshold"] == options.rank_threshold
        assert params["damping"] == options.damping


def test_names_defined_once():
    assert MODES == tuple(m.value for m in _core.Mode) == ("smooth", "classic")
    assert OPERATIONS == ("push", "insert", "remove", "swap", "move", "clear", "replace")
    from smoothstack import runner, scenario

    assert runner.OPERATIONS is OPERATIONS and scenario.OPERATIONS is OPERATIONS
    assert scenario.MODES is MODES
    assert scenario.schema.TIME_TOLERANCE is runner.TIME_TOLERANCE
    assert scenario.validation.TIME_TOLERANCE is runner.TIME_TOLERANCE
    assert runner.STATES == ("absent", *(s.value for s in _core.EntryState))


class _Point:
    """A robot-free configuration space R^n for the runner."""

    def __init__(self, n):
        self.nq = self.nv = n
        self.q0 = np.zeros(n)

    def update(self, q):
        pass

    def integrate(self, q, v, dt=1.0):
        return q + v * dt


def test_saved_runs_hold_plain_strings(tmp_path):
    from smoothstack.runner import STATES, Operation, Run, run_schedule

    stack = ss.Stack(2, duration=0.1)
    tasks = {n: ss.LinearTask(n, np.eye(2)[:1], np.array([r])) for n, r in (("a", 1), ("b", -1))}
    ops = [
        Operation(0.0, "push", "a"),
        Operation(0.0, "push", "b"),
        Operation(0.2, "swap", "a", other="b"),
    ]
    run = run_schedule(_Point(2), stack, tasks, ops, rate=20, duration=0.5)
    assert all(type(e["kind"]) is str for e in run.events)
    assert {"requested", "swap_started", "swap_finished"} <= {e["kind"] for e in run.events}
    swapping = STATES.index("swapping")
    assert (run.state["a"] == swapping).any() and run.alpha["a"].max() == 1.0
    path = tmp_path / "run.npz"
    run.save_npz(path)
    back = Run.load_npz(path)
    assert back.events == json.loads(json.dumps(run.events)) == run.events
    np.testing.assert_array_equal(back.state["a"], run.state["a"])


def _undocumented(module):
    """Names of the module's classes, functions, methods and properties without a docstring."""
    missing = []

    def documented(obj, name):
        text = (getattr(obj, "__doc__", None) or "").strip()
        # nanobind puts the signature(s) first; a docstring follows them.
        lines = [x for x in text.splitlines() if x.strip()]
        return any(not x.startswith((f"{name}(", "(self")) for x in lines)

    for name, obj in vars(module).items():
        if name.startswith("__"):
            continue
        if isinstance(obj, type):
            if not (obj.__doc__ or "").strip():
                missing.append(name)
            if issubclass(obj, enum.Enum):
                continue
            for attr, value in vars(obj).items():
                if attr.startswith("__") and attr not in ("__init__", "__repr__"):
                    continue
                if isinstance(value, property) or callable(value):
                    if not documented(value, attr):
                        missing.append(f"{name}.{attr}")
        elif callable(obj) and not documented(obj, name):
            missing.append(name)
    return missing


def test_every_binding_has_a_docstring():
    assert _undocumented(_core) == []
