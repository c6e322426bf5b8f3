"""Moving obstacles in scenario files (``obstacles: {name: {..., velocity: [vx, vy, vz]}}``).

A UR5 holds its posture while a sphere crosses the point where its tool is: without motion
the sphere never comes into reach and the arm stays still; moving, it comes into reach, the
collision task pushes the arm away, the clearance stays at the safety distance (within the
linearisation), and the obstacle ends where its velocity takes it.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from smoothstack.scenario import load_scenario, run_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scenario_files import one_problem, write  # noqa: E402

SAFETY, INFLUENCE = 0.02, 0.10  # m

SCENARIO = """\
robot: ur5
initial:
  unit: deg
  joints: {{shoulder_lift_joint: -90, elbow_joint: 90, wrist_1_joint: -90, wrist_2_joint: -90}}
rate: 250
duration: 2.0
stack: {{damping: 5.0e-2}}
obstacles:
  ball:
    shape: sphere
    radius: 0.04
    position: {position}
    {velocity}
tasks:
  avoid: {{type: collision, pairs: obstacles, safety: {safety}, influence: {influence}}}
  posture: {{type: posture, gain: 1.0}}
timeline:
  - {{t: 0.0, op: push, task: avoid, duration: 0}}
  - {{t: 0.0, op: push, task: posture, duration: 0}}
"""


def scenario_text(position, velocity=None) -> str:
    return SCENARIO.format(
        position=list(map(float, position)),
        velocity="" if velocity is None else f"velocity: {list(map(float, velocity))}",
        safety=SAFETY,
        influence=INFLUENCE,
    )


@pytest.fixture(scope="module")
def tool_start(tmp_path_factory) -> np.ndarray:
    """The tool's position at the scenario's initial configuration [m, world]."""
    path = write(tmp_path_factory.mktemp("tool"), scenario_text([5.0, 0.0, 0.0]))
    sc = load_scenario(path)
    robot = sc.robot
    robot.update(sc.initial_configuration())
    return np.array(robot.frame_placement("tool0").translation)


def test_a_sphere_crossing_the_tool_pushes_the_arm_away(tmp_path, tool_start):
    start = tool_start + [0.35, 0.0, 0.0]
    velocity = [-0.35, 0.0, 0.0]  # through the tool's start at t = 1 s
    still = run_scenario(load_scenario(write(tmp_path, scenario_text(start), "still.yaml")))
    moving = run_scenario(load_scenario(write(tmp_path, scenario_text(start, velocity))))
    # Fixed, the sphere is never in reach and the posture keeps the arm where it is.
    assert np.all(np.isinf(still.clearance["avoid"]))
    assert np.abs(still.qdot).max() < 1e-9
    # Moving, it comes into reach, the arm gives way, and the clearance holds.
    c = moving.clearance["avoid"]
    assert np.sum(np.isfinite(c)) > 50
    assert np.min(c) >= -1e-3, np.min(c)  # the rows' linearisation over one step
    assert np.abs(moving.qdot).max() > 0.1
    q_end = moving.q[-1]
    assert np.linalg.norm(q_end - moving.q[0]) > 0.05


def test_the_obstacle_is_where_its_velocity_takes_it(tmp_path, tool_start):
    start, velocity = tool_start + [0.35, 0.0, 0.0], [-0.35, 0.0, 0.0]
    sc = load_scenario(write(tmp_path, scenario_text(start, velocity)))
    *_, before_step = sc.build_run()
    assert before_step is not None
    ball = sc.obstacles["ball"]
    np.testing.assert_allclose(ball.position_at(0.5), start + 0.5 * np.asarray(velocity))
    fixed = load_scenario(write(tmp_path, scenario_text(start), "fixed.yaml"))
    assert fixed.build_run()[-1] is None  # nothing to move


@pytest.mark.parametrize(
    "line, field, words",
    [
        ("    velocity: [0.1, 0.0]", "velocity", "3"),
        ("    velocity: [0.1, .nan, 0.0]", "velocity", "finite"),
        ("    velocity: fast", "velocity", "velocity"),
    ],
)
def test_a_bad_velocity_is_one_problem(tmp_path, line, field, words):
    text = scenario_text([1.0, 0.0, 0.5]).replace("    position: [1.0, 0.0, 0.5]\n", "")
    text = text.replace("    radius: 0.04\n", f"    radius: 0.04\n{line}\n")
    problem = one_problem(write(tmp_path, text))
    assert field in problem.field and words in problem.message, str(problem)


def test_a_halfspace_has_no_velocity(tmp_path):
    text = textwrap.dedent("""\
        robot: ur5
        duration: 1.0
        obstacles:
          floor: {shape: halfspace, normal: [0, 0, 1], offset: 0.0, velocity: [0, 0, 0.1]}
        tasks:
          avoid: {type: collision, pairs: obstacles}
        timeline:
          - {t: 0.0, op: push, task: avoid}
        """)
    problem = one_problem(write(tmp_path, text))
    assert problem.field.endswith("velocity"), str(problem)
