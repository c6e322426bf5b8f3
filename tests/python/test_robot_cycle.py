"""The control cycle in C++: one Stack.step(dt, q) call, tasks written in Python, lifetimes."""

from __future__ import annotations

import gc
import threading
import weakref

import numpy as np
import pinocchio as pin
import pytest
from point_robot import PyCoordinateTask, point_robot

import smoothstack as ss
from smoothstack.exceptions import InvalidInputError
from smoothstack.tasks import FrameTask, PostureTask


@pytest.fixture(scope="module")
def talos():
    return ss.Robot.from_example("talos")


class PyFramePosition(ss.tasks.Task):
    """A custom task in Python: a frame's position in the world, e = p − p*."""

    def __init__(self, name, robot, frame, target):
        super().__init__(name, robot, 3, gain=2.0)
        self.frame, self.target = frame, np.asarray(target, dtype=float)

    def compute_error(self):
        return self.robot.frame_placement(self.frame).translation - self.target

    def compute_jacobian(self):
        return self.robot.frame_jacobian(self.frame, pin.LOCAL_WORLD_ALIGNED)[:3]


def test_python_task_passes_the_finite_difference_jacobian_check(talos):
    rng = np.random.default_rng(7)
    task = PyFramePosition("hand", talos, "gripper_left_base_link", [0.3, 0.2, 0.9])
    h = 1e-6
    for _ in range(3):
        q = talos.integrate(talos.q0, rng.normal(scale=0.3, size=talos.nv))
        talos.update(q)
        J = task.compute_jacobian()
        for k in range(talos.nv):
            d = np.zeros(talos.nv)
            d[k] = h
            talos.update(talos.integrate(q, d))
            ep = task.compute_error()
            talos.update(talos.integrate(q, -d))
            em = task.compute_error()
            np.testing.assert_allclose(J[:, k], (ep - em) / (2 * h), atol=1e-6)
        talos.update(q)
        np.testing.assert_allclose(task.compute_reference(), -2.0 * task.compute_error())


def test_python_task_in_the_stack_equals_the_cpp_task(talos):
    # The same position task written in Python and in C++ (a FrameTask masked to xyz with the
    # decoupled error, whose position rows are p - p*): the stack gives the same q̇.
    target = pin.SE3(np.eye(3), np.array([0.3, 0.25, 0.9]))
    outs = []
    for make in (
        lambda r: PyFramePosition("hand", r, "gripper_left_base_link", target.translation),
        lambda r: FrameTask(
            "hand", r, "gripper_left_base_link", target, error="decoupled", mask="xyz", gain=2.0
        ),
    ):
        robot = ss.Robot.from_example("talos")
        stack = ss.Stack(robot.nv, damping=1e-3)
        stack.push(PostureTask("posture", robot, gain=1.0), duration=0.0)
        stack.push(make(robot), duration=0.2)
        q, out = robot.q0, []
        for _ in range(150):
            qdot = stack.step(0.002, q)
            out.append(qdot)
            q = robot.integrate(q, qdot, 0.002)
        outs.append(np.array(out))
    np.testing.assert_allclose(outs[0], outs[1], atol=1e-10)


def test_one_call_step_equals_update_then_step(talos):
    q = talos.integrate(talos.q0, np.full(talos.nv, 0.05))
    results = []
    for one_call in (True, False):
        robot = ss.Robot.from_example("talos")
        stack = ss.Stack(robot.nv)
        task = FrameTask("h", robot, "gripper_right_base_link", gain=3.0)
        task.set_target_from_current([0.05, 0.0, 0.05], reference="world")
        stack.push(task, duration=0.0)
        if one_call:
            results.append(stack.step(0.002, q))
        else:
            robot.update(q)
            results.append(stack.step(0.002))
    np.testing.assert_allclose(results[0], results[1], atol=0)


def test_step_integrate_equals_step_then_integrate():
    # Two identical stacks on TALOS, through a swap: one call against the two calls, bit for
    # bit, and the configurations they produce stay the same.
    runs = []
    for mode in ("one call", "two calls", "out, in place", "out, new q"):
        robot = ss.Robot.from_example("talos")
        stack = ss.Stack(robot.nv, duration=0.02, damping=1e-2)
        for name, frame in (("rh", "gripper_right_base_link"), ("lh", "gripper_left_base_link")):
            task = FrameTask(name, robot, frame, gain=3.0)
            task.set_target_from_current([0.05, 0.0, 0.05], reference="world")
            stack.push(task, duration=0.0)
        q, out = robot.q0, []
        buffers = (np.empty(robot.nv), robot.q0.copy())  # out=: written in place
        for k in range(30):
            if k == 5:
                stack.swap("rh", "lh")
            if mode == "one call":
                qdot, q = stack.step_integrate(0.002, q, robot)
            elif mode == "two calls":
                qdot = stack.step(0.002, q)
                q = robot.integrate(q, qdot, 0.002)
            elif mode == "out, in place":  # q_next is q itself
                got = stack.step_integrate(0.002, buffers[1], robot, out=buffers)
                assert got[0] is buffers[0] and got[1] is buffers[1]
                qdot, q = buffers[0].copy(), buffers[1].copy()
            else:
                qdot_out, q_out = np.empty(robot.nv), np.empty(robot.nq)
                stack.step_integrate(0.002, q, robot, out=(qdot_out, q_out))
                qdot, q = qdot_out, q_out
            out.append((qdot, q))
        runs.append(out)
    assert np.abs(runs[0][-1][0]).max() > 1e-3  # the tasks do move the robot
    for other in runs[1:]:
        for (qd1, q1), (qd2, q2) in zip(runs[0], other, strict=True):
            np.testing.assert_array_equal(qd1, qd2)
            np.testing.assert_array_equal(q1, q2)


