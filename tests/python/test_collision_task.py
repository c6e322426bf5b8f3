"""Collision avoidance as a task of inequality rows (``smoothstack.CollisionTask``, issue 23).

A UR5 reaches for a point under a table: with the collision task above the reach, the
distance between the arm and the table never goes below the safety distance by more than the
linearisation error of one step (stated below), the hand gets as close as the table allows,
q̇ stays continuous (its largest per-step change halves with the control period, even when the
arm comes into reach faster than the damper's gain: the task's bound is -inf at entry, so a row
always enters inactive); without it, the hand goes through the table (so the test can fail).

The bound: per step, the damper row keeps the linearised distance d + ḋ dt above
d_s + (1 − gain dt/((d_i − d_s)(1 − r))) (d − d_s) ≥ d_s while gain dt < (d_i − d_s)(1 − r),
r = (d − d_s)/(d_i − d_s); the true distance differs from the linearised one by at most
½ |q̇|² dt² times the curvature of d along the motion, under 1e-4 m here (|q̇| < 1.1 rad/s,
dt = 0.01 s, curvature ~ 1 m per rad² at the arm's reach): we allow 5e-4 m.
"""

from __future__ import annotations

import numpy as np
import pytest

import smoothstack as ss
from smoothstack import InvalidInputError
from smoothstack.tasks import FrameTask, PostureTask

SAFETY, INFLUENCE, GAIN = 0.02, 0.10, 0.6
DAMPING = 0.05
LINEARISATION = 5e-4  # m, see the module docstring


@pytest.fixture(scope="module")
def ur5():
    return ss.Robot.from_example("ur5")


def _table(robot):
    """A table top under the tool: a box paired with the forearm and the wrist links."""
    model = ss.CollisionModel(robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs)
    robot.update(robot.q0)
    tool = robot.frame_placement("tool0")
    M = np.eye(4)
    M[:3, 3] = tool.translation - [0.0, 0.0, 0.25]  # its top 0.2 m under the tool
    links = ["forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]
    model.add_box("table", [0.8, 0.8, 0.1], M, links)
    return model, tool


def _linear_damper_rows(model, robot, q, capacity=8):
    """The peers' formulation (mink, PlaCo), for comparison: CollisionModel.rows' linear damper
    bound as is, the table's pairs padded with free rows, for a LinearTask set before each step."""
    robot.update(q)
    model.compute(INFLUENCE)
    C, lower, names = model.rows(SAFETY, INFLUENCE, GAIN)
    keep = [i for i, (_, second) in enumerate(names) if second == "table"][:capacity]
    Cp = np.zeros((capacity, robot.nv))
    lo = np.full(capacity, -np.inf)
    Cp[: len(keep)] = C[keep]
    lo[: len(keep)] = lower[keep]
    return Cp, lo


def _run(robot, dt, with_collision, seconds=2.0, reach_gain=2.0, linear_damper=False):
    model, tool = _table(robot)
    target = tool.copy()
    target.translation = tool.translation - [0.0, 0.0, 0.5]  # through the table
    reach = FrameTask("reach", robot, "tool0", target=target, mask="position", gain=reach_gain)
    posture = PostureTask("posture", robot, gain=1.0)
    stack = ss.Stack(robot.nv, damping=DAMPING)
    damper = None
    if linear_damper:
        C, lo = _linear_damper_rows(model, robot, robot.q0)
        damper = ss.LinearTask("table", C=C, lower=lo)
        stack.push(damper, 0.0)
    elif with_collision:
        avoid = ss.CollisionTask(
            "table", robot, model, 8, SAFETY, INFLUENCE, GAIN, pairs="obstacles"
        )
        stack.push(avoid, 0.0)
    stack.push(reach, 0.0)
    stack.push(posture, 0.0)
    q = robot.q0.copy()
    smallest, jump, last = np.inf, 0.0, None
    for _ in range(round(seconds / dt)):
        if damper is not None:
            damper.set_inequalities(*_linear_damper_rows(model, robot, q), np.full(8, np.inf))
        qdot, q = stack.step_integrate(dt, q, robot)
        robot.update(q)
        d = min((p.distance for p in model.compute_all() if p.second == "table"), default=np.inf)
        smallest = min(smallest, d)
        if last is not None:
            jump = max(jump, float(np.max(np.abs(qdot - last))))
        last = qdot.copy()
    robot.update(q)
    return smallest, jump, robot.frame_placement("tool0").translation, stack


def test_the_arm_stays_above_the_table_and_reaches_as_far_as_it_allows(ur5):
    smallest, _, hand, stack = _run(ur5, 0.01, with_collision=True)
    assert smallest >= SAFETY - LINEARISATION, smallest
    assert smallest <= SAFETY + 0.01  # it did press against the table
    (table,) = [e for e in stack.active if e.name == "table"]
    task = stack.task("table")
    assert task.pairs_in_reach >= 1 and task.smallest_distance < INFLUENCE
    assert task.row_pairs and all(second == "table" for _, second in task.row_pairs)
    # Without the collision task, the hand goes through.
    through, _, hand_free, _ = _run(ur5, 0.01, with_collision=False)
    assert through < 0.0
    assert hand_free[2] < hand[2] - 0.1


def test_collision_rows_keep_qdot_continuous_where_the_linear_damper_jumps(ur5):
    # The reach drives the wrist into the table faster (~1 m/s) than the damper's gain
    # (0.6 m/s): the linear damper's row enters active and q̇ jumps, by about as much at a
    # quarter of the period; the task's bound, -inf at entry, keeps q̇ continuous.
    periods = (0.01, 0.0025)
    smooth = [_run(ur5, dt, with_collision=True)[1] for dt in periods]
    linear = [_run(ur5, dt, with_collision=True, linear_damper=True) for dt in periods]
    assert smooth[1] < 0.5 * smooth[0], smooth
    assert linear[1][1] > 0.8 * linear[0][1], [r[1] for r in linear]
    assert linear[1][1] > 3.0 * smooth[1]
    assert all(r[0] >= SAFETY - LINEARISATION for r in linear)  # it avoids, but jumps


def test_bad_settings_are_refused(ur5):
    model, _ = _table(ur5)
    for kwargs in (
        dict(capacity=0),
        dict(safety=0.1, influence=0.05),
        dict(gain=-1.0),
        dict(influence=np.nan),
    ):
        with pytest.raises(InvalidInputError):
            ss.CollisionTask("c", ur5, model, **kwargs)
    other = ss.Robot.from_example("ur5")
    with pytest.raises(InvalidInputError, match="another robot"):
        ss.CollisionTask("c", other, model)
    task = ss.CollisionTask("c", ur5, model)
    with pytest.raises(InvalidInputError):
        task.set_settings(0.1, 0.05, 1.0)
    assert (task.safety, task.influence, task.gain) == (0.01, 0.05, 0.5)
    assert (task.dim, task.inequality_dim, task.pairs) == (0, 16, "all")
    with pytest.raises(InvalidInputError, match="pairs"):
        ss.CollisionTask("c", ur5, model, pairs="world")
