"""Scenario files: loading, checking (file, line, field), building and running."""

from __future__ import annotations

import enum
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import smoothstack
from smoothstack.exceptions import InvalidInputError, ScenarioError
from smoothstack.scenario import STACK_DEFAULTS, Scenario, load_scenario, run_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))

from scenario_files import LINEAR, SCENARIOS, UR5, line_of, one_problem, problems, write  # noqa: E402


@pytest.fixture(scope="module")
def ur5_scenario(tmp_path_factory) -> Scenario:
    return load_scenario(write(tmp_path_factory.mktemp("ur5"), UR5))


# ---------------------------------------------------------------------- loading


def test_load_ur5(ur5_scenario):
    sc = ur5_scenario
    assert sc.robot.name == "ur5" and sc.nv == 6
    assert sc.rate == 100.0 and sc.duration == 1.0
    assert sc.stack["duration"] == 0.2 and sc.stack["damping"] == 1e-3
    assert sc.stack["profile"] == STACK_DEFAULTS["profile"]
    assert list(sc.tasks) == ["tool", "posture"]
    assert [e.op for e in sc.timeline] == ["push", "push"]
    assert "ur5" in sc.summary() and "2 tasks" in sc.summary()


def test_build_ur5(ur5_scenario):
    robot, stack, tasks, ops, q0 = ur5_scenario.build()
    assert isinstance(stack, smoothstack.Stack) and stack.nv == 6 and len(stack) == 0
    assert stack.mode == "smooth" and stack.duration == pytest.approx(0.2)
    np.testing.assert_allclose(np.rad2deg(q0), [0, -90, 90, -90, -90, 0], atol=1e-12)
    tool = tasks["tool"]
    assert tool.dim == 3 and tool.gain == 1.0 and tool.error == "decoupled"
    # The relative target is the pose at q0, 5 cm along world x.
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    start = data.oMf[robot.frame_id("tool0")]
    np.testing.assert_allclose(tool.target.translation, start.translation + [0.05, 0, 0])
    np.testing.assert_allclose(tool.target.rotation, start.rotation)
    # The posture's target is the initial configuration, not the robot's default q0.
    np.testing.assert_allclose(tasks["posture"].target, q0)
    assert [(o.time, o.op, o.target_name) for o in ops] == [
        (0.0, "push", "tool"),
        (0.2, "push", "posture"),
    ]
    assert ur5_scenario.build(mode="classic")[1].mode == "classic"
    assert ur5_scenario.build(damping=0.5)[1].damping == 0.5


def test_build_overrides_are_checked(ur5_scenario):
    with pytest.raises(ScenarioError, match=r"command line: stack\.damping: .*>= 0"):
        ur5_scenario.build(damping=-1.0)
    with pytest.raises(ScenarioError, match=r"stack\.dampng: unknown setting.*'damping'"):
        ur5_scenario.build(dampng=1.0)
    with pytest.raises(ScenarioError, match=r"stack\.mode: unknown value 'smoth'"):
        ur5_scenario.build(mode="smoth")
    with pytest.raises(ScenarioError, match="rate"):
        ur5_scenario.run_length(rate=0.0)
    assert isinstance(ScenarioError("x"), InvalidInputError)


def _other_value(key):
    """A valid value of setting ``key`` other than its default, of its type."""
    default = getattr(smoothstack.stack.DEFAULTS, key)
    if isinstance(default, enum.Enum):
        return next(m.value for m in type(default) if m != default)
    if isinstance(default, bool):
        return not default
    return float(default) + 0.125


@pytest.mark.parametrize("key", sorted(STACK_DEFAULTS))
def test_every_stack_option_is_a_setting(tmp_path, key):
    # Each field of the C++ StackOptions but max_events is a key of 'stack:' and an override,
    # of its default's type, and reaches the stack that build() makes.
    assert key in {n for n in dir(smoothstack._core.StackOptions) if not n.startswith("_")}
    value = _other_value(key)
    path = write(tmp_path, LINEAR.replace("rate: 100\n", f"rate: 100\nstack: {{{key}: {value}}}\n"))
    sc = load_scenario(path)
    assert sc.stack[key] == value and not sc.warnings
    options = sc.build()[1].options
    assert getattr(options, key) == value
    default = STACK_DEFAULTS[key]
    assert getattr(sc.build(**{key: default})[1].options, key) == default
    with pytest.raises(ScenarioError, match=rf"stack\.{key}: expected"):
        sc.settings(**{key: [1]})