def test_errors_inside_a_python_task_are_typed_and_change_nothing():
    robot = point_robot()

    class Broken(ss.tasks.Task):
        def compute_error(self):
            raise ZeroDivisionError("boom")

        def compute_jacobian(self):
            return np.eye(3)[:1]

    stack = ss.Stack(3, duration=0.0)
    good = PyCoordinateTask("good", robot, 0, target=1.0)
    stack.push(good)
    np.testing.assert_allclose(stack.step(0.01, np.zeros(3)), [1.0, 0.0, 0.0])
    stack.push(Broken("broken", robot, 1))
    with pytest.raises(InvalidInputError, match="broken.*ZeroDivisionError: boom"):
        stack.step(0.01, np.ones(3))
    assert stack.order == ["good", "broken"] and stack.time == pytest.approx(0.01)
    np.testing.assert_array_equal(robot.q, np.zeros(3))  # the robot was put back

    class WrongShape(ss.tasks.Task):
        def compute_error(self):
            return np.zeros(2)

        def compute_jacobian(self):
            return np.eye(3)[:1]

    stack2 = ss.Stack(3)
    stack2.push(WrongShape("w", robot, 1))
    with pytest.raises(InvalidInputError, match=r"returned shape \(2, 1\), expected \(1, 1\)"):
        stack2.step(0.01, np.zeros(3))


def test_objects_that_are_not_tasks_are_refused_at_push():
    class DuckTask:  # the old duck-typed contract, with no robot
        name, dim = "duck", 1

        def compute_jacobian(self, robot):
            return np.ones((1, 3))

        def compute_reference(self, robot):
            return np.ones(1)

    stack = ss.Stack(3)
    with pytest.raises(InvalidInputError, match="not a task"):
        stack.push(DuckTask())
    assert stack.order == []


def test_tasks_and_robots_are_freed_with_their_stack():
    robot = point_robot()
    task = PyCoordinateTask("a", robot, 0)
    stack = ss.Stack(3)
    stack.push(task)
    stack.step(0.01, np.zeros(3))
    refs = [weakref.ref(robot), weakref.ref(task), weakref.ref(stack)]
    del robot, task, stack
    gc.collect()
    assert all(r() is None for r in refs)


def test_requests_from_threads_while_python_tasks_step():
    # The step releases the GIL and a Python task takes it back for its evaluation: requests
    # and queries from other Python threads must neither deadlock nor corrupt the stack.
    robot = point_robot()
    stack = ss.Stack(3, duration=0.02)
    stack.push(PyCoordinateTask("x", robot, 0, target=1.0), duration=0.0)
    extra = [PyCoordinateTask(f"y{i}", robot, 1, target=float(i)) for i in range(4)]
    errors: list[BaseException] = []
    done = threading.Event()

    def requester(i: int) -> None:
        try:
            for _ in range(30):
                stack.push(extra[i])
                _ = stack.active, stack.events, stack.order, stack.tasks
                _ = len(stack), list(stack), repr(stack)  # these read the stack's locks too
                stack.remove(extra[i].name)
        except BaseException as err:  # noqa: BLE001 - reported below
            errors.append(err)

    threads = [threading.Thread(target=requester, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    q = np.zeros(3)
    steps = 0
    while any(t.is_alive() for t in threads) and steps < 20000:
        q = q + 0.001 * stack.step(0.001, q)
        steps += 1
    for t in threads:
        t.join(timeout=10)
    done.set()
    assert not errors, errors
    assert not any(t.is_alive() for t in threads), "a requester is stuck"
    for _ in range(200):
        stack.step(0.001, q)
    assert stack.order == ["x"] and not stack.busy


def test_a_python_task_that_keeps_failing_can_be_removed():
    # Issue 10, section 3: the failing step changes nothing; once its removal is requested the
    # task leaves at the next step (logged "dropped"), and the schedule goes on.
    robot = point_robot()
    stack = ss.Stack(3, duration=0.1)
    good = PyCoordinateTask("good", robot, 0, target=1.0)
    flaky = PyCoordinateTask("flaky", robot, 1, target=1.0)
    stack.push(good, duration=0.0)
    stack.push(flaky, duration=0.0)
    q = np.zeros(3)
    stack.step(0.01, q)
    flaky.bad = True
    for _ in range(3):
        with pytest.raises(InvalidInputError):
            stack.step(0.01, q)
    stack.remove("flaky")
    qdot = stack.step(0.01, q)
    np.testing.assert_allclose(qdot, [1.0, 0.0, 0.0])
    assert stack.order == ["good"]
    assert [e.task for e in stack.events if e.kind == "dropped"] == ["flaky"]
