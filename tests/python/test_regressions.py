"""Regressions found in review: each test names the bug it once demonstrated; the others
cover risky paths that no other test exercised."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from point_robot import PyCoordinateTask, point_robot

import smoothstack as ss
from smoothstack.exceptions import (
    DuplicateTaskError,
    InvalidInputError,
    SmoothstackError,
    UnknownTaskError,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

I3 = np.eye(3)


# ----------------------------------------------------------------------------- confirmed bugs


# Regression (state changed before an exception): step(dt, q) once refreshed the Python tasks'
# mirrors one by one, so that a failing task left the earlier ones at the new q. Now the step
# updates the robot and every task in C++ and, when one fails, puts the robot back: the next
# step() without q solves at the last successful configuration.
def test_failed_step_with_q_leaves_robot_and_tasks_unchanged():
    robot = point_robot()
    a = PyCoordinateTask("a", robot, 0, target=1.0)
    b = PyCoordinateTask("b", robot, 1, target=1.0)
    stack = ss.Stack(3, duration=0.0)
    stack.push(a)
    stack.push(b)
    q_old = np.zeros(3)
    before = stack.step(0.01, q_old).copy()  # [1, 1, 0]
    np.testing.assert_allclose(before, [1.0, 1.0, 0.0])
    b.bad = True
    with pytest.raises(InvalidInputError):
        stack.step(0.01, np.array([5.0, 5.0, 5.0]))
    np.testing.assert_array_equal(robot.q, q_old)  # the robot is back at the last good q
    b.bad = False
    np.testing.assert_allclose(stack.step(0.01), before)


def test_removed_python_task_still_evaluated_after_its_name_is_reused():
    robot = point_robot()
    p = PyCoordinateTask("x", robot, 0, target=1.0)
    stack = ss.Stack(3, duration=0.0)
    q = np.zeros(3)
    stack.push(p)
    stack.step(0.01, q)
    stack.remove("x")
    stack.step(0.01, q)  # p is out of the core
    assert stack.order == [] and stack.active == []
    stack.push(ss.LinearTask("x", np.array([[0.0, 1.0, 0.0]]), np.ones(1)))
    p.bad = True  # p is not in the stack: nothing should evaluate it
    # Not evaluated (it would raise): the new task alone, at once (duration 0).
    np.testing.assert_allclose(stack.step(0.01, q), [0.0, 1.0, 0.0])


# Regression (non-smoothstack exceptions at the boundary): exceptions.py promises "Every error
# raised by smoothstack ... is a SmoothstackError", but plain TypeError / ValueError escape from
# the int()/float()/iteration conversions in python/smoothstack/stack.py (70-81, 140, 156, 181)
# and _solver.py (105, 174, 191), and nanobind's TypeError from the bindings (push duration,
# LinearTask J, task.damping). Fix: convert in try/except and raise InvalidInputError.
@pytest.mark.parametrize(
    "call",
    [
        pytest.param(lambda: ss.Stack(3, duration="x"), id="Stack-duration-str"),
        pytest.param(lambda: ss.Stack(None), id="Stack-nv-None"),
        pytest.param(lambda: ss.Stack(3).step("x"), id="step-dt-str"),
        pytest.param(lambda: ss.Stack(3).step(None), id="step-dt-None"),
        pytest.param(
            lambda: ss.Stack(3).insert(ss.LinearTask("a", I3[[0]], np.ones(1)), "top"),
            id="insert-level-str",
        ),
        pytest.param(
            lambda: ss.Stack(3).push(ss.LinearTask("a", I3[[0]], np.ones(1)), "slow"),
            id="push-duration-str",
        ),
        pytest.param(lambda: ss.LinearTask("a", np.ones(3), np.ones(1)), id="LinearTask-1d-J"),
        pytest.param(lambda: ss.solve_activation([(I3, np.ones(3))], 0.5), id="activation-scalar"),
        pytest.param(lambda: ss.solve_weighted([(I3, np.ones(3))], None), id="epsilon-None"),
        pytest.param(lambda: ss.HierarchicalSolver("x"), id="solver-nv-str"),
    ],
)
def test_bad_argument_types_raise_smoothstack_errors(call):
    with pytest.raises(SmoothstackError):
        call()


# Regression (bad q silently accepted, stack.py): the step() docstring says
# it raises InvalidInputError on a bad q, but q is only looked at when Python tasks exist: with
# LinearTasks only, a q of the wrong size or full of NaN is ignored. Fix: check q (finite, 1-D)
# in step() before anything else (its size cannot be checked without a robot, its values can).
def test_step_rejects_a_nan_q_even_without_python_tasks():
    stack = ss.Stack(3)
    stack.push(ss.LinearTask("a", I3[[0]], np.ones(1)))
    with pytest.raises(InvalidInputError):
        stack.step(0.01, np.full(3, np.nan))


# Regression (silent wrong answer, in _solver.py): complex J/ref used to be cast to
# float64 with only a ComplexWarning: the imaginary part is dropped and a wrong q' returned.
def test_complex_jacobian_is_rejected():
    with pytest.raises(InvalidInputError):
        ss.solve([(1j * I3, np.ones(3))])


# ----------------------------------------------------------------------------- risky paths (pass)

NV = 4
NAMES = ["a", "b", "c"]


@st.composite
def _sequences(draw):
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    tasks = {}
    for n in NAMES:
        m = draw(st.integers(1, 3))
        kind = draw(st.sampled_from(["full", "rank1", "conflict"]))
        if kind == "full":
            J = rng.standard_normal((m, NV))
        elif kind == "rank1":
            J = np.outer(rng.standard_normal(m), rng.standard_normal(NV))
        else:  # the same rows as a's first row: fully conflicting with it
            J = np.tile(np.eye(NV)[[0]], (m, 1))
        tasks[n] = (J, rng.standard_normal(m))
    # user durations: zero, tiny, very different per op
    durations = st.sampled_from([None, 0.0, 1e-9, 5e-324, 0.02, 0.5, 3.0])
    ops = draw(
        st.lists(
            st.tuples(
                st.integers(0, 40),
                st.sampled_from(["push", "insert", "remove", "swap", "move", "clear"]),
                st.sampled_from(NAMES),
                st.sampled_from(NAMES),
                st.integers(-1, 3),
                durations,
            ),
            max_size=10,
        )
    )
    options = dict(
        strategy=draw(st.sampled_from(["sequential", "direct"])),
        method=draw(st.sampled_from(["blend", "activation"])),
        damping=draw(st.sampled_from([0.0, 1e-2])),
        profile=draw(st.sampled_from(["linear", "smoothstep", "quintic"])),
        skip_compatible=draw(st.booleans()),
    )
    zero_dt = draw(st.sets(st.integers(0, 60), max_size=8))
    return tasks, sorted(ops, key=lambda o: o[0]), options, zero_dt


@settings(
    max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(_sequences())
def test_random_sequences_with_extreme_durations_and_zero_dt_always_settle(case):
    # Overlapping ops, durations 0 / subnormal / 3 s, dt = 0 steps, both strategies and
    # methods, damping, rank-deficient and fully conflicting tasks: only documented errors,
    # finite output, and the stack always reaches the requested order.
    tasks, ops, options, zero_dt = case
    stack = ss.Stack(NV, duration=0.05, **options)
    objects = {n: ss.LinearTask(n, *tasks[n]) for n in NAMES}
    by_step: dict[int, list] = {}
    for op in ops:
        by_step.setdefault(op[0], []).append(op)
    for k in range(800):
        for _, op, a, b, level, duration in by_step.get(k, []):
            try:
                if op == "push":
                    stack.push(objects[a], duration)
                elif op == "insert":
                    stack.insert(objects[a], level, duration)
                elif op == "remove":
                    stack.remove(a, duration)
                elif op == "swap":
                    stack.swap(a, b, duration)
                elif op == "move":
                    stack.move(a, level, duration)
                else:
                    stack.clear(duration)
            except (UnknownTaskError, DuplicateTaskError, InvalidInputError):
                pass
        q = stack.step(0.0 if k in zero_dt else 0.01)
        assert np.all(np.isfinite(q))
        if k > 41 and not stack.busy:
            break
    assert not stack.busy
    assert [a.name for a in stack.active] == stack.order
    final = [tasks[n] for n in stack.order]
    expected = ss.solve(final, damping=options["damping"]) if final else np.zeros(NV)
    np.testing.assert_allclose(stack.step(0.01), expected, atol=1e-8)


def test_python_task_repushed_while_being_removed_same_object_reverses_new_object_refused():
    robot = point_robot()
    p = PyCoordinateTask("p", robot, 0, target=1.0)
    stack = ss.Stack(3, duration=0.2, profile="linear")
    q = np.zeros(3)
    stack.push(p, duration=0.0)
    stack.step(0.01, q)
    stack.remove("p")
    out = [stack.step(0.01, q) for _ in range(5)]
    with pytest.raises(DuplicateTaskError):  # another object with the name of a leaving task
        stack.push(PyCoordinateTask("p", robot, 1))
    stack.push(p)  # the same object: the deactivation reverses from where it is
    out += [stack.step(0.01, q) for _ in range(30)]
    kinds = [e.kind for e in stack.events]
    assert "reversed" in kinds and "deactivation_finished" not in kinds
    assert np.abs(np.diff(np.array(out), axis=0)).max() <= 0.01 / 0.2 + 1e-9
    assert stack.order == ["p"] and not stack.busy


def test_clear_during_a_swap_reverses_it_continuously():
    e1 = ss.LinearTask("e1", I3[[0, 1]], np.array([1.0, 1.0]))
    e2 = ss.LinearTask("e2", I3[[0, 2]], np.array([2.0, 2.0]))
    stack = ss.Stack(3, duration=0.2, profile="linear", skip_compatible=False)
    stack.push(e1, 0.0)
    stack.push(e2, 0.0)
    out = [stack.step(0.01)]
    stack.swap("e1", "e2")
    out += [stack.step(0.01) for _ in range(8)]
    stack.clear()
    for _ in range(200):
        out.append(stack.step(0.01))
        if not stack.busy:
            break
    assert not stack.busy and stack.active == []
    # every step moves one alpha by 0.05; the laws involved differ by at most 2 (|[2,1,2]|inf)
    assert np.abs(np.diff(np.array(out), axis=0)).max() <= 2.0 * 0.05 + 1e-9
    assert "reversed" in [e.kind for e in stack.events]


def test_same_linear_task_in_two_stacks():
    t = ss.LinearTask("t", I3[[0]], np.ones(1))
    s1, s2 = ss.Stack(3, duration=0.0), ss.Stack(3, duration=0.1)
    s1.push(t)
    s2.push(t)
    s1.step(0.01)
    for _ in range(20):
        s2.step(0.01)
    s1.remove("t")
    s1.step(0.01)
    t.set(I3[[1]], 2 * np.ones(1))  # s2 still has it and sees the new values
    np.testing.assert_allclose(s2.step(0.01), [0, 2, 0])
    np.testing.assert_allclose(s1.step(0.01), 0)


# ----------------------------------------------------------------------------- issue 10


def _alpha(stack, name):
    return next((tr.alpha for tr in stack.transitions if tr.tasks[:1] == [name]), 1.0)


@pytest.mark.parametrize("low_duration", [0.0, 0.05])
def test_activation_below_an_activating_level_stays_between_the_strict_laws(low_duration):
    # Regression (issue 10, section 1): the lower level was solved in the whole null space of
    # the level above while that one contributed only alpha times its correction: the first
    # step gave [3e-6, 999.997] (and 992 rad/s with duration 0.05), although every strict law
    # of these tasks has |q̇| <= 1.
    up = ss.LinearTask("up", np.array([[1.0, 0.0]]), np.array([1.0]))
    low = ss.LinearTask("low", np.array([[1.0, 1e-3]]), np.array([1.0]))
    laws = [
        R.hierarchy([(t.J, t.ref) for t in order], 2)
        for order in ([up], [low], [up, low], [low, up])
    ]
    bound = max(np.abs(q).max() for q in laws)
    assert bound <= 1.0 + 1e-12
    st_ = ss.Stack(2, duration=1.0)
    st_.push(up)
    st_.step(0.001)
    st_.push(low, duration=low_duration)
    out = []
    for _ in range(1200):
        q = st_.step(0.001)
        assert np.abs(q).max() <= bound * (1 + 1e-9)
        if low_duration == 0.0:
            a = _alpha(st_, "up")  # q̇ = a q̇[up, low] + (1 - a) q̇[low]
            np.testing.assert_allclose(q, a * laws[2] + (1 - a) * laws[1], atol=1e-9)
        out.append(q)
    if low_duration > 0.0:
        # continuous: smoothstep slope 1.5 over 50 steps, laws at most 1 apart
        assert np.abs(np.diff(np.array(out), axis=0)).max() <= 1.05 * 1.5 / 50
    assert not st_.busy
    np.testing.assert_allclose(out[-1], laws[2], atol=1e-12)


def test_duration_zero_first_step_is_the_classic_law():
    # Issue 10, section 1: an operation with duration 0 on a stack at rest gives, at its first
    # step, the law of the classic (discontinuous) stack.
    a = ss.LinearTask("a", np.array([[1.0, 0.0]]), np.array([1.0]))
    b = ss.LinearTask("b", np.array([[1.0, 1e-3]]), np.array([1.0]))
    smooth, classic = ss.Stack(2, skip_compatible=False), ss.Stack(2, mode="classic")
    ops = [
        lambda s: s.push(a, 0.0),
        lambda s: s.insert(b, 0, 0.0),
        lambda s: s.swap("a", "b", 0.0),
        lambda s: s.move("a", 1, 0.0),
        lambda s: s.remove("b", 0.0),
        lambda s: s.clear(0.0),
    ]
    for op in ops:
        op(smooth)
        op(classic)
        np.testing.assert_array_equal(smooth.step(0.01), classic.step(0.01))
        assert not smooth.busy


def test_requested_events_are_bounded_by_max_events():
    # Regression (issue 10, section 2): "requested" events bypassed the bound (5553 kept).
    st_ = ss.Stack(3, max_events=10)
    st_.push(ss.LinearTask("a", np.eye(3)[:1], np.ones(1)), duration=0)
    st_.push(ss.LinearTask("b", np.eye(3)[1:2], np.ones(1)), duration=0)
    for _ in range(3000):
        st_.swap("a", "b")
        st_.swap("a", "b")
        st_.step(0.001)
        assert len(st_.events) <= 10
    assert st_.events[-1].kind == "requested"
