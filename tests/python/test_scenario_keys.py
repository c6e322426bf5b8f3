"""Scenario files: robot-free bounds, and every key of every table read (file, line, field)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import smoothstack
from smoothstack.exceptions import ScenarioError
from smoothstack.scenario import load_scenario, run_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scenario_files import LINEAR, UR5, line_of, one_problem, write  # noqa: E402

# ---------------------------------------------------------------------- robot-free bounds


def test_robot_free_bounds_are_read_and_applied(tmp_path):
    # e1 asks q̇0 = 1; the upper bound 0.25 on variable 0 holds it there, .inf is no bound.
    text = LINEAR + "limits: {lower: [-.inf, -.inf, -.inf], upper: [0.25, .inf, .inf]}\n"
    sc = load_scenario(write(tmp_path, text))
    lower, upper = sc.bounds
    np.testing.assert_array_equal(lower, np.full(3, -np.inf))
    np.testing.assert_array_equal(upper, [0.25, np.inf, np.inf])
    run = run_scenario(sc, "classic")
    assert np.max(run.qdot[:, 0]) <= 0.25 + 1e-12
    assert np.any(run.saturation[:, 0] == 1)
    # One side alone: the other is unbounded.
    lower, upper = load_scenario(write(tmp_path, LINEAR + "limits: {upper: [1, 2, 3]}\n")).bounds
    np.testing.assert_array_equal(lower, np.full(3, -np.inf))
    np.testing.assert_array_equal(upper, [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    ("limits", "field", "words"),
    [
        ("{upper: [1, 2]}", "limits.upper", ["list of 3 numbers", "rad/s or m/s"]),
        ("{upper: 1}", "limits.upper", ["list of 3 numbers"]),
        ("{lower: [0, x, 0]}", "limits.lower[1]", ["[rad/s or m/s]", "got str 'x'"]),
        ("{lower: [0, .nan, 0]}", "limits.lower[1]", ["finite"]),
        ("{lower: [0, inf, 0]}", "limits.lower[1]", ["finite"]),  # text, not YAML's .inf
        ("{lower: [0, 3, 0], upper: [1, 2, 3]}", "limits", ["lower > upper at index 1"]),
        ("{margin: 0.1}", "limits.margin", ["unknown key", "lower, upper"]),
    ],
)
def test_robot_free_bad_bounds(tmp_path, limits, field, words):
    path = write(tmp_path, LINEAR + f"limits: {limits}\n")
    p = one_problem(path)
    assert p.field == field, str(p)
    assert p.line == line_of(path, "limits:"), str(p)
    for word in words:
        assert word in p.message, str(p)


# ---------------------------------------------------------------------- keys read by table


def test_urdf_robot_keys(tmp_path):
    from smoothstack.robot import Robot

    urdf = Robot.from_example("ur5").urdf_path
    (tmp_path / "meshes").mkdir()
    spec = f"{{urdf: {urdf}, package_dirs: meshes, free_flyer: false}}"
    sc = load_scenario(write(tmp_path, UR5.replace("robot: ur5", f"robot: {spec}")))
    assert sc.robot_spec.package_dirs == (str((tmp_path / "meshes").resolve()),)
    assert sc.robot_spec.free_flyer is False
    spec = f"{{urdf: {urdf}, package_dirs: [meshes, /opt/x]}}"
    sc = load_scenario(write(tmp_path, UR5.replace("robot: ur5", f"robot: {spec}")))
    assert sc.robot_spec.package_dirs == (str((tmp_path / "meshes").resolve()), "/opt/x")
    assert sc.robot_spec.reference == "half_sitting"  # the default
    for value, field, words in [
        ("package_dirs: 3", "robot.package_dirs", ["list of directories", "int 3"]),
        ("package_dirs: [meshes, 3]", "robot.package_dirs[1]", ["a directory"]),
        ("free_flyer: 1", "robot.free_flyer", ["true or false"]),
        ("srdf: none.srdf", "robot.srdf", ["file not found"]),
        ("reference: home", "robot.reference", ["unknown reference configuration 'home'"]),
    ]:
        text = UR5.replace("robot: ur5", f"robot: {{urdf: {urdf}, {value}}}")
        p = one_problem(write(tmp_path, text))
        assert p.field == field and p.line == 1, str(p)
        for word in words:
            assert word in p.message, str(p)


def test_com_targets(tmp_path):
    base = UR5.replace("  posture:\n", "  com: {type: com, TARGET}\n  posture:\n")
    base = base.replace("task: posture}", "task: posture}\n  - {t: 0.3, op: push, task: com}")
    for target, expected in [
        ("target: {position: [0.1, 0.2, 0.3]}", ("absolute", [0.1, 0.2, 0.3])),
        ("target: {relative: {translation: [0, 0, 0.1]}}", ("relative", [0, 0, 0.1])),
    ]:
        sc = load_scenario(write(tmp_path, base.replace("TARGET", target)))
        kind, vector = sc.tasks["com"].params["target"]
        assert kind == expected[0] and vector.tolist() == expected[1]
    for target, field, words in [
        ("target: {}", "tasks.com.target.position", ["missing field in a CoM target"]),
        ("target: {position: [0, 1]}", "tasks.com.target.position", ["list of 3 numbers [m]"]),
        ("target: {relative: {}}", "tasks.com.target.relative.translation", ["missing field"]),
        ("target: {relative: 1}", "tasks.com.target.relative", ["a relative target"]),
        (
            "target: {relative: {translation: [0, 0, 1]}, position: [0, 0, 1]}",
            "tasks.com.target.position",
            ["cannot be combined with 'relative'"],
        ),
    ]:
        p = one_problem(write(tmp_path, base.replace("TARGET", target)))
        assert p.field == field, str(p)
        for word in words:
            assert word in p.message, str(p)


@pytest.mark.parametrize(
    ("variables", "words"),
    [
        ("[a, b]", ["list of 3 names"]),
        ("[a, b, 3]", ["list of 3 names"]),
        ("x", ["list of 3 names"]),
        ("[a, b, a]", ["distinct names"]),
    ],
)
def test_bad_variables(tmp_path, variables, words):
    path = write(tmp_path, LINEAR + f"variables: {variables}\n")
    p = one_problem(path)
    assert p.field == "variables" and p.line == line_of(path, "variables:"), str(p)
    for word in words:
        assert word in p.message, str(p)
    sc = load_scenario(write(tmp_path, LINEAR + "variables: [a, b, c]\n"))
    assert sc.variables == ["a", "b", "c"]


@pytest.mark.parametrize("kind", smoothstack.scenario.TASK_TYPES)
def test_every_allowed_task_key_is_read(tmp_path, kind):
    """The keys a task type allows are the keys it reads: one table gives both.

    The allowed keys come from the "unknown key" message; each of them, given a value of
    no valid type, must be refused for its value (a problem at that field, not an unknown
    key), except the free-text ``description`` and the ``type`` itself.
    """
    head = "robot: ur5\n" if kind != "linear" else "nv: 2\n"
    timeline = "timeline:\n  - {t: 0.0, op: push, task: a}\n"
    with pytest.raises(ScenarioError) as err:
        load_scenario(
            write(
                tmp_path,
                f"{head}duration: 1.0\ntasks:\n  a: {{type: {kind}, bogus: 1}}\n{timeline}",
            )
        )
    (unknown,) = [p for p in err.value.problems if p.field == "tasks.a.bogus"]
    allowed = unknown.message.split("expected one of: ")[1].split(", ")
    assert allowed[0] == "type" and allowed[-1] == "description"
    for key in allowed[1:-1]:
        others = "".join(f", {k}: [[1, 0]]" for k in ("J", "ref") if kind == "linear" and k != key)
        text = (
            f"{head}duration: 1.0\ntasks:\n  a: {{type: {kind}, {key}: [[[]]]{others}}}\n{timeline}"
        )
        with pytest.raises(ScenarioError) as err:
            load_scenario(write(tmp_path, text))
        fields = [p.field for p in err.value.problems if "unknown key" not in p.message]
        assert any(f.startswith(f"tasks.a.{key}") for f in fields), (key, str(err.value))