def test_old_name_of_duration_is_read_with_a_warning(tmp_path):
    path = write(tmp_path, LINEAR.replace("rate: 100\n", "rate: 100\nstack: {transition: 0.25}\n"))
    sc = load_scenario(path)
    assert sc.stack["duration"] == 0.25 and "transition" not in sc.stack
    [warning] = sc.warnings
    assert warning.field == "stack.transition" and warning.line == line_of(path, "transition")
    assert "old name of 'duration'" in warning.message
    with pytest.warns(FutureWarning, match="old name of 'duration'"):
        assert sc.settings(transition=0.5)["duration"] == 0.5
    both = write(
        tmp_path, LINEAR.replace("rate: 100\n", "rate: 100\nstack: {transition: 1, duration: 2}\n")
    )
    p = one_problem(both)
    assert p.field == "stack.transition" and "give 'duration' only" in p.message


def test_run_ur5_shortened(ur5_scenario):
    run = run_scenario(ur5_scenario, "classic", rate=50, duration=0.3)
    assert run.n_steps == 15 and run.rate == 50
    assert run.meta["mode"] == "classic" and run.meta["robot"] == "ur5"
    assert run.meta["skipped_operations"] == []
    assert run.level["posture"][10] == 1  # pushed at 0.2 s = step 10
    short = run_scenario(ur5_scenario, duration=0.1)
    assert [op["task"] for op in short.meta["skipped_operations"]] == ["posture"]
    assert [op["task"] for op in short.operations] == ["tool"]


def test_file_not_found(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match="nope.yaml: file not found"):
        load_scenario(missing)


# ---------------------------------------------------------------------- robot-free


