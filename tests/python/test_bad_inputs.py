"""Bad inputs across the public API: each raises a typed error and changes nothing.

One table: (description, the bad call, the state it must leave unchanged, the error).
Every error must be an InvalidInputError (so also a ValueError) of the class given. The
state is snapshotted before and after the call: for a stack its requested order, clock,
last q̇, event log, transitions and active levels; for a task its J, ref and damping; for
a solver its last diagnostics; for a robot its configuration and revision. A stack is also
compared with a twin built the same way that never saw the bad call: both are stepped on
and must give the same q̇ and the same state (no request was queued behind the error).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from point_robot import point_robot

import smoothstack as ss
from smoothstack import _core, tasks
from smoothstack.exceptions import (
    DuplicateTaskError,
    InvalidInputError,
    UnknownNameError,
    UnknownTaskError,
)
from smoothstack.tasks import ComTask, FrameTask, JointTask, PostureTask, RelativeFrameTask

DT = 1e-3
I3 = np.eye(3)
NAN, INF = math.nan, math.inf
BIG = 2**70  # beyond 64 bits
ROBOT: ss.Robot | None = None


def robot() -> ss.Robot:
    global ROBOT
    if ROBOT is None:
        ROBOT = ss.Robot.from_example("ur5")
    return ROBOT


# ----------------------------------------------------------------------------- environment


def linear_stack() -> tuple[ss.Stack, dict[str, ss.LinearTask]]:
    """A stack in the middle of things: two tasks active, an activation and a swap under way."""
    tasks = {
        "a": ss.LinearTask("a", I3[:1], np.array([1.0])),
        "b": ss.LinearTask("b", I3[1:2], np.array([0.5])),
        "c": ss.LinearTask("c", I3[[0, 2]], np.array([2.0, -1.0])),
    }
    st = ss.Stack(3, duration=0.05, max_events=1000)
    st.push(tasks["a"], duration=0.0)
    st.push(tasks["b"], duration=0.0)
    st.step(DT)
    st.push(tasks["c"])
    st.swap("a", "b")
    for _ in range(3):
        st.step(DT)
    return st, tasks


def robot_stack() -> tuple[ss.Stack, FrameTask]:
    r = robot()
    tool = FrameTask("tool", r, "tool0", gain=2.0)
    st = ss.Stack(r.nv, duration=0.05)
    st.push(tool, duration=0.0)
    st.push(PostureTask("posture", r, gain=0.5))
    st.step(DT, r.q0)
    return st, tool


class Env:
    """What a row may break, built on first use (most rows need one or two of these)."""

    @functools.cached_property
    def _linear(self) -> tuple[ss.Stack, dict[str, ss.LinearTask]]:
        return linear_stack()

    @property
    def stack(self) -> ss.Stack:
        return self._linear[0]

    @property
    def tasks(self) -> dict[str, ss.LinearTask]:
        return self._linear[1]

    @functools.cached_property
    def twin(self) -> ss.Stack:
        return linear_stack()[0]

    @functools.cached_property
    def free(self) -> ss.LinearTask:
        """A task in no stack."""
        return ss.LinearTask("d", I3[2:], np.array([3.0]))

    @functools.cached_property
    def rstack(self) -> ss.Stack:
        return robot_stack()[0]

    @functools.cached_property
    def rtwin(self) -> ss.Stack:
        return robot_stack()[0]

    @property
    def robot(self) -> ss.Robot:
        return robot()

    @functools.cached_property
    def solver(self) -> ss.HierarchicalSolver:
        solver = ss.HierarchicalSolver(3, damping=1e-3)
        solver.solve([(I3[:2], [1.0, 2.0]), (I3[1:], [0.0, 1.0])])
        return solver


@pytest.fixture
def env() -> Env:
    return Env()


# ----------------------------------------------------------------------------- snapshots


def stack_state(st: ss.Stack) -> tuple:
    return (
        st.order,
        st.time,
        st.qdot.tolist(),
        st.busy,
        sorted(st.tasks),
        [(e.time, e.kind, e.task, e.other, e.level, e.duration) for e in st.events],
        [(t.kind, tuple(t.tasks), t.alpha, t.progress, t.reversed) for t in st.transitions],
        [(a.name, a.level, a.state, a.weight) for a in st.active],
    )


def task_state(t: Any) -> tuple:
    return (t.name, t.J.tolist(), t.ref.tolist(), t.damping)


def S(env: Env) -> tuple:
    """The linear stack (and, through it, its tasks)."""
    return stack_state(env.stack), [task_state(t) for t in env.tasks.values()]


def RS(env: Env) -> tuple:
    """The robot stack and the robot."""
    return stack_state(env.rstack), R(env)


def R(env: Env) -> tuple:
    r = env.robot
    return (None if r.q is None else r.q.tolist(), r.revision)


def H(env: Env) -> tuple:
    d = env.solver.diagnostics
    return env.solver.nv, [(x.rank, x.residual, x.nullspace_dim) for x in d]


def NONE(env: Env) -> None:
    """A constructor or a pure function: nothing to change (the typed error is the check)."""
    return None


# ----------------------------------------------------------------------------- the table


class Duck:
    """A task written in Python (the duck-typed contract), with fields to break."""

    def __init__(self, name: Any = "duck", dim: Any = 1, nv: int = 3) -> None:
        self.name, self.dim, self._nv = name, dim, nv
        self.robot = None

    def compute_jacobian(self, robot: Any) -> np.ndarray:
        return np.ones((1, self._nv))

    def compute_reference(self, robot: Any) -> np.ndarray:
        return np.ones(1)


def lt(name: Any = "x", J: Any = None, ref: Any = None) -> Callable[[Env], Any]:
    return lambda env: ss.LinearTask(
        name, I3[:1] if J is None else J, np.ones(1) if ref is None else ref
    )


def _set(obj_of: Callable[[Env], Any], attr: str, value: Any) -> Callable[[Env], None]:
    return lambda env: setattr(obj_of(env), attr, value)


def A(env: Env) -> ss.LinearTask:
    return env.tasks["a"]


ROWS: list[tuple[str, Callable[[Env], Any], Callable[[Env], Any], type]] = []


def row(desc: str, call: Callable[[Env], Any], snap: Callable[[Env], Any], err=InvalidInputError):
    ROWS.append((desc, call, snap, err))


# Stack constructor.
for value in (0, -3, 2.5, INF, -INF, NAN, "3", None, True, BIG, -BIG, 10**12, [3], 3 + 0j):
    row(f"Stack(nv={value!r})", lambda env, v=value: ss.Stack(v), NONE)
row("Stack(nv=MAX_VARIABLES + 1)", lambda env: ss.Stack(_core.MAX_VARIABLES + 1), NONE)
for kw, values in {
    "duration": (-0.1, NAN, INF, "0.3", None, True, [0.3]),
    "profile": ("cubic", 3, None),
    "mode": ("fast", None),
    "strategy": ("zigzag", 1),
    "method": ("magic", None),
    "damping": (-1.0, NAN, INF, "0.1"),
    "skip_compatible": ("yes", 1, None),
    "compatibility_tolerance": (-1e-6, NAN, "1e-6"),
    "rank_threshold": (-1.0, INF, "1e-10"),
    "max_events": (-1, 1.5, INF, NAN, "10", BIG, True),
}.items():
    for value in values:
        row(f"Stack({kw}={value!r})", lambda env, k=kw, v=value: ss.Stack(3, **{k: v}), NONE)

# Requests.
BAD_DURATIONS = (-0.1, NAN, INF, -INF, "0.1", b"0.1", True, [0.1], 1j)
for value in BAD_DURATIONS:
    row(f"push(duration={value!r})", lambda env, v=value: env.stack.push(env.free, v), S)
    row(f"insert(duration={value!r})", lambda env, v=value: env.stack.insert(env.free, 0, v), S)
    row(f"remove(duration={value!r})", lambda env, v=value: env.stack.remove("a", v), S)
    row(f"swap(duration={value!r})", lambda env, v=value: env.stack.swap("a", "c", v), S)
    row(f"move(duration={value!r})", lambda env, v=value: env.stack.move("a", 2, v), S)
    row(f"clear(duration={value!r})", lambda env, v=value: env.stack.clear(v), S)
for value in (3, "a", None, object(), I3):
    row(f"push(not a task: {type(value).__name__})", lambda env, v=value: env.stack.push(v), S)
row("push(duplicate name)", lambda env: env.stack.push(ss.LinearTask("a", I3[:1], [0.0])), S,
    DuplicateTaskError)  # fmt: skip
row("push(the same task again)", lambda env: env.stack.push(A(env)), S, DuplicateTaskError)
row("push(task of another nv)", lambda env: env.stack.push(ss.LinearTask("w", np.ones((1, 4)),
    [1.0])), S)  # fmt: skip
row("push(duck named None)", lambda env: env.stack.push(Duck(name=None)), S)
row("push(duck named '')", lambda env: env.stack.push(Duck(name="")), S)
row("push(duck named 3)", lambda env: env.stack.push(Duck(name=3)), S)
row("push(duck with dim '1')", lambda env: env.stack.push(Duck(dim="1")), S)
row("push(duck with dim inf)", lambda env: env.stack.push(Duck(dim=INF)), S)
row("push(duck with dim -1)", lambda env: env.stack.push(Duck(dim=-1)), S)
row("push(duck with dim 10**12)", lambda env: env.stack.push(Duck(dim=10**12)), S)
for value in (-1, 4, 1.5, INF, -INF, NAN, BIG, -BIG, "0", None, True):
    row(f"insert(level={value!r})", lambda env, v=value: env.stack.insert(env.free, v), S)
    row(f"move(level={value!r})", lambda env, v=value: env.stack.move("a", v), S)
row("insert(duplicate name)", lambda env: env.stack.insert(ss.LinearTask("b", I3[:1], [0.0]), 0),
    S, DuplicateTaskError)  # fmt: skip
for value in ("zz", "A", " a"):
    row(f"remove(unknown {value!r})", lambda env, v=value: env.stack.remove(v), S, UnknownTaskError)
    row(f"swap(unknown {value!r})", lambda env, v=value: env.stack.swap("a", v), S,
        UnknownTaskError)  # fmt: skip
    row(f"move(unknown {value!r})", lambda env, v=value: env.stack.move(v, 0), S, UnknownTaskError)
for value in (None, 3, "", b"a", ["a"]):
    row(f"remove(name={value!r})", lambda env, v=value: env.stack.remove(v), S)
    row(f"swap(a={value!r})", lambda env, v=value: env.stack.swap(v, "b"), S)
    row(f"move(name={value!r})", lambda env, v=value: env.stack.move(v, 0), S)
row("swap(a, a)", lambda env: env.stack.swap("a", "a"), S)

# step.
for value in (-DT, NAN, INF, -INF, "0.002", b"0.002", None, True, [DT], 1j, np.array([DT])):
    row(f"step(dt={value!r})", lambda env, v=value: env.stack.step(v), S)
for desc, q in {
    "wrong size": np.zeros(5),
    "2-D": np.zeros((1, 6)),
    "NaN": np.full(6, NAN),
    "Inf": np.r_[np.zeros(5), INF],
    "strings": ["0"] * 6,
    "bools": [False] * 6,
    "complex": np.zeros(6, complex),
    "None entries": [None] * 6,
    "a str": "000000",
}.items():
    row(f"robot stack step(q {desc})", lambda env, v=q: env.rstack.step(DT, v), RS)
    row(f"robot stack step_integrate(q {desc})",
        lambda env, v=q: env.rstack.step_integrate(DT, v, env.robot), RS)  # fmt: skip
for value in (-DT, NAN, INF, -INF, "0.002", None, True, [DT], 1j):
    row(f"robot stack step_integrate(dt={value!r})",
        lambda env, v=value: env.rstack.step_integrate(v, env.robot.q0, env.robot), RS)  # fmt: skip
for desc, value in {
    "None": None,
    "a str": "ur5",
    "a pinocchio.Model": "model",
    "another nv": "other",
}.items():

    def bad_robot(env, v=value):
        if v == "model":
            v = env.robot.model
        elif v == "other":
            v = point_robot()
        return env.rstack.step_integrate(DT, env.robot.q0, v)

    row(f"robot stack step_integrate(robot {desc})", bad_robot, RS)
# out=: the caller's arrays (qdot (nv,), q_next (nq,)), checked before the step.
for desc, make in {
    "a list": lambda env: [np.empty(6), np.empty(6)],
    "one array": lambda env: (np.empty(6),),
    "wrong qdot size": lambda env: (np.empty(5), np.empty(6)),
    "wrong q size": lambda env: (np.empty(6), np.empty(7)),
    "float32": lambda env: (np.empty(6, np.float32), np.empty(6)),
    "read-only": lambda env: (np.empty(6), np.frombuffer(bytes(48))),
    "not contiguous": lambda env: (np.empty(12)[::2], np.empty(6)),
    "qdot is q_next": lambda env: (lambda a: (a, a))(np.empty(6)),
    "qdot is q": lambda env: (env.qin, np.empty(6)),
}.items():

    def bad_out(env, make=make):
        env.qin = env.robot.q0.copy()
        return env.rstack.step_integrate(DT, env.qin, env.robot, out=make(env))

    row(f"robot stack step_integrate(out {desc})", bad_out, RS)

# LinearTask.
for value in (None, "", 3, b"x", ["x"]):
    row(f"LinearTask(name={value!r})", lt(name=value), NONE)
for desc, J in {
    "1-D": np.ones(3),
    "3-D": np.ones((1, 1, 3)),
    "strings": [["1", "0", "0"]],
    "bools": [[True, False, False]],
    "complex": np.ones((1, 3), complex),
    "NaN": [[NAN, 0, 0]],
    "Inf": [[INF, 0, 0]],
    "objects": np.array([[1, None, 0]], dtype=object),
    "ragged": [[1, 0], [0, 1, 0]],
    "a str": "J",
    "too wide": np.zeros((1, _core.MAX_VARIABLES + 1)),
    "zero columns": np.zeros((1, 0)),
}.items():
    row(f"LinearTask(J {desc})", lt(J=J), NONE)
row("LinearTask(too many rows)", lt(J=np.zeros((_core.MAX_TASK_ROWS + 1, 2)),
    ref=np.zeros(_core.MAX_TASK_ROWS + 1)), NONE)  # fmt: skip
for desc, ref in {
    "too long": np.ones(2),
    "2-D": np.ones((1, 1)),
    "NaN": [NAN],
    "str": ["1"],
}.items():
    row(f"LinearTask(ref {desc})", lt(ref=ref), NONE)
for value in ("abc", "0.1", -1.0, NAN, INF, True, [0.1], 1j):
    row(f"LinearTask.damping = {value!r}", _set(A, "damping", value), S)
for desc, J in {
    "wrong shape": np.ones((2, 3)),
    "NaN": [[NAN, 0, 0]],
    "str": [["1", "0", "0"]],
}.items():
    row(f"LinearTask.J = {desc}", _set(A, "J", J), S)
    row(f"LinearTask.set(J {desc}, good ref)", lambda env, v=J: A(env).set(v, [2.0]), S)
for desc, ref in {"too long": [1.0, 2.0], "Inf": [INF], "str": ["1"], "a str": "1"}.items():
    row(f"LinearTask.ref = {desc}", _set(A, "ref", ref), S)
    row(f"LinearTask.set(good J, ref {desc})", lambda env, v=ref: A(env).set(I3[1:2], v), S)

# Solvers.
GOOD = [(I3[:2], [1.0, 2.0]), (I3[1:], [0.0, 1.0])]
for desc, levels in {
    "a number": 3,
    "a str": "ab",
    "an array": np.ones((2, 3)),
    "not pairs": [I3],
    "triples": [(I3, np.ones(3), 1.0)],
    "J 1-D": [(np.ones(3), [1.0])],
    "ref too long": [(I3[:1], [1.0, 2.0])],
    "NaN in J": [(np.array([[NAN, 0, 0]]), [1.0])],
    "Inf in ref": [(I3[:1], [INF])],
    "strings in J": [([["1", "0", "0"]], [1.0])],
    "complex ref": [(I3[:1], [1j])],
    "two nv": [(I3[:1], [1.0]), (np.ones((1, 4)), [1.0])],
    "too many rows": [(np.zeros((_core.MAX_TASK_ROWS + 1, 3)), np.zeros(_core.MAX_TASK_ROWS + 1))],
}.items():
    row(f"solve(levels {desc})", lambda env, v=levels: ss.solve(v), NONE)
    row(f"HierarchicalSolver.solve(levels {desc})", lambda env, v=levels: env.solver.solve(v), H)
    if desc not in ("two nv",):
        row(f"solve_weighted(levels {desc})", lambda env, v=levels: ss.solve_weighted(v, 0.1), NONE)
for value in (-1.0, NAN, INF, "0.1", [0.1], [0.1, -1.0], [0.1, "0.1"], True, [[0.1, 0.1]]):
    row(f"solve(damping={value!r})", lambda env, v=value: ss.solve(GOOD, damping=v), NONE)
    row(f"HierarchicalSolver.solve(damping={value!r})",
        lambda env, v=value: env.solver.solve(GOOD, damping=v), H)  # fmt: skip
for desc, W in {
    "not SPD": -np.eye(3),
    "wrong shape": np.eye(2),
    "NaN": np.full((3, 3), NAN),
    "not symmetric": np.triu(np.ones((3, 3))) + np.eye(3),
    "strings": [["1", "0", "0"]] * 3,
}.items():
    row(f"solve(weight {desc})", lambda env, v=W: ss.solve(GOOD, weight=v), NONE)
    row(f"HierarchicalSolver(weight {desc})", lambda env, v=W: ss.HierarchicalSolver(3, weight=v),
        NONE)  # fmt: skip
for value in (-1.0, NAN, INF, "1e-10", True):
    row(f"solve(rank_threshold={value!r})", lambda env, v=value: ss.solve(GOOD, rank_threshold=v),
        NONE)  # fmt: skip
for value in (0, 4, INF, NAN, "3", 2.5, BIG, 10**12, True):
    row(f"solve(nv={value!r})", lambda env, v=value: ss.solve(GOOD, nv=v), NONE)
for value in (0, -1, INF, "3", 2.5, BIG, 10**12, None, True):
    row(f"HierarchicalSolver(nv={value!r})", lambda env, v=value: ss.HierarchicalSolver(v), NONE)
for value in (-1.0, NAN, "0.1"):
    row(f"HierarchicalSolver(damping={value!r})",
        lambda env, v=value: ss.HierarchicalSolver(3, damping=v), NONE)  # fmt: skip
for value in (0.0, -0.1, NAN, INF, "0.1", None, True):
    row(f"solve_weighted(epsilon={value!r})", lambda env, v=value: ss.solve_weighted(GOOD, v), NONE)
for value in ([1.0], [1.0, -1.0], [1.0, NAN], [1.0, INF], ["1", "1"], [True, True], "11", None):
    row(f"solve_activation(activation={value!r})",
        lambda env, v=value: ss.solve_activation(GOOD, v), NONE)  # fmt: skip
for value in (-1.0, NAN, "0.1", True):
    row(f"solve_activation(damping={value!r})",
        lambda env, v=value: ss.solve_activation(GOOD, [1.0, 1.0], damping=v), NONE)  # fmt: skip

# Robot.
BAD_Q = {
    "wrong size": np.zeros(5),
    "2-D": np.zeros((6, 1)),
    "NaN": np.full(6, NAN),
    "Inf": np.r_[np.zeros(5), -INF],
    "strings": ["0"] * 6,
    "bools": [True] * 6,
    "complex": np.zeros(6, complex),
    "None": None,
    "a str": "0" * 6,
}
for desc, q in BAD_Q.items():
    row(f"Robot.update(q {desc})", lambda env, v=q: env.robot.update(v), R)
    row(f"Robot.integrate(q {desc})", lambda env, v=q: env.robot.integrate(v, np.zeros(6)), R)
    row(f"Robot.integrate(v {desc})", lambda env, v=q: env.robot.integrate(env.robot.q0, v), R)
    row(f"Robot.difference(q0 {desc})", lambda env, v=q: env.robot.difference(v, env.robot.q0), R)
    row(f"Robot.difference(q1 {desc})", lambda env, v=q: env.robot.difference(env.robot.q0, v), R)
for value in (NAN, INF, "0.1", None, True, [0.1], 2**2000):
    row(f"Robot.integrate(dt={value!r:.12})",
        lambda env, v=value: env.robot.integrate(env.robot.q0, np.zeros(6), v), R)  # fmt: skip

# Robot tasks.
for cls, args in {
    FrameTask: ("tool0",),
    PostureTask: (),
    ComTask: (),
    JointTask: ("elbow_joint",),
    RelativeFrameTask: ("tool0", "base_link"),
}.items():
    n = cls.__name__
    make = lambda env, c=cls, a=args, **kw: c(kw.pop("name", "t"), env.robot, *a, **kw)  # noqa: E731
    for value in (None, "", 3, b"t"):
        row(f"{n}(name={value!r})", lambda env, m=make, v=value: m(env, name=v), NONE)
    row(f"{n}(robot=None)", lambda env, c=cls, a=args: c("t", None, *a), NONE)
    row(f"{n}(robot=a pinocchio model)", lambda env, c=cls, a=args: c("t", env.robot.model, *a),
        NONE)  # fmt: skip
    for value in (-1.0, NAN, INF, "1", True, [1.0]):
        row(f"{n}(gain={value!r})", lambda env, m=make, v=value: m(env, gain=v), NONE)
    for value in (-1.0, NAN, "0.1", True):
        row(f"{n}(damping={value!r})", lambda env, m=make, v=value: m(env, damping=v), NONE)
    for value in (np.ones(50), [NAN] * 6, ["0"] * 6, "0"):
        row(f"{n}(feedforward={value!r:.20})", lambda env, m=make, v=value: m(env, feedforward=v),
            NONE)  # fmt: skip
for value in ("2", 2.5, INF, -1, None, True, _core.MAX_TASK_ROWS + 1):
    row(f"tasks.Task(dim={value!r})", lambda env, v=value: tasks.Task("t", env.robot, v), NONE)
row("FrameTask(unknown frame)", lambda env: FrameTask("t", env.robot, "tool00"), NONE,
    UnknownNameError)  # fmt: skip
row("FrameTask(frame index out of range)", lambda env: FrameTask("t", env.robot, 10**6), NONE)
row("FrameTask(frame=None)", lambda env: FrameTask("t", env.robot, None), NONE)
row("FrameTask(error='bogus')", lambda env: FrameTask("t", env.robot, "tool0", error="bogus"), NONE)
row("FrameTask(mask='q')", lambda env: FrameTask("t", env.robot, "tool0", mask="q"), NONE)
row("FrameTask(target wrong shape)", lambda env: FrameTask("t", env.robot, "tool0", np.ones(5)),
    NONE)  # fmt: skip
row("FrameTask(target NaN)", lambda env: FrameTask("t", env.robot, "tool0", np.full((4, 4), NAN)),
    NONE)  # fmt: skip
row("PostureTask(target wrong shape)", lambda env: PostureTask("t", env.robot, np.ones(4)), NONE)
row("PostureTask(target strings)", lambda env: PostureTask("t", env.robot, ["0"] * 6), NONE)
row("ComTask(target wrong shape)", lambda env: ComTask("t", env.robot, np.ones(2)), NONE)
row("ComTask(mask='w')", lambda env: ComTask("t", env.robot, mask="w"), NONE)
row("JointTask(unknown joint)", lambda env: JointTask("t", env.robot, "elbow"), NONE,
    UnknownNameError)  # fmt: skip
for value in (3, None, b"elbow_joint", {"elbow_joint": 1}, []):
    row(f"JointTask(joints={value!r})", lambda env, v=value: JointTask("t", env.robot, v), NONE)
row("JointTask(duplicate joints)",
    lambda env: JointTask("t", env.robot, ["elbow_joint", "elbow_joint"]), NONE)  # fmt: skip
row("JointTask(target wrong shape)",
    lambda env: JointTask("t", env.robot, "elbow_joint", target=np.ones(3)), NONE)  # fmt: skip
row("RelativeFrameTask(same frames)",
    lambda env: RelativeFrameTask("t", env.robot, "tool0", "tool0"), NONE)  # fmt: skip
row("robot stack push(duplicate name)", lambda env: env.rstack.push(
    PostureTask("tool", env.robot)), RS, DuplicateTaskError)  # fmt: skip
row("robot stack push(task of another robot size)",
    lambda env: env.rstack.push(ss.LinearTask("x", np.ones((1, 3)), [1.0])), RS)  # fmt: skip


# ----------------------------------------------------------------------------- the test


@pytest.mark.parametrize(("desc", "call", "snap", "err"), ROWS, ids=[r[0] for r in ROWS])
def test_bad_input_raises_typed_error_and_changes_nothing(env, desc, call, snap, err):
    before = snap(env)
    with pytest.raises(err) as info:
        call(env)
    assert isinstance(info.value, InvalidInputError) and isinstance(info.value, ValueError)
    assert str(info.value), "the error says what is wrong"
    assert snap(env) == before, f"{desc}: the state changed"
    # A stack that saw the bad call goes on exactly as its twin that did not.
    pairs = {S: (env.stack, env.twin, None), RS: (env.rstack, env.rtwin, env.robot.q0)}
    if snap in pairs:
        st, twin, q = pairs[snap]
        assert stack_state(st) == stack_state(twin)
        for _ in range(5):
            np.testing.assert_array_equal(st.step(DT, q), twin.step(DT, q))
        assert stack_state(st) == stack_state(twin)


def test_the_table_covers_every_entry_point():
    descs = " ".join(r[0] for r in ROWS)
    for entry in (
        "Stack(", "push(", "insert(", "remove(", "swap(", "move(", "clear(", "step(",
        "LinearTask(", "LinearTask.damping", "LinearTask.J", "LinearTask.ref", "LinearTask.set(",
        "solve(", "solve_weighted(", "solve_activation(", "HierarchicalSolver(",
        "HierarchicalSolver.solve(", "Robot.update(", "Robot.integrate(", "Robot.difference(",
        "tasks.Task(", "FrameTask(", "PostureTask(", "ComTask(", "JointTask(", "RelativeFrameTask(",
    ):  # fmt: skip
        assert entry in descs, entry
    assert len(ROWS) == len({r[0] for r in ROWS}), "descriptions are unique"
