"""Scenario files with inequality tasks and obstacles (issue 23): ``collision``,
``frame_bound`` and ``com_polygon`` tasks, the ``obstacles:`` section, the clearance each
run records (and saves), and the problems a bad file reports, at the field that has them."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from smoothstack.runner import Run
from smoothstack.scenario import load_scenario, run_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenario_files  # noqa: E402
from scenario_files import SCENARIOS, write  # noqa: E402

HEAD = """\
robot: ur5
initial:
  unit: deg
  joints: {shoulder_lift_joint: -90, elbow_joint: 90, wrist_1_joint: -90, wrist_2_joint: -90}
duration: 0.2
"""
TIMELINE = "timeline:\n  - {t: 0.0, op: push, task: a}\n"


def problems(path: Path) -> dict[str, str]:
    """The file's problems, field -> message."""
    return {p.field: p.message for p in scenario_files.problems(path)}


def test_the_shipped_table_scenario_keeps_the_arm_off_the_table(tmp_path):
    sc = load_scenario(SCENARIOS / "ur5_table.yaml")
    assert set(sc.obstacles) == {"table"} and sc.obstacles["table"].shape == "box"
    run = run_scenario(sc, "smooth")
    avoid, above = run.clearance["avoid"], run.clearance["above"]
    assert avoid.shape == (run.n_steps,) and not np.isnan(avoid).any()  # inf: none in reach
    # 2 cm from the table top, to the linearisation error of a step (tests/python/
    # test_collision_task.py states the bound); it did come within reach of it.
    assert avoid.min() >= -5e-4 and avoid.min() < 0.01
    # The tool above its plane while the bound is in the stack (until its removal at 1.2 s).
    held = run.t < 1.2
    assert above[held].min() >= -1e-4
    # The record round-trips.
    again = Run.load_npz(run.save_npz(tmp_path / "run.npz"))
    np.testing.assert_array_equal(again.clearance["avoid"], avoid)


def test_inequality_tasks_are_built_from_their_keys(tmp_path):
    text = (
        HEAD
        + """\
obstacles:
  ball: {shape: sphere, radius: 0.05, position: [0.5, 0.1, 0.3], links: [wrist_3_link]}
  floor: {shape: halfspace, normal: [0, 0, -1], offset: 0.0}
  post: {shape: capsule, radius: 0.03, length: 0.4, position: [0.3, -0.3, 0.2], rpy_deg: [90, 0, 0]}
tasks:
  a: {type: collision, pairs: obstacles, capacity: 4, safety: 0.01, influence: 0.2, gain: 0.3}
  b:
    type: frame_bound
    frame: tool0
    region: {position: [0.0, 0.0, 0.1]}
    lower: [-.inf, -.inf, 0.0]
    upper: [.inf, .inf, 1.0]
  c: {type: com_polygon, vertices: [[-1, -1], [1, -1], [1, 1], [-1, 1]], margin: 0.1, gain: 2.0}
timeline:
  - {t: 0.0, op: push, task: a}
  - {t: 0.0, op: push, task: b}
  - {t: 0.0, op: push, task: c}
"""
    )
    sc = load_scenario(write(tmp_path, text))
    _, _, tasks, _, _ = sc.build()
    a, b, c = tasks["a"], tasks["b"], tasks["c"]
    assert (a.inequality_dim, a.pairs, a.safety, a.influence, a.gain) == (
        4,
        "obstacles",
        0.01,
        0.2,
        0.3,
    )
    lower, upper = b.position_bounds
    np.testing.assert_array_equal(lower, [-np.inf, -np.inf, 0.0])
    np.testing.assert_array_equal(b.region[:3, 3], [0.0, 0.0, 0.1])
    assert (c.inequality_dim, c.margin, c.gain) == (4, 0.1, 2.0)
    run = run_scenario(sc, "smooth")
    assert set(run.clearance) == {"a", "b", "c"}


@pytest.mark.parametrize(
    ("obstacles", "field", "words"),
    [
        ("{shape: cone, radius: 1}", "obstacles.x.shape", "one of"),
        ("{shape: sphere, radius: -0.1}", "obstacles.x.radius", "> 0"),
        ("{shape: box}", "obstacles.x.size", "missing"),
        ("{shape: box, size: [0.1, 0, 0.1]}", "obstacles.x.size", "> 0"),
        ("{shape: halfspace, normal: [0, 0, 0], offset: 0}", "obstacles.x.normal", "non-zero"),
        (
            "{shape: halfspace, normal: [0, 0, 1], offset: 0, position: [0, 0, 0]}",
            "obstacles.x.position",
            "unknown key",
        ),
        ("{shape: sphere, radius: 0.1, links: [wrist_3_lnk]}", "obstacles.x.links", "wrist_3_link"),
        ("{shape: sphere, radius: 0.1, rpy_deg: [1, 2]}", "obstacles.x.rpy_deg", "3"),
    ],
)
def test_bad_obstacles_are_reported_at_their_field(tmp_path, obstacles, field, words):
    tasks = "tasks:\n  a: {type: collision}\n"
    found = problems(write(tmp_path, HEAD + f"obstacles:\n  x: {obstacles}\n" + tasks + TIMELINE))
    assert field in found, found
    assert words in found[field], found[field]


@pytest.mark.parametrize(
    ("task", "field", "words"),
    [
        ("{type: collision, capacity: 0}", "tasks.a.capacity", ">= 1"),
        ("{type: collision, pairs: world}", "tasks.a.pairs", "obstacles"),
        ("{type: collision, safety: 0.2, influence: 0.1}", "tasks.a", "influence"),
        ("{type: collision, gain: -1}", "tasks.a.gain", "m/s"),
        ("{type: frame_bound, frame: tool0, lower: [0, 0]}", "tasks.a.lower", "3"),
        ("{type: frame_bound, frame: tool00}", "tasks.a.frame", "tool0"),
        (
            "{type: frame_bound, frame: tool0, lower: [0, 0, 1], upper: [1, 1, 0]}",
            "tasks.a",
            "lower",
        ),
        ("{type: com_polygon}", "tasks.a.vertices", "missing"),
        (
            "{type: com_polygon, vertices: [[1, 1], [-1, 1], [1, -1], [-1, -1]]}",
            "tasks.a",
            "convex",
        ),
    ],
)
def test_bad_inequality_tasks_are_reported_at_their_field(tmp_path, task, field, words):
    found = problems(write(tmp_path, HEAD + f"tasks:\n  a: {task}\n" + TIMELINE))
    assert field in found, found
    assert words in found[field], found[field]


def test_obstacles_without_a_collision_task_are_a_warning(tmp_path):
    text = HEAD + "obstacles:\n  x: {shape: sphere, radius: 0.1}\ntasks:\n  a: {type: posture}\n"
    sc = load_scenario(write(tmp_path, text + TIMELINE))
    assert any("collision" in w.message for w in sc.warnings)


def test_obstacles_need_a_robot(tmp_path):
    text = """\
nv: 2
duration: 0.1
obstacles:
  x: {shape: sphere, radius: 0.1}
tasks:
  a: {type: linear, J: [[1, 0]], ref: [1]}
"""
    found = problems(write(tmp_path, text + TIMELINE))
    assert "robot" in found["obstacles"]
