"""``smoothstack.CollisionModel`` from Python: the distance rows against finite differences,
obstacles that move, and bad input (issue 23, the geometry side; the C++ tests are
``cpp/tests/test_collision.cpp``).

The row of a pair is the derivative of its distance along the configuration: for a velocity v,
``c @ v`` must equal ``(d(q (+) eps v) - d(q (-) eps v)) / (2 eps)`` to O(eps^2) plus coal's
distance precision over eps.
"""

from __future__ import annotations

import numpy as np
import pytest

import smoothstack
from smoothstack.exceptions import SmoothstackError

SAFETY, INFLUENCE, GAIN = 0.02, 0.3, 0.5


@pytest.fixture(scope="module")
def ur5():
    robot = smoothstack.Robot.from_example("ur5")
    return robot


def _model(robot):
    model = smoothstack.CollisionModel(
        robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs
    )
    # A box in front of the arm and a sphere beside it, paired with every robot geometry.
    box = np.eye(4)
    box[:3, 3] = [0.45, 0.1, 0.3]
    model.add_box("table", [0.2, 0.4, 0.05], box)
    ball = np.eye(4)
    ball[:3, 3] = [0.1, 0.45, 0.5]
    model.add_sphere("ball", 0.08, ball)
    return model


def _distances(model, robot, q):
    robot.update(q)
    return {(d.first, d.second): d.distance for d in model.compute(INFLUENCE)}


def test_rows_are_the_derivative_of_the_distances(ur5):
    robot = ur5
    model = _model(robot)
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(10):
        q = robot.q0 + rng.uniform(-0.6, 0.6, robot.nq)
        near = _distances(model, robot, q)
        C, lower, names = model.rows(SAFETY, INFLUENCE, GAIN)
        assert C.shape == (len(names), robot.nv) and lower.shape == (len(names),)
        v = rng.standard_normal(robot.nv)
        eps = 1e-4
        plus = _distances(model, robot, robot.integrate(q, v, eps))
        minus = _distances(model, robot, robot.integrate(q, v, -eps))
        for row, pair in enumerate(names):
            if pair not in plus or pair not in minus or near[pair] < 1e-3:
                continue  # left the influence distance, or in contact
            fd = (plus[pair] - minus[pair]) / (2 * eps)
            assert C[row] @ v == pytest.approx(fd, abs=1e-4 * (1 + abs(fd))), pair
            d = near[pair]
            expected = -GAIN * (d - SAFETY) / (INFLUENCE - SAFETY)
            assert lower[row] == pytest.approx(expected, abs=1e-12)
            checked += 1
    assert checked >= 10, "the obstacles must be in reach of the arm for this to mean anything"


def test_a_moved_obstacle_moves_its_distances(ur5):
    robot = ur5
    model = _model(robot)
    robot.update(robot.q0)
    before = {(d.first, d.second): d.distance for d in model.compute(2.0)}
    M = model.obstacle_placement("ball")
    M[:3, 3] += [0.0, 0.2, 0.0]  # further from the base, along y
    model.set_obstacle_placement("ball", M)
    after = {(d.first, d.second): d.distance for d in model.compute(2.0)}
    moved = [p for p in before if p[1] == "ball" and p in after]
    assert moved and any(abs(after[p] - before[p]) > 1e-3 for p in moved)
    model.remove_obstacle("ball")
    assert "ball" not in model.obstacle_names
    assert all(p[1] != "ball" for p in model.pairs)


@pytest.mark.parametrize(
    "call",
    [
        lambda m: m.add_sphere("bad", -0.1, np.eye(4)),
        lambda m: m.add_box("bad", [0.1, 0.0, 0.1], np.eye(4)),
        lambda m: m.add_sphere("table", 0.1, np.eye(4)),  # duplicate name
        lambda m: m.add_sphere("bad", 0.1, np.full((4, 4), np.nan)),
        lambda m: m.add_sphere("bad", 0.1, np.eye(4), links=["no_such_link"]),
        lambda m: m.set_obstacle_placement("no_such_obstacle", np.eye(4)),
        lambda m: m.remove_obstacle("no_such_obstacle"),
        lambda m: m.compute(-0.1),
        lambda m: m.set_obstacle_velocity("ball", [0.0, np.nan, 0.0]),
        lambda m: m.set_obstacle_velocity("ball", [0.1, 0.0]),
        lambda m: m.set_obstacle_velocity("no_such_obstacle", [0.1, 0.0, 0.0]),
    ],
)
def test_bad_input_is_refused_and_changes_nothing(ur5, call):
    model = _model(ur5)
    pairs, obstacles = model.pairs, model.obstacle_names
    with pytest.raises(SmoothstackError):
        call(model)
    assert model.pairs == pairs and model.obstacle_names == obstacles
    np.testing.assert_array_equal(model.obstacle_velocity("ball"), np.zeros(3))


def test_rows_need_a_safety_below_the_influence(ur5):
    model = _model(ur5)
    ur5.update(ur5.q0)
    model.compute(INFLUENCE)
    with pytest.raises(SmoothstackError):
        model.rows(INFLUENCE, SAFETY, GAIN)
    with pytest.raises(SmoothstackError):
        model.rows(SAFETY, INFLUENCE, -1.0)
