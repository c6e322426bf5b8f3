"""Every robot of example-robot-data that loads runs a short scenario to the end.

The runner's outcome (joint-limit margins, metrics, the compare table) used to crash after
the whole simulation on robots with continuous joints (nq = 2 per joint); this runs the
scenario path of ``smoothstack run`` on each robot (a posture task for a few steps), and
the full command line, report included, on robots with continuous joints.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from example_robot_data import robots_loader

from smoothstack import InverseDynamics
from smoothstack.cli import _metrics_table, main
from smoothstack.exceptions import ScenarioError
from smoothstack.report.metrics import compute_metrics
from smoothstack.scenario import load_scenario, run_scenario

SCENARIO = """\
robot: {robot}
rate: 50
duration: 0.1
tasks:
  {task}: {{type: {task}, gain: 1.0}}
timeline:
  - {{t: 0.0, op: push, task: {task}, duration: 0.04}}
"""


def _scenario(tmp_path, robot: str):
    path = tmp_path / f"{robot}.yaml"
    path.write_text(SCENARIO.format(robot=robot, task="posture"), encoding="utf-8")
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        if "cannot load the robot" in str(exc):
            pytest.skip(f"{robot} does not load: {exc}")
        if "has no actuated joint" not in str(exc):
            raise
    # A free-flying body without joints (a drone): its CoM is the task.
    path.write_text(SCENARIO.format(robot=robot, task="com"), encoding="utf-8")
    return load_scenario(path)


@pytest.mark.parametrize("robot", sorted(robots_loader.ROBOTS))
def test_every_robot_runs(tmp_path, robot):
    sc = _scenario(tmp_path, robot)
    run = run_scenario(sc)
    assert run.n_steps == 5 and np.all(np.isfinite(run.qdot))
    # The outcome that crashed: margins are per joint, in the joint's own coordinates.
    margins = run.joint_limit_margin(moving_only=False)
    assert set(margins) <= set(run.joint_names)
    for name in margins:
        jm = sc.robot.model.joints[sc.robot.joint_id(name)]
        assert jm.nq == jm.nv  # no margin for a continuous joint's (cos, sin)
    assert len(run.velocity_names) == sc.robot.nv
    # The controller's model is the simulated robot's (issue 22): Robot.model (example-robot-
    # data's own model, armature included, when it is the robot of the files) and the mass
    # matrix of InverseDynamics at a random state, crba with the armature on its diagonal.
    robot = sc.robot
    np.testing.assert_array_equal(robot.armature, robot.model.armature)
    rng = np.random.default_rng(1)
    q = robot.integrate(robot.q0, rng.uniform(-0.3, 0.3, robot.nv), 1.0)
    dyn = InverseDynamics(robot)
    dyn.compute(q, rng.uniform(-1.0, 1.0, robot.nv))
    M = pin.crba(robot.model, robot.model.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    np.testing.assert_allclose(dyn.mass_matrix, M, rtol=0, atol=1e-10 * max(1.0, np.abs(M).max()))
    metrics = compute_metrics({"a": run, "b": run})
    assert metrics["runs"]["a"]["final_stack"] == list(sc.tasks)
    assert "final stack" in _metrics_table({"a": run, "b": run})


# Small robots with continuous joints (the others load for seconds each).
CONTINUOUS = ["double_pendulum_continuous", "bravo7_no_ee"]


@pytest.mark.parametrize("robot", CONTINUOUS)
def test_run_and_compare_with_continuous_joints(tmp_path, capsys, robot):
    sc = _scenario(tmp_path, robot)
    kinds = {sc.robot.model.joints[sc.robot.joint_id(n)].nq for n in sc.robot.joint_names}
    assert 2 in kinds, "the robot should have a continuous joint"
    for command in ("run", "compare"):
        out = tmp_path / command
        code = main([command, str(sc.path), "-o", str(out), "--no-replay", "-q"])
        err = capsys.readouterr().err
        assert code == 0, err
        assert (out / "index.html").is_file()
