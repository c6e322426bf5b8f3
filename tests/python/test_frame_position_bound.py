"""A frame's position kept in a box or a half-space (``smoothstack.FramePositionBoundTask``).

The rows are the derivative of the frame's coordinates in the region (central differences);
a UR5 whose tool is sent under a plane stays above it (to the linearisation error of a step),
q̇ continuous (the largest per-step change halves with the period), and without the bound the
tool goes under (so the test can fail). Bad input is refused before anything changes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import smoothstack as ss
from smoothstack import InvalidInputError, UnknownNameError
from smoothstack.tasks import FrameTask, PostureTask


@pytest.fixture(scope="module")
def ur5():
    return ss.Robot.from_example("ur5")


def _region(rng):
    R = pin.exp3(rng.standard_normal(3))
    return pin.SE3(R, rng.standard_normal(3) * 0.3)


def test_its_rows_are_the_derivative_of_the_position_in_the_region(ur5):
    rng = np.random.default_rng(5)
    for _ in range(10):
        region = _region(rng)
        task = ss.FramePositionBoundTask(
            "b", ur5, "tool0", region, lower=[-1, -1, -1], upper=[1, 1, 1]
        )
        q = ur5.q0 + rng.uniform(-1.0, 1.0, ur5.nq)
        v = rng.standard_normal(ur5.nv)
        eps = 1e-6

        def y(qq, task=task):
            ur5.update(qq)
            task.update()
            return task.position.copy()

        fd = (y(ur5.integrate(q, v, eps)) - y(ur5.integrate(q, v, -eps))) / (2 * eps)
        y0 = y(q)
        np.testing.assert_allclose(task.C @ v, fd, atol=1e-6)
        placement = ur5.frame_placement("tool0")
        np.testing.assert_allclose(y0, region.actInv(placement).translation, atol=1e-12)
        gain = task.gain
        np.testing.assert_allclose(task.lower, -gain * (y0 + 1.0), atol=1e-12)
        np.testing.assert_allclose(task.upper, gain * (1.0 - y0), atol=1e-12)


def _run(robot, dt, bounded, seconds=2.0):
    robot.update(robot.q0)
    tool = robot.frame_placement("tool0")
    plane = pin.SE3(np.eye(3), tool.translation - [0.0, 0.0, 0.1])  # 0.1 m under the tool
    target = tool.copy()
    target.translation = tool.translation - [0.0, 0.0, 0.4]
    stack = ss.Stack(robot.nv, damping=0.05)
    if bounded:
        stack.push(
            ss.FramePositionBoundTask(
                "above", robot, "tool0", plane, lower=[-np.inf, -np.inf, 0.0], gain=5.0
            ),
            0.0,
        )
    stack.push(FrameTask("reach", robot, "tool0", target=target, mask="position", gain=2.0), 0.0)
    stack.push(PostureTask("posture", robot, gain=1.0), 0.0)
    q = robot.q0.copy()
    lowest, jump, last = np.inf, 0.0, None
    for _ in range(round(seconds / dt)):
        qdot, q = stack.step_integrate(dt, q, robot)
        robot.update(q)
        lowest = min(lowest, plane.actInv(robot.frame_placement("tool0")).translation[2])
        if last is not None:
            jump = max(jump, float(np.max(np.abs(qdot - last))))
        last = qdot.copy()
    return lowest, jump


def test_the_tool_stays_above_the_plane_continuously(ur5):
    lowest, coarse = _run(ur5, 0.01, bounded=True)
    # Per step, z shrinks at most by (1 - gain dt) = 0.95 plus the linearisation error
    # ½ |q̇|² dt² κ < 1e-4 m (|q̇| ~ 1 rad/s, κ ~ 1 m per rad²).
    assert -1e-4 <= lowest < 0.01
    _, fine = _run(ur5, 0.005, bounded=True)
    assert fine < 0.6 * coarse, (coarse, fine)
    unbounded, _ = _run(ur5, 0.01, bounded=False)
    assert unbounded < -0.1


def test_bad_input_is_refused_before_anything_changes(ur5):
    with pytest.raises(UnknownNameError):
        ss.FramePositionBoundTask("b", ur5, "tool00", lower=[0, 0, 0])
    for kwargs in (
        dict(lower=[1, 0, 0], upper=[0, 1, 1]),
        dict(lower=[np.nan, 0, 0]),
        dict(lower=[0, 0]),
        dict(upper=[-np.inf, 1, 1]),
        dict(gain=-1.0),
        dict(region=np.zeros((4, 4))),
        dict(region=np.eye(3)),
    ):
        with pytest.raises(InvalidInputError):
            ss.FramePositionBoundTask("b", ur5, "tool0", **kwargs)
    task = ss.FramePositionBoundTask("b", ur5, "tool0", lower=[-1, -1, 0.0])
    assert (task.dim, task.inequality_dim, task.frame) == (0, 3, "tool0")
    with pytest.raises(InvalidInputError):
        task.set_position_bounds([0, 0, 2.0], [1, 1, 1])
    with pytest.raises(InvalidInputError):
        task.gain = np.inf
    with pytest.raises(InvalidInputError):
        task.region = np.full((4, 4), np.nan)
    lower, upper = task.position_bounds
    np.testing.assert_array_equal(lower, [-1, -1, 0.0])
    assert np.all(np.isinf(upper)) and task.gain == 1.0
    np.testing.assert_array_equal(task.region, np.eye(4))


class AbovePlane(ss.tasks.Task):
    """The same half-space bound written in Python: a task of inequality rows only."""

    def __init__(self, name, robot, height, gain):
        super().__init__(name, robot, 0, inequality_dim=1)
        self.height, self.rate = height, gain

    def compute_inequalities(self):
        z = self.robot.frame_placement("tool0").translation[2]
        J = self.robot.frame_jacobian("tool0", pin.LOCAL_WORLD_ALIGNED)[2:3]
        return J, np.array([-self.rate * (z - self.height)]), np.array([np.inf])


def test_a_python_task_with_inequality_rows_is_the_same_law(ur5):
    ur5.update(ur5.q0)
    tool = ur5.frame_placement("tool0")
    height = tool.translation[2] - 0.1
    plane = pin.SE3(np.eye(3), np.array([0.0, 0.0, height]))
    target = tool.copy()
    target.translation = tool.translation - [0.0, 0.0, 0.4]
    runs = []
    for bound in (
        ss.FramePositionBoundTask(
            "above", ur5, "tool0", plane, lower=[-np.inf, -np.inf, 0.0], gain=5.0
        ),
        AbovePlane("above", ur5, height, 5.0),
    ):
        stack = ss.Stack(ur5.nv, damping=0.05)
        stack.push(bound, 0.0)
        stack.push(FrameTask("reach", ur5, "tool0", target=target, mask="position", gain=2.0), 0.0)
        q, out = ur5.q0.copy(), []
        for _ in range(60):
            qdot, q = stack.step_integrate(0.01, q, ur5)
            out.append(qdot.copy())
        runs.append(np.array(out))
    np.testing.assert_allclose(runs[0], runs[1], atol=1e-10)
    assert (runs[0][-1] != runs[0][0]).any()


class Broken(ss.tasks.Task):
    def __init__(self, robot, rows):
        super().__init__("broken", robot, 0, inequality_dim=1)
        self.rows = rows

    def compute_inequalities(self):
        return self.rows


def test_a_python_task_with_bad_rows_fails_the_step_and_changes_nothing(ur5):
    nv = ur5.nv
    ok = (np.ones((1, nv)), np.array([-1.0]), np.array([1.0]))
    task = Broken(ur5, ok)
    stack = ss.Stack(nv)
    stack.push(task, 0.0)
    stack.push(PostureTask("posture", ur5, gain=1.0), 0.0)
    good = stack.step(0.01, ur5.q0).copy()
    for rows, match in (
        ((np.ones((2, nv)), np.zeros(2), np.ones(2)), "shape"),
        ((np.ones((1, nv)), np.array([2.0]), np.array([1.0])), "lower"),
        ((np.ones((1, nv)), np.array([np.nan]), np.array([1.0])), "NaN"),
        (np.ones((1, nv)), r"\(C, lower, upper\)"),
    ):
        task.rows = rows
        with pytest.raises(InvalidInputError, match=match):
            stack.step(0.01, ur5.q0)
    task.rows = ok
    assert stack.time == pytest.approx(0.01)
    np.testing.assert_allclose(stack.step(0.01, ur5.q0), good, atol=1e-12)
    with pytest.raises(InvalidInputError):
        ss.tasks.Task("none", ur5, 0)  # no row at all
