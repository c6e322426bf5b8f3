"""Bad inputs to the torque-level API, one table: each raises its typed error, nothing changed.

The torque-level counterpart of test_bad_inputs.py: ``InverseDynamics`` (contacts, force
references, compute, torque), the tasks over x and their targets, and a ``Stack`` over x. Each
row is (description, the bad call, the state it must leave unchanged, the error class). The
state is snapshotted before and after: the dynamics' contacts, sizes, last state and matrices;
a task's rows, gains and target; the stack's order, clock, events and last x, and its next step
equal to a twin's that never saw the call.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import smoothstack as ss
from smoothstack import _core
from smoothstack.exceptions import (
    DuplicateTaskError,
    InvalidInputError,
    UnknownNameError,
    UnknownTaskError,
)

NAN, INF = math.nan, math.inf
DT = 1e-3
_SOLO: list = []


def solo():
    if not _SOLO:
        _SOLO.append(ss.Robot.from_example("solo12"))
    return _SOLO[0]


class Env:
    """Solo-12 on four point feet, its stack over x stepped once, and a twin."""

    def __init__(self):
        r = self.robot = solo()
        self.dyn = ss.InverseDynamics(r)
        for foot in ("FL", "FR", "HL", "HR"):
            self.dyn.add_contact(foot, f"{foot}_FOOT", ss.ContactType.POINT_3D)
        self.q, self.v = r.q0, np.zeros(r.nv)
        self.dyn.compute(self.q, self.v)
        self.stack, self.tasks = self.build()
        self.twin, _ = self.build()

    def build(self):
        d = self.dyn
        tasks = {
            "base": ss.FloatingBaseTask("base", d),
            **{f: ss.ContactTask(f, d, f) for f in ("FL", "FR", "HL", "HR")},
            "com": ss.ComAccelerationTask(
                "com", d, position=np.array([0.0, 0.0, 0.25]), kp=20.0, kd=9.0
            ),
            "foot": ss.FrameAccelerationTask(
                "foot", d, "HL_FOOT", ss.FrameAccelerationTarget(np.eye(4), kp=5.0, kd=4.0)
            ),
            "posture": ss.PostureAccelerationTask("posture", d, kp=10.0, kd=6.0),
            "forces": ss.ForceRegularisationTask("forces", d),
        }
        stack = _core.Stack(d.nx, duration=0.05, max_events=1000)
        for name in ("base", "FL", "FR", "HL", "HR", "com", "posture", "forces"):
            stack.push(tasks[name], 0.0)
        stack.step(DT)
        stack.insert(tasks["foot"], 6)  # a transition under way
        stack.step(DT)
        return stack, tasks


@pytest.fixture
def env() -> Env:
    return Env()


def dyn_state(e: Env) -> tuple:
    d = e.dyn
    out = (d.contacts, d.nf, d.nx, d.is_computed)
    if d.is_computed:
        out += (d.mass_matrix.tobytes(), d.level_zero_vector.tobytes())
    refs = tuple(d.contact(c).force_reference.tobytes() for c in d.contacts)
    return out + refs


def task_state(t: Any) -> tuple:
    out = [t.name, t.damping]
    for attr in ("kp", "kd", "position", "target", "mask"):
        if hasattr(t, attr):
            value = getattr(t, attr)
            if isinstance(value, ss.FrameAccelerationTarget):
                value = (value.placement.tobytes(), value.kp, value.kd)
            elif isinstance(value, np.ndarray):
                value = value.tobytes()
            out.append(value)
    return tuple(out)


def D(e: Env) -> tuple:
    return dyn_state(e)


def S(e: Env) -> tuple:
    s = e.stack
    return (
        s.order,
        s.time,
        len(s.events),
        [(t.kind, tuple(t.tasks), t.progress) for t in s.transitions],
    )


def T(name: str) -> Callable[[Env], tuple]:
    return lambda e: task_state(e.tasks[name])


def TG(e: Env) -> tuple:
    return (e.target.placement.tobytes(), e.target.kp, e.target.kd)


def bad_q(e: Env) -> np.ndarray:
    q = e.q.copy()
    q[3:7] *= 2.0  # the base's quaternion, not unit
    return q


ROWS = [
    # --- InverseDynamics: contacts ----------------------------------------------------------
    ("add_contact duplicate", lambda e: e.dyn.add_contact("FL", "FL_FOOT"), D, DuplicateTaskError),
    ("add_contact unknown frame", lambda e: e.dyn.add_contact("n", "nose"), D, UnknownNameError),
    ("add_contact empty name", lambda e: e.dyn.add_contact("", "FL_FOOT"), D, InvalidInputError),
    (
        "add_contact bad type",
        lambda e: e.dyn.add_contact("x", "FL_FOOT", "planar"),
        D,
        InvalidInputError,
    ),
    ("add_contact name not str", lambda e: e.dyn.add_contact(3, "FL_FOOT"), D, InvalidInputError),
    ("remove_contact unknown", lambda e: e.dyn.remove_contact("nose"), D, UnknownTaskError),
    ("contact unknown", lambda e: e.dyn.contact("nose"), D, UnknownTaskError),
    (
        "force reference wrong size",
        lambda e: e.dyn.set_force_reference("FL", np.zeros(6)),
        D,
        InvalidInputError,
    ),
    (
        "force reference NaN",
        lambda e: e.dyn.set_force_reference("FL", [0.0, NAN, 1.0]),
        D,
        InvalidInputError,
    ),
    (
        "force reference str",
        lambda e: e.dyn.set_force_reference("FL", "0 0 1"),
        D,
        InvalidInputError,
    ),
    (
        "force reference unknown contact",
        lambda e: e.dyn.set_force_reference("nose", np.zeros(3)),
        D,
        UnknownTaskError,
    ),
    # --- InverseDynamics: compute and torque -------------------------------------------------
    ("compute q not unit", lambda e: e.dyn.compute(bad_q(e), e.v), D, InvalidInputError),
    ("compute q short", lambda e: e.dyn.compute(e.q[:-1], e.v), D, InvalidInputError),
    ("compute q NaN", lambda e: e.dyn.compute(np.full_like(e.q, NAN), e.v), D, InvalidInputError),
    ("compute v Inf", lambda e: e.dyn.compute(e.q, np.full_like(e.v, INF)), D, InvalidInputError),
    ("compute v 2-D", lambda e: e.dyn.compute(e.q, e.v[None]), D, InvalidInputError),
    ("torque wrong size", lambda e: e.dyn.torque(np.zeros(3)), D, InvalidInputError),
    ("torque NaN", lambda e: e.dyn.torque(np.full(e.dyn.nx, NAN)), D, InvalidInputError),
    ("effort_excess size", lambda e: e.dyn.effort_excess(np.zeros(2)), D, InvalidInputError),
    # --- tasks over x ----------------------------------------------------------------------
    ("contact task unknown", lambda e: ss.ContactTask("c", e.dyn, "nose"), D, UnknownTaskError),
    ("zero force unknown", lambda e: ss.ZeroForceTask("c", e.dyn, "nose"), D, UnknownTaskError),
    ("task empty name", lambda e: ss.FloatingBaseTask("", e.dyn), D, InvalidInputError),
    ("task no dynamics", lambda e: ss.FloatingBaseTask("b", None), D, InvalidInputError),
    ("task robot not dyn", lambda e: ss.FloatingBaseTask("b", e.robot), D, InvalidInputError),
    (
        "frame task unknown frame",
        lambda e: ss.FrameAccelerationTask("f", e.dyn, "nose", ss.FrameAccelerationTarget()),
        D,
        UnknownNameError,
    ),
    (
        "frame task bad mask",
        lambda e: ss.FrameAccelerationTask(
            "f", e.dyn, "HL_FOOT", ss.FrameAccelerationTarget(), mask=[True] * 5
        ),
        D,
        InvalidInputError,
    ),
    (
        "frame task empty mask",
        lambda e: ss.FrameAccelerationTask(
            "f", e.dyn, "HL_FOOT", ss.FrameAccelerationTarget(), mask=[False] * 6
        ),
        D,
        InvalidInputError,
    ),
    (
        "relative same frames",
        lambda e: ss.RelativeFrameAccelerationTask(
            "r", e.dyn, "HL_FOOT", "HL_FOOT", ss.FrameAccelerationTarget()
        ),
        D,
        InvalidInputError,
    ),
    (
        "com negative kp",
        lambda e: ss.ComAccelerationTask("c", e.dyn, kp=-1.0),
        D,
        InvalidInputError,
    ),
    ("com bool kd", lambda e: ss.ComAccelerationTask("c", e.dyn, kd=True), D, InvalidInputError),
    (
        "com position size",
        lambda e: ss.ComAccelerationTask("c", e.dyn, position=np.zeros(2)),
        D,
        InvalidInputError,
    ),
    (
        "posture unknown joint",
        lambda e: ss.PostureAccelerationTask("p", e.dyn, joints=["elbow"]),
        D,
        UnknownNameError,
    ),
    (
        "posture target size",
        lambda e: ss.PostureAccelerationTask("p", e.dyn, target=np.zeros(3)),
        D,
        InvalidInputError,
    ),
    # --- task setters: the task keeps its gains and target -----------------------------------
    (
        "com set_gains NaN",
        lambda e: e.tasks["com"].set_gains(NAN, 1.0),
        T("com"),
        InvalidInputError,
    ),
    (
        "com set_gains negative",
        lambda e: e.tasks["com"].set_gains(1.0, -1.0),
        T("com"),
        InvalidInputError,
    ),
    (
        "com set_target Inf",
        lambda e: e.tasks["com"].set_target([0.0, INF, 0.0]),
        T("com"),
        InvalidInputError,
    ),
    (
        "com set_target velocity size",
        lambda e: e.tasks["com"].set_target(np.zeros(3), velocity=np.zeros(4)),
        T("com"),
        InvalidInputError,
    ),
    (
        "posture target not unit",
        lambda e: setattr(e.tasks["posture"], "target", bad_q(e)),
        T("posture"),
        InvalidInputError,
    ),
    (
        "posture set_gains str",
        lambda e: e.tasks["posture"].set_gains("1", 1.0),
        T("posture"),
        InvalidInputError,
    ),
    (
        "frame target not rigid",
        lambda e: setattr(
            e.tasks["foot"], "target", ss.FrameAccelerationTarget(np.diag([2.0, 1, 1, 1]))
        ),
        T("foot"),
        InvalidInputError,
    ),
    (
        "frame target not a target",
        lambda e: setattr(e.tasks["foot"], "target", np.eye(4)),
        T("foot"),
        (InvalidInputError, TypeError),
    ),
    (
        "task damping negative",
        lambda e: setattr(e.tasks["com"], "damping", -1.0),
        T("com"),
        InvalidInputError,
    ),
    # --- a target: its setters keep it unchanged ---------------------------------------------
    ("target kd NaN", lambda e: setattr(e.target, "kd", NAN), TG, InvalidInputError),
    ("target kp negative", lambda e: setattr(e.target, "kp", -2.0), TG, InvalidInputError),
    (
        "target placement shear",
        lambda e: setattr(e.target, "placement", np.diag([1.0, 1, 2, 1])),
        TG,
        InvalidInputError,
    ),
    (
        "target velocity size",
        lambda e: setattr(e.target, "velocity", np.zeros(3)),
        TG,
        InvalidInputError,
    ),
    # --- the stack over x --------------------------------------------------------------------
    (
        "push wrong columns",
        lambda e: e.stack.push(ss.LinearTask("w", np.ones((1, e.dyn.nx + 1)), np.ones(1))),
        S,
        InvalidInputError,
    ),
    ("push duplicate", lambda e: e.stack.push(e.tasks["com"]), S, DuplicateTaskError),
    (
        "replace unknown",
        lambda e: e.stack.replace("nose", ss.ZeroForceTask("z", e.dyn, "FL")),
        S,
        UnknownTaskError,
    ),
    (
        "replace by a present task",
        lambda e: e.stack.replace("FL", e.tasks["com"]),
        S,
        DuplicateTaskError,
    ),
    (
        "replace bad duration",
        lambda e: e.stack.replace("FL", ss.ZeroForceTask("z", e.dyn, "FL"), -1.0),
        S,
        InvalidInputError,
    ),
    (
        "insert level",
        lambda e: e.stack.insert(ss.FloatingBaseTask("b2", e.dyn), 99),
        S,
        InvalidInputError,
    ),
    ("step dt NaN", lambda e: e.stack.step(NAN), S, InvalidInputError),
]


DEFECTS: dict[str, str] = {}  # rows that fail for a known defect (none today)
PARAMS = [
    pytest.param(
        *r,
        id=r[0],
        marks=pytest.mark.xfail(strict=True, reason=DEFECTS[r[0]]) if r[0] in DEFECTS else (),
    )
    for r in ROWS
]


@pytest.mark.parametrize(("desc", "call", "snap", "err"), PARAMS)
def test_bad_torque_input_raises_typed_error_and_changes_nothing(env, desc, call, snap, err):
    env.target = ss.FrameAccelerationTarget(np.eye(4), kp=3.0, kd=2.0)
    before, dyn_before = snap(env), dyn_state(env)
    with pytest.raises(err):
        call(env)
    assert snap(env) == before
    assert dyn_state(env) == dyn_before
    # The stack goes on as its twin that never saw the call.
    np.testing.assert_array_equal(env.stack.step(DT), env.twin.step(DT))
    assert env.stack.order == env.twin.order
