"""The centre of mass kept above a support polygon (``smoothstack.ComPolygonTask``).

The rows are minus the derivative of the CoM's distances to the edges (central differences);
TALOS reaching far forward with both hands keeps its CoM inside a small polygon (to the
linearisation error of a step), with q̇ continuous (the largest per-step change halves with the
period), and without the bound the CoM leaves it (so the test can fail). Bad input is refused.
"""

from __future__ import annotations

import numpy as np
import pytest

import smoothstack as ss
from smoothstack import InvalidInputError
from smoothstack.tasks import FrameTask, PostureTask


@pytest.fixture(scope="module")
def talos():
    return ss.Robot.from_example("talos")


def _square(center, half):
    x, y = center
    return np.array(
        [[x - half, y - half], [x + half, y - half], [x + half, y + half], [x - half, y + half]]
    )


def _com_xy(robot, q):
    """The CoM's (x, y), from a ComPolygonTask of a unit square around the origin."""
    probe = ss.ComPolygonTask("probe", robot, _square((0.0, 0.0), 10.0))
    robot.update(q)
    probe.update()
    d = probe.edge_distances  # 10 - (-y), 10 - x, 10 - y, 10 + x for the square's 4 edges
    return np.array([10.0 - d[1], 10.0 - d[2]])


def test_its_rows_are_minus_the_derivative_of_the_edge_distances(talos):
    rng = np.random.default_rng(2)
    polygon = np.array([[0.1, -0.1], [0.2, 0.05], [0.0, 0.2], [-0.15, 0.0]])
    task = ss.ComPolygonTask("com", talos, polygon, margin=0.01, gain=3.0)
    for _ in range(5):
        q = talos.q0.copy()
        q[7:] += rng.uniform(-0.3, 0.3, talos.nq - 7)
        v = rng.standard_normal(talos.nv)
        eps = 1e-6

        def distances(qq):
            talos.update(qq)
            task.update()
            return task.edge_distances.copy()

        fd = (distances(talos.integrate(q, v, eps)) - distances(talos.integrate(q, v, -eps))) / (
            2 * eps
        )
        d0 = distances(q)
        np.testing.assert_allclose(task.C @ v, -fd, atol=1e-6)
        np.testing.assert_allclose(task.upper, 3.0 * d0, atol=1e-12)
        assert np.all(np.isneginf(task.lower))


def _run(robot, dt, bounded, seconds=1.5):
    q = robot.q0.copy()
    robot.update(q)
    center = _com_xy(robot, q)
    stack = ss.Stack(robot.nv, damping=0.05)
    if bounded:
        stack.push(ss.ComPolygonTask("com", robot, _square(center, 0.03), gain=5.0), 0.0)
    robot.update(q)
    for frame, name in (("gripper_right_base_link", "right"), ("gripper_left_base_link", "left")):
        target = robot.frame_placement(frame).copy()
        target.translation = target.translation + [0.5, 0.0, 0.0]  # far in front
        stack.push(FrameTask(name, robot, frame, target=target, mask="position", gain=2.0), 0.0)
    stack.push(PostureTask("posture", robot, gain=1.0), 0.0)
    worst, jump, last = 0.0, 0.0, None
    for _ in range(round(seconds / dt)):
        qdot, q = stack.step_integrate(dt, q, robot)
        offset = np.abs(_com_xy(robot, q) - center).max()
        worst = max(worst, offset)
        if last is not None:
            jump = max(jump, float(np.max(np.abs(qdot - last))))
        last = qdot.copy()
    return worst, jump


def test_talos_keeps_its_com_in_the_polygon_continuously(talos):
    worst, coarse = _run(talos, 0.01, bounded=True)
    assert worst <= 0.03 + 2e-4, worst  # the square's half side, plus a step's linearisation
    _, fine = _run(talos, 0.005, bounded=True)
    assert fine < 0.6 * coarse, (coarse, fine)
    free, _ = _run(talos, 0.01, bounded=False)
    assert free > 0.05


def test_bad_polygons_are_refused(talos):
    square = _square((0.0, 0.0), 0.1)
    for vertices in (
        square[::-1],
        square[:2],
        np.array([[0, 0], [1, 0], [2, 0], [1, 1.0]]),
        square * np.nan,
        square[:, :1],
    ):
        with pytest.raises(InvalidInputError):
            ss.ComPolygonTask("c", talos, vertices)
    for kwargs in (dict(margin=-0.01), dict(gain=-1.0), dict(margin=np.inf)):
        with pytest.raises(InvalidInputError):
            ss.ComPolygonTask("c", talos, square, **kwargs)
    task = ss.ComPolygonTask("c", talos, square, margin=0.01)
    assert (task.dim, task.inequality_dim) == (0, 4)
    with pytest.raises(InvalidInputError):
        task.vertices = square[::-1]
    with pytest.raises(InvalidInputError):
        task.vertices = _square((0.0, 0.0), 0.2)[:3]
    np.testing.assert_array_equal(task.vertices, square)
    task.vertices = _square((0.05, 0.0), 0.1)  # a moving support: the same number of edges
    assert task.vertices[0, 0] == pytest.approx(-0.05)