def test_linear_scenario_matches_direct_stack(tmp_path):
    sc = load_scenario(write(tmp_path, LINEAR))
    robot, stack, tasks, ops, q0 = sc.build()
    assert robot is None and isinstance(tasks["e1"], smoothstack.LinearTask)
    np.testing.assert_array_equal(q0, np.zeros(3))
    run = run_scenario(sc)

    direct = smoothstack.Stack(3, **{"duration": 0.3})
    J1, J2 = np.array([[1.0, 0, 0], [0, 1, 0]]), np.array([[1.0, 0, 0], [0, 0, 1]])
    e1 = smoothstack.LinearTask("e1", J1, np.array([1.0, 1.0]))
    e2 = smoothstack.LinearTask("e2", J2, np.array([2.0, 2.0]))
    qdot = []
    for k in range(100):
        if k == 0:
            direct.push(e1)
            direct.push(e2)
        if k == 50:
            direct.swap("e1", "e2")
        qdot.append(direct.step(0.01))
    np.testing.assert_array_equal(run.qdot, np.array(qdot))
    # Section III: q̇[1|2] = [1 1 2] once both are active, q̇[2|1] = [2 1 2] after the swap.
    np.testing.assert_allclose(run.qdot[45], [1, 1, 2], atol=1e-12)
    np.testing.assert_allclose(run.qdot[-1], [2, 1, 2], atol=1e-12)
    np.testing.assert_allclose(run.q[1:], np.cumsum(run.qdot, axis=0)[:-1] * 0.01, atol=1e-12)
    # The recorded error of a linear task is its residual J q̇ − ė*.
    np.testing.assert_allclose(run.error["e2"][45], [-1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(run.error["e1"][-1], [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(run.task_velocity["e1"][-1], [2.0, 1.0], atol=1e-12)
    assert run.joint_names == ["v0", "v1", "v2"]


def test_linear_scenario_options(tmp_path):
    text = LINEAR.replace("nv: 3\n", "nv: 3\nvariables: [x, y, z]\ninitial: {q: [1, 2, 3]}\n")
    text = text.replace("ref: [2, 2]}", "ref: [2, 2], damping: 0.1}")
    sc = load_scenario(write(tmp_path, text))
    assert sc.variables == ["x", "y", "z"]
    _, _, tasks, _, q0 = sc.build()
    np.testing.assert_array_equal(q0, [1, 2, 3])
    assert tasks["e2"].damping == 0.1
    run = run_scenario(sc, duration=0.05)
    np.testing.assert_array_equal(run.q[0], [1, 2, 3])
    assert run.joint_names == ["x", "y", "z"]


# ---------------------------------------------------------------------- targets and units


def test_rotation_forms_agree(tmp_path):
    rpy = np.array([10.0, -20.0, 30.0])
    R = pin.rpy.rpyToMatrix(*np.deg2rad(rpy))
    quat = pin.Quaternion(R)
    forms = {
        "a": f"rpy_deg: {rpy.tolist()}",
        "b": f"rpy_rad: {np.deg2rad(rpy).tolist()}",
        "c": f"quaternion: {[quat.x, quat.y, quat.z, quat.w]}",
        "d": f"matrix: {R.tolist()}",
    }
    tasks = "".join(
        f"  {k}:\n    type: frame\n    frame: tool0\n    target: {{position: [0.3, 0.1, 0.4], "
        f"{v}}}\n"
        for k, v in forms.items()
    )
    text = f"robot: ur5\nduration: 1\ntasks:\n{tasks}timeline:\n" + "".join(
        f"  - {{t: 0, op: push, task: {k}}}\n" for k in forms
    )
    _, _, built, _, _ = load_scenario(write(tmp_path, text)).build()
    for k in forms:
        np.testing.assert_allclose(built[k].target.rotation, R, atol=1e-9)
        np.testing.assert_allclose(built[k].target.translation, [0.3, 0.1, 0.4])


def test_relative_local_and_world_and_other_task_types(tmp_path):
    text = """\
    robot: ur5
    initial: {joints: {shoulder_lift_joint: -1.2, elbow_joint: 1.0}}
    duration: 1
    tasks:
      local: {type: frame, frame: tool0,
              target: {relative: {translation: [0, 0, 0.1], rpy_deg: [0, 0, 90], frame: local}}}
      world: {type: frame, frame: tool0, target: {relative: {rpy_deg: [0, 0, 90]}}}
      keep: {type: frame, frame: tool0, target: {position: [0.4, 0.0, 0.3]}}
      rel: {type: relative_frame, frame: tool0, reference_frame: shoulder_link,
            target: {relative: {translation: [0.0, 0.02, 0.0]}}, mask: position}
      com: {type: com, mask: xy, target: {relative: {translation: [0.01, 0, 0]}}}
      elbow: {type: joint, joints: {elbow_joint: 45}, unit: deg, gain: 3}
      hold: {type: joint, joints: [wrist_1_joint, wrist_2_joint]}
    timeline:
      - {t: 0, op: push, task: local}
      - {t: 0, op: push, task: world}
      - {t: 0, op: push, task: keep}
      - {t: 0, op: push, name: rel}
      - {t: 0, op: push, task: com}
      - {t: 0, op: insert, task: elbow, level: 0}
      - {t: 0.5, op: push, task: hold}
      - {t: 0.6, op: move, task: hold, level: 0}
      - {t: 0.7, op: clear}
    """
    robot, _, t, _, q0 = load_scenario(write(tmp_path, text)).build()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    start = data.oMf[robot.frame_id("tool0")]
    rz = pin.rpy.rpyToMatrix(0, 0, np.pi / 2)
    expected_local = start * pin.SE3(rz, np.array([0, 0, 0.1]))
    np.testing.assert_allclose(
        t["local"].target.homogeneous, expected_local.homogeneous, atol=1e-12
    )
    np.testing.assert_allclose(t["world"].target.rotation, rz @ start.rotation, atol=1e-12)
    np.testing.assert_allclose(t["world"].target.translation, start.translation)
    np.testing.assert_allclose(t["keep"].target.rotation, start.rotation)  # kept
    shoulder = data.oMf[robot.frame_id("shoulder_link")]
    rel = shoulder.actInv(start)
    np.testing.assert_allclose(t["rel"].target.translation, rel.translation + [0, 0.02, 0])
    assert t["rel"].dim == 3
    com = pin.centerOfMass(robot.model, robot.model.createData(), q0)
    np.testing.assert_allclose(t["com"].target, com + [0.01, 0, 0])
    assert t["com"].dim == 2
    np.testing.assert_allclose(t["elbow"].target, [np.pi / 4])
    assert t["elbow"].gain == 3.0
    np.testing.assert_allclose(t["hold"].target, q0[3:5])


def test_yaml_details(tmp_path):
    # 1e-6 is a string in YAML 1.1; merge keys; 'name' alias of 'task'.
    text = """\
    nv: 2
    duration: 1
    stack: {compatibility_tolerance: 1e-6, damping: 1e-3}
    base: &base {type: linear, J: [[1, 0]]}
    """
    path = write(tmp_path, text)
    found = problems(path)
    assert any("base" in p.field and "unknown key" in p.message for p in found)
    text = """\
    nv: 2
    duration: 1
    stack: {compatibility_tolerance: 1e-6, damping: 1e-3}
    tasks:
      a: &lin {type: linear, J: [[1, 0]], ref: [1]}
      b: {<<: *lin, ref: [2]}
    timeline:
      - {t: 0, op: push, name: a}
      - {t: 0, op: push, name: b}
    """
    sc = load_scenario(write(tmp_path, text))
    assert sc.stack["compatibility_tolerance"] == 1e-6 and sc.stack["damping"] == 1e-3
    np.testing.assert_array_equal(sc.build()[2]["b"].ref, [2.0])


def test_unused_task_is_a_warning(tmp_path):
    text = LINEAR.replace("  e2: {", "  spare: {type: linear, J: [[0, 0, 1]], ref: [0]}\n  e2: {")
    sc = load_scenario(write(tmp_path, text))
    assert [w.field for w in sc.warnings] == ["tasks.spare"]


# ---------------------------------------------------------------------- problems


def test_problem_has_file_line_field(tmp_path):
    path = write(tmp_path, UR5.replace("    gain: 1.0\n", "    gain: -1.0\n"))
    p = one_problem(path)
    assert p.file == str(path) and p.field == "tasks.tool.gain"
    assert p.line == line_of(path, "gain: -1.0")
    assert ">= 0" in p.message and "1/s" in p.message
    assert str(p).startswith(f"{path}:{p.line}: tasks.tool.gain: ")


def test_all_problems_listed(tmp_path):
    text = UR5.replace("rate: 100", "rate: fast").replace("    gain: 0.5", "    gian: 0.5")
    text = text.replace("frame: tool0", "frame: tool1")
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    fields = [p.field for p in info.value.problems]
    # The frame is checked once the schema is valid (it needs the robot).
    assert fields == ["rate", "tasks.posture.gian"]
    message = str(info.value)
    assert message.startswith(f"{path}: 2 problems:")
    assert f"{path}:{line_of(path, 'rate: fast')}: rate: expected a rate > 0 [Hz]" in message
    assert "did you mean 'gain'" in message


@pytest.mark.parametrize(
    ("old", "new", "needle", "field", "words"),
    [
        ("robot: ur5", "robot: ur55", "robot: ur55", "robot", ["closest matches", "'ur5'"]),
        ("frame: tool0", "frame: tool1", "frame: tool1", "tasks.tool.frame", ["'tool0'"]),
        ("type: frame", "type: frames", "type: frames", "tasks.tool.type", ["'frame'"]),
        ("elbow_joint: 90", "elbow: 90", "elbow: 90", "initial.joints.elbow", ["elbow_joint"]),
        (
            "elbow_joint: 90",
            "elbow_joint: 900",
            "elbow_joint: 900",
            "initial.joints.elbow_joint",
            ["outside the limits"],
        ),
        ("unit: deg", "unit: degree", "unit: degree", "initial.unit", ["'deg'"]),
        ("mask: xyz", "mask: zx", "mask: zx", "tasks.tool.mask", ["in that order", "axis names"]),
        ("mask: xyz", "mask: 3", "mask: 3", "tasks.tool.mask", ["string of axes"]),
        ("error: decoupled", "error: log3", "error: log3", "tasks.tool.error", ["log6"]),
        (
            "{translation: [0.05, 0.0, 0.0]}",
            "{translation: [0.05, 0.0]}",
            "translation:",
            "tasks.tool.target.relative.translation",
            ["list of 3", "[m]"],
        ),
        (
            "{translation: [0.05, 0.0, 0.0]}",
            "{translation: [0.05, 0, 0], rpy: [0, 0, 1]}",
            "rpy:",
            "tasks.tool.target.relative.rpy",
            ["rpy_deg"],
        ),
        ("duration: 0.2", "duration: -0.2", "duration: -0.2", "stack.duration", [">= 0", "s"]),
        ("duration: 0.2", "profile: cubic", "profile", "stack.profile", ["smoothstep"]),
        ("duration: 1.0", "duration: 0", "duration: 0", "duration", ["> 0"]),
        ("rate: 100", "rate: [100]", "rate:", "rate", ["a rate"]),
        ("task: posture}", "task: postur}", "postur}", "timeline[1].task", ["'posture'"]),
        (
            "op: push, task: posture",
            "op: pop, task: posture",
            "op: pop",
            "timeline[1].op",
            ["push"],
        ),
        ("t: 0.2", "t: -0.2", "t: -0.2", "timeline[1].t", [">= 0"]),
        (
            "{t: 0.2, op: push, task: posture}",
            "{t: 0.2, op: push, task: posture, duration: -1}",
            "duration: -1",
            "timeline[1].duration",
            [">= 0"],
        ),
        (
            "{t: 0.2, op: push, task: posture}",
            "{t: 0.2, op: push, task: posture, level: 0}",
            "level: 0",
            "timeline[1].level",
            ["unknown key for 'push'"],
        ),
    ],
)
def test_single_problem(tmp_path, old, new, needle, field, words):
    assert old in UR5
    path = write(tmp_path, UR5.replace(old, new, 1))
    p = one_problem(path)
    assert p.field == field, str(p)
    assert p.line == line_of(path, needle), str(p)
    for word in words:
        assert word in p.message, str(p)


@pytest.mark.parametrize(
    ("timeline", "index", "field", "words"),
    [
        # not in the stack at that time
        (
            "  - {t: 0.0, op: push, task: e1}\n  - {t: 0.0, op: push, task: e2}\n"
            "  - {t: 0.2, op: remove, task: e1}\n  - {t: 0.4, op: swap, task: e1, other: e2}\n",
            4,
            "timeline[3].task",
            ["no task 'e1' in the stack at t = 0.4 s", "left the stack at t = 0.2 s"],
        ),
        (
            "  - {t: 0.0, op: push, task: e1}\n  - {t: 0.1, op: push, task: e1}\n",
            2,
            "timeline[1].task",
            ["already in the stack"],
        ),
        (
            "  - {t: 0.0, op: push, task: e1}\n  - {t: 0.1, op: insert, task: e2, level: 2}\n",
            2,
            "timeline[1].level",
            ["level 2 out of range [0, 1]", "at t = 0.1 s"],
        ),
        (
            "  - {t: 0.0, op: push, task: e1}\n  - {t: 0.1, op: move, task: e1, level: 1}\n",
            2,
            "timeline[1].level",
            ["level 1 out of range [0, 0]"],
        ),
        (
            "  - {t: 0.0, op: push, task: e1}\n  - {t: 0.1, op: clear}\n"
            "  - {t: 0.2, op: remove, task: e1}\n",
            3,
            "timeline[2].task",
            ["no task 'e1' in the stack", "left the stack at t = 0.1 s"],
        ),
        (
            "  - {t: 0.0, op: push, task: e1}\n  - {t: 0.0, op: push, task: e2}\n"
            "  - {t: 0.1, op: swap, task: e1, other: e1}\n",
            3,
            "timeline[2].other",
            ["itself"],
        ),
        # times
        (
            "  - {t: 0.5, op: push, task: e1}\n  - {t: 0.2, op: push, task: e2}\n",
            2,
            "timeline[1].t",
            ["out of order"],
        ),
        (
            "  - {t: 0.0, op: push, task: e1}\n  - {t: 1.0, op: push, task: e2}\n",
            2,
            "timeline[1].t",
            ["beyond the duration (1 s)"],
        ),
        # shape
        ("  - {t: 0.0, op: swap, task: e1}\n", 1, "timeline[0].other", ["missing field"]),
        ("  - {op: push, task: e1}\n", 1, "timeline[0].t", ["missing field"]),
        ("  - push e1\n", 1, "timeline[0]", ["expected an operation"]),
    ],
)
def test_timeline_problems(tmp_path, timeline, index, field, words):
    head = LINEAR.split("timeline:\n")[0]
    path = write(tmp_path, head + "timeline:\n" + timeline)
    p = one_problem(path)
    assert p.field == field, str(p)
    assert p.line == line_of(path, "timeline:") + index, str(p)
    for word in words:
        assert word in p.message, str(p)


@pytest.mark.parametrize(
    ("text", "field", "words"),
    [
        (
            "duration: 1\ntasks: {a: {type: linear, J: [[1]], ref: [1]}}\n"
            "timeline: [{t: 0, op: push, task: a}]\n",
            "nv",
            ["missing field", "'nv'"],
        ),
        (
            "nv: 2\ntasks: {a: {type: linear, J: [[1, 0]], ref: [1]}}\n"
            "timeline: [{t: 0, op: push, task: a}]\n",
            "duration",
            ["missing field"],
        ),
        (
            "nv: 2\nduration: 1\ntasks: {a: {type: frame, frame: f}}\n"
            "timeline: [{t: 0, op: push, task: a}]\n",
            "tasks.a.type",
            ["needs a robot"],
        ),
        (
            "nv: 2\nduration: 1\ntasks: {a: {type: linear, J: [[1, 0, 0]], ref: [1]}}\n"
            "timeline: [{t: 0, op: push, task: a}]\n",
            "tasks.a.J",
            ["nv = 2"],
        ),
        (
            "nv: 2\nduration: 1\ntasks: {a: {type: linear, J: [[1, 0]], ref: [1, 2]}}\n"
            "timeline: [{t: 0, op: push, task: a}]\n",
            "tasks.a.ref",
            ["list of 1"],
        ),
        (
            "nv: 2\nduration: 1\ntasks: {a: {J: [[1, 0]], ref: [1]}}\n"
            "timeline: [{t: 0, op: push, task: a}]\n",
            "tasks.a.type",
            ["missing field"],
        ),
        (
            "nv: 2\nduration: 1\ntasks: {a: {type: linear, J: [[1, 0]], ref: [1], gain: 1}}\n"
            "timeline: [{t: 0, op: push, task: a}]\n",
            "tasks.a.gain",
            ["unknown key"],
        ),
        ("nv: 2\nnv: 3\n", "nv", ["duplicate key"]),
        (
            "nv: 2\nduration: 1\ntasks: {a: {type: linear, J: [[1, 0]], ref: [1]}}\n"
            "timeline: [{t: 0, op: push, task: a}]\nreport: {velocity_task: b}\n",
            "report.velocity_task",
            ["unknown task"],
        ),
        (
            "nv: 2\nduration: 1\ntasks: {a: {type: linear, J: [[1, 0]], ref: [1]}}\n"
            "timeline: [{t: 0, op: push, task: a}]\nstack: {mode: smoth}\n",
            "stack.mode",
            ["did you mean 'smooth'"],
        ),
    ],
)
def test_robot_free_problems(tmp_path, text, field, words):
    path = write(tmp_path, text)
    found = problems(path)
    match = [p for p in found if p.field == field]
    assert match, [str(p) for p in found]
    for word in words:
        assert word in match[0].message, str(match[0])
    assert match[0].line is not None


def test_yaml_syntax_error(tmp_path):
    path = write(tmp_path, "nv: 2\ntasks:\n  a: {type: linear\ntimeline: []\n")
    with pytest.raises(ScenarioError, match=rf"{path}:\d+: YAML syntax error"):
        load_scenario(path)
    path = write(tmp_path, "")
    with pytest.raises(ScenarioError, match="empty"):
        load_scenario(path)
    path = write(tmp_path, "- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="expected a mapping of sections"):
        load_scenario(path)


def test_urdf_robot(tmp_path):
    from smoothstack.robot import Robot

    urdf = Robot.from_example("ur5").urdf_path
    text = UR5.replace("robot: ur5", f"robot: {{urdf: {urdf}}}")
    sc = load_scenario(write(tmp_path, text))
    urdf = str(Path(urdf).resolve())
    assert sc.robot.nv == 6 and sc.robot_spec.urdf == urdf
    run = run_scenario(sc, duration=0.05)
    assert "robot" not in run.meta and run.meta["urdf"] == urdf
    path = write(tmp_path, UR5.replace("robot: ur5", "robot: {urdf: missing/ur5.urdf}"))
    p = one_problem(path)
    assert p.field == "robot.urdf" and "relative to the scenario file" in p.message
    assert p.line == 1


# ---------------------------------------------------------------------- shipped scenarios


@pytest.fixture(scope="module")
def paper_scenario() -> Scenario:
    return load_scenario(SCENARIOS / "paper_talos.yaml")


# Section VI of the paper on TALOS: the frame, target (position [m], world rpy [rad]) and
# interval in the stack of each task; the waist is held at its initial pose throughout.
PAPER_TASKS = {
    "waist": ("base_link", None, None),
    "head": ("rgbd_link", (0.1220, -0.0178, 1.6155), (0.1693, 0.2925, 0.5350)),
    "right_hand": ("gripper_right_base_link", (0.5113, -0.3177, 0.7203), (0.4259, 0.1897, 3.1294)),
    "left_hand": ("gripper_left_base_link", (0.5113, 0.3177, 0.7203), (0.4259, -0.1897, 0.0122)),
}


def test_paper_scenario_is_the_paper_experiment(paper_scenario):
    sc = paper_scenario
    assert sc.robot_spec.example == "talos" and sc.initial == {"configuration": "half_sitting"}
    assert sc.rate == 500.0 and sc.duration == 5.0
    assert sc.report == {"joint": "torso_1_joint", "velocity_task": "left_hand"}
    robot, stack, tasks, ops, q0 = sc.build()
    np.testing.assert_array_equal(q0, robot.configurations["half_sitting"])
    assert (stack.duration, stack.profile, stack.damping) == (0.3, "smoothstep", 1e-2)
    assert (stack.mode, stack.strategy, stack.method) == ("smooth", "sequential", "blend")
    assert list(tasks) == list(PAPER_TASKS)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    for name, (frame, position, rpy) in PAPER_TASKS.items():
        task = tasks[name]
        assert (task.frame, task.gain, task.error, task.dim) == (frame, 2.0, "log6", 6)
        start = data.oMf[robot.frame_id(frame)]
        np.testing.assert_array_equal(
            task.target.translation, start.translation if position is None else position
        )
        rotation = start.rotation if rpy is None else pin.rpy.rpyToMatrix(*rpy)
        np.testing.assert_allclose(task.target.rotation, rotation, rtol=0, atol=1e-15)
    run = run_scenario(sc, "classic", rate=100, duration=0.1)
    assert run.meta["chest_joint"] == "torso_1_joint" and run.meta["robot"] == "talos"


# The velocity-level scenarios (a torque scenario has its own tests: test_torque.py).
VELOCITY_SCENARIOS = sorted(
    p for p in SCENARIOS.glob("*.yaml") if "formulation: torque" not in p.read_text()
)


@pytest.mark.parametrize("path", VELOCITY_SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_load(path):
    sc = load_scenario(path)
    assert not sc.warnings
    assert sc.timeline and sc.tasks


def test_docs_first_example_validates(tmp_path):
    docs = (SCENARIOS.parent / "docs" / "scenarios.md").read_text(encoding="utf-8")
    block = docs.split("## A first example", 1)[1].split("```yaml\n", 1)[1].split("```", 1)[0]
    sc = load_scenario(write(tmp_path, block))
    assert sc.title == "UR5 reach" and [e.op for e in sc.timeline] == ["push", "insert", "remove"]
