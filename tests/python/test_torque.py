"""The torque-level experiment: TALOS torque-controlled in MuJoCo, classic vs smooth.

A short schedule (the scenario file's, compressed): a hand task inserted, the CoM moved over the
right sole, the left contact released, the foot lifted and put back, the contact made again.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from smoothstack import torque
from smoothstack.exceptions import InvalidInputError, ScenarioError, UnknownNameError

pytest.importorskip("yaml")
pytest.importorskip("mujoco")

from smoothstack.report import write_report  # noqa: E402 - needs the app extra
from smoothstack.runner import Operation, Run  # noqa: E402
from smoothstack.scenario.torque import load_torque_scenario, run_torque_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]

SHORT = """
formulation: torque
robot: talos
rate: {rate}
duration: 3.0
simulator: {{timestep: 0.0005}}
stack: {{duration: 0.2, damping: 1.0e-6}}
contacts: {{left_foot: left_sole_link, right_foot: right_sole_link}}
tasks:
  com: {{type: com, kp: 40, kd: 13}}
  waist: {{type: frame, frame: base_link, mask: [false, false, true, true, true, true], kp: 60,
          kd: 16}}
  chest: {{type: frame, frame: torso_2_link, mask: angular, kp: 60, kd: 16}}
  right_hand: {{type: frame, frame: gripper_right_base_link, kp: 30, kd: 11, damping: 1.0e-3,
               offset: {{position: [0.08, 0.0, 0.04]}}}}
  left_foot: {{type: frame, frame: left_sole_link, kp: 100, kd: 20, damping: 1.0e-3}}
  posture: {{type: posture, kp: 10, kd: 6}}
timeline:
  - {{t: 0.0, op: push, task: com, duration: 0}}
  - {{t: 0.0, op: push, task: waist, duration: 0}}
  - {{t: 0.0, op: push, task: chest, duration: 0}}
  - {{t: 0.0, op: push, task: posture, duration: 0}}
  - {{t: 0.1, op: insert, task: right_hand, level: 3}}
  - {{t: 0.2, op: target, task: com, offset: [0.0, -0.05, 0.0], over: 1.2}}
  - {{t: 0.8, op: insert, task: left_foot, level: 3}}
  - {{t: 1.5, op: release, contact: left_foot}}
  - {{t: 1.8, op: target, task: left_foot, offset: [0.0, 0.0, 0.03], over: 0.3}}
  - {{t: 2.2, op: target, task: left_foot, offset: [0.0, 0.0, -0.03], over: 0.3}}
  - {{t: 2.6, op: make, contact: left_foot}}
"""


def scenario(tmp_path, rate=1000):
    path = tmp_path / f"short_{rate}.yaml"
    path.write_text(SHORT.format(rate=rate))
    return load_torque_scenario(path)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("torque")
    out = {}
    for rate in (1000, 2000):
        sc = scenario(tmp, rate)
        out[rate] = {mode: run_torque_scenario(sc, mode) for mode in ("smooth", "classic")}
    return out, scenario(tmp)


def window_jump(run, t0, t1):
    dtau = np.abs(np.diff(run.signals["tau"], axis=0)).max(axis=1)
    keep = (run.t[1:] >= t0) & (run.t[1:] <= t1)
    return float(dtau[keep].max())


def test_smooth_stands_on_one_foot_and_the_contact_force_goes_continuously_to_zero(runs):
    out, _ = runs
    run = out[1000]["smooth"]
    assert run.formulation == "torque" and not run.meta["fell"]
    assert run.t[-1] > 2.99
    left = run.signals["force"][:, 2]  # the left sole's commanded normal force (fx, fy, fz, ...)
    t = run.t
    before = left[(t > 1.4) & (t < 1.5)].mean()
    assert before > 50.0  # the left foot carries a share of the weight when it is released
    released = left[(t > 1.75) & (t < 2.55)]
    assert np.abs(released).max() < 1e-6 * before + 1e-9  # no force once released
    ramp = left[(t >= 1.5) & (t <= 1.75)]
    assert np.abs(np.diff(ramp)).max() < 0.1 * before  # no step on the way down
    # The foot leaves the floor in the simulator, and lands again.
    measured = run.signals["wrench:left_foot"][:, 2]
    assert np.abs(measured[(t > 2.0) & (t < 2.15)]).max() < 1.0
    assert measured[t > 2.9].mean() > 50.0


def test_the_torque_jumps_of_classic_are_not_those_of_smooth(runs):
    out, _ = runs
    checked = 0
    for t0, t1 in ((0.1, 0.7), (1.5, 1.75), (2.6, 2.85)):  # insertion, release, make
        smooth = window_jump(out[1000]["smooth"], t0, t1)
        smooth_half = window_jump(out[2000]["smooth"], t0, t1)
        if out[1000]["classic"].t[-1] < t1 or out[2000]["classic"].t[-1] < t1:
            continue  # classic fell before it
        classic = window_jump(out[1000]["classic"], t0, t1)
        classic_half = window_jump(out[2000]["classic"], t0, t1)
        assert classic > 5.0 * smooth, (t0, classic, smooth)
        assert smooth_half / smooth < 0.7, (t0, smooth, smooth_half)  # halves with the period
        assert classic_half / classic > 0.8, (t0, classic, classic_half)  # a jump stays a jump
        checked += 1
    assert checked >= 2  # classic stood at least through the insertion and the release


def test_the_report_is_written(runs, tmp_path):
    out, sc = runs
    index = write_report(tmp_path / "report", out[1000], title="<i>short</i>", replay=False)
    assert "&lt;i&gt;short&lt;/i&gt;" in index.read_text() and "<i>" not in index.read_text()
    metrics = json.loads((tmp_path / "report" / "metrics.json").read_text())
    assert set(metrics) == {"smooth", "classic"}
    assert metrics["smooth"]["fell"] is False
    ops = [op["op"] for op in metrics["smooth"]["operations"]]
    assert ops == ["push"] * 4 + ["insert", "insert", "release", "make"]
    # Each operation's jump is the run's largest per-step |Δτ|∞ from its request to the next
    # operation's (targets excepted), recomputed here from the torques.
    changes = [e.time for e in sc.timeline if e.op != "target"]
    for mode, run in out[1000].items():
        dtau = np.abs(np.diff(run.signals["tau"], axis=0)).max(axis=1)
        for op in metrics[mode]["operations"]:
            later = [t for t in changes if t > op["t"] + 1e-9]
            end = later[0] if later else np.inf
            window = (run.t[1:] >= op["t"] - 1e-9) & (run.t[1:] < end - 1e-9)
            assert op["jump"] == pytest.approx(dtau[window].max(), rel=1e-12), (mode, op)
    # What the report is for: classic jumps at the hand's insertion, smooth does not.
    insertion = {m: metrics[m]["operations"][4] for m in metrics}
    assert insertion["smooth"]["op"] == "insert" and insertion["smooth"]["name"] == "right_hand"
    assert insertion["classic"]["jump"] > 5.0 * insertion["smooth"]["jump"]
    for name in ("torques.png", "forces.png", "com.png", "jumps.png"):
        assert (tmp_path / "report" / name).stat().st_size > 1000
        assert f'<img src="{name}"' in index.read_text()
    # The summary table has one row per run, with metrics.json's numbers.
    cell = r"<td[^>]*>([^<]*)</td>"
    rows = re.findall(r"<tr><td[^>]*>(\w+)</td>" + cell + cell, index.read_text())
    assert {mode: float(largest) for mode, _, largest in rows} == pytest.approx(
        {mode: m["largest_jump"] for mode, m in metrics.items()}, rel=1e-2
    )


def test_the_scenario_file_loads():
    sc = load_torque_scenario(ROOT / "scenarios" / "talos_torque.yaml")
    assert set(sc.contacts) == {"left_foot", "right_foot"}
    assert [e.op for e in sc.timeline].count("release") == 1


@pytest.mark.parametrize(
    "change, field",
    [
        ("formulation: torque", "formulation"),
        ("op: release, contact: left_foot", "timeline[7].contact"),
        ("op: insert, task: right_hand", "timeline[4].task"),
        ("type: com", "tasks.com.type"),
        ("rate: {rate}", "rate"),
        ("stack: {{duration: 0.2,", "stack.duration"),
    ],
)
def test_bad_files_are_refused_at_their_line(tmp_path, change, field):
    bad = {
        "formulation: torque": "formulation: velocity",
        "op: release, contact: left_foot": "op: release, contact: nose",
        "op: insert, task: right_hand": "op: insert, task: tail",
        "type: com": "type: spin",
        "rate: {rate}": "rate: -5",
        "stack: {{duration: 0.2,": "stack: {{duration: -0.2,",
    }[change]
    path = tmp_path / "bad.yaml"
    path.write_text(SHORT.replace(change, bad).format(rate=1000))
    with pytest.raises(ScenarioError) as err:
        load_torque_scenario(path)
    problems = err.value.problems
    assert any(p.field == field and p.line is not None for p in problems), problems


def refused(tmp_path, *changes):
    """The problems of SHORT with each (old, new) change made, by field."""
    text = SHORT
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "bad.yaml"
    path.write_text(text.format(rate=1000))
    with pytest.raises(ScenarioError) as err:
        load_torque_scenario(path)
    lines = path.read_text().splitlines()
    for p in err.value.problems:
        assert p.file == str(path)
    return {p.field: p for p in err.value.problems}, lines


@pytest.mark.parametrize(
    "old, new, field, words",
    [
        ("rate: {rate}", "rate: fast", "rate", "expected a rate > 0 [Hz], got str 'fast'"),
        ("op: release, contact: left_foot", "op: release", "timeline[7].contact", "is required"),
        (
            "op: release, contact: left_foot",
            "op: release, contact: nose",
            "timeline[7].contact",
            "unknown value 'nose'",
        ),
        ("kd: 20, damping", "kd: 20, dampng", "tasks.left_foot.dampng", "did you mean 'damping'"),
        (
            "position: [0.08, 0.0, 0.04]",
            "position: [0.08, 0.0]",
            "tasks.right_hand.offset.position",
            "a list of 3 numbers [m], got a list of 2",
        ),
        ("kp: 10, kd: 6", "kp: 10, kd: -6", "tasks.posture.kd", "expected a gain >= 0 [1/s]"),
        (
            "level: 3}}\n  - {{t: 0.2",
            "level: 1.5}}\n  - {{t: 0.2",
            "timeline[4].level",
            "expected a level >= 0, got float 1.5",
        ),
        (
            "stack: {{duration: 0.2,",
            "stack: {{profile: wobbly, duration: 0.2,",
            "stack.profile",
            "unknown value 'wobbly'",
        ),
        ("mask: angular", "mask: sideways", "tasks.chest.mask", "axis names"),
    ],
)
def test_a_bad_field_is_named_with_its_line_and_what_was_expected(tmp_path, old, new, field, words):
    problems, lines = refused(tmp_path, (old, new))
    assert field in problems, problems
    p = problems[field]
    assert words in p.message, p
    # The line is the one of the changed text (all of SHORT's flow mappings are on one line).
    text = new.split("\n")[0].replace("{{", "{").replace("}}", "}")
    assert text in lines[p.line - 1], (p, lines[p.line - 1])


@pytest.mark.parametrize("mask", ["angular", "rpy", "rotation", "[rx, ry, rz]", "roll pitch yaw"])
def test_masks_read_as_the_velocity_levels_do(tmp_path, mask):
    """One mask dialect for both formulations (smoothstack.tasks.parse_mask)."""
    text = SHORT.replace("mask: angular", f"mask: {mask}")
    path = tmp_path / "masks.yaml"
    path.write_text(text.format(rate=1000))
    chest = load_torque_scenario(path).tasks["chest"]
    assert chest.mask == (False, False, False, True, True, True)


def test_every_problem_of_a_file_is_reported_at_once(tmp_path):
    problems, _ = refused(
        tmp_path,
        ("rate: {rate}", "rate: -5"),
        ("type: com", "type: spin"),
        ("op: release, contact: left_foot", "op: release, contact: nose"),
        ("simulator: {{timestep: 0.0005}}", "simulator: {{timestep: 0.0005, solver: x}}"),
    )
    assert {"rate", "tasks.com.type", "timeline[7].contact", "simulator.solver"} <= set(problems)
    # A task with a problem is not a second problem where the timeline names it.
    assert not any(f.startswith("timeline[0]") for f in problems), problems


@pytest.mark.parametrize("section", ["tasks", "timeline"])
def test_a_section_of_the_wrong_type_is_a_problem_at_its_line(tmp_path, section):
    # Was a TypeError / AttributeError; the section's entries follow under another key.
    problems, lines = refused(tmp_path, (f"\n{section}:\n", f"\n{section}: 3\nold_{section}:\n"))
    assert "expected" in problems[section].message
    assert lines[problems[section].line - 1] == f"{section}: 3"
    assert "did you mean" in problems[f"old_{section}"].message


def test_a_decreasing_time_is_named_at_its_own_entry(tmp_path):
    # Entry 4 is refused (left out); entry 7 is still named by its index in the file.
    problems, _ = refused(
        tmp_path,
        ("op: insert, task: right_hand, level: 3", "op: jump, task: right_hand"),
        ("{{t: 1.5, op: release", "{{t: 0.7, op: release"),
    )
    assert "timeline[4].op" in problems
    assert problems["timeline[7].t"].message == "times must not decrease"


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rate": 0.0},
        {"rate": float("nan")},
        {"rate": -1000.0},
        {"rate": 300.0},  # 1/300 s is not a whole number of 0.5 ms steps
        {"duration": 0.0},
        {"duration": 1e-4},  # under one control step
        {"duration": float("inf")},
    ],
)
def test_a_run_refuses_a_bad_rate_or_duration(tmp_path, kwargs):
    sc = scenario(tmp_path)
    with pytest.raises(InvalidInputError):
        run_torque_scenario(sc, "smooth", **kwargs)


@pytest.mark.parametrize(
    "old, new, field",
    [  # keys a task type does not use are refused, not ignored
        ("{{type: com, kp: 40", "{{type: com, mask: all, kp: 40", "tasks.com.mask"),
        ("{{type: posture, kp: 10", "{{type: posture, offset: {{position: [0, 0, 0]}}, kp: 10",
         "tasks.posture.offset"),
        ("frame: torso_2_link,", "frame: torso_2_link, reference_frame: base_link,",
         "tasks.chest.reference_frame"),
        ("{{type: com, kp: 40", "{{type: com, frame: base_link, kp: 40", "tasks.com.frame"),
    ],
)  # fmt: skip
def test_a_key_the_task_type_does_not_use_is_refused(tmp_path, old, new, field):
    problems, _ = refused(tmp_path, (old, new))
    assert field in problems and problems[field].line is not None, problems


def test_the_initial_configuration_and_the_report_joints_are_the_robots(tmp_path):
    for extra, words in (
        ("initial: {{configuration: half_sittting}}\n", "configuration 'half_sittting'"),
        ("report: {{joints: [arm_left_9_joint]}}\n", "joint 'arm_left_9_joint'"),
    ):
        path = tmp_path / "bad.yaml"
        path.write_text((SHORT + extra).format(rate=1000))
        sc = load_torque_scenario(path)
        with pytest.raises(UnknownNameError, match=words):
            run_torque_scenario(sc, "smooth", duration=0.01)


def test_the_command_line_validates_runs_and_compares_a_torque_scenario(tmp_path, capsys):
    from smoothstack.cli import main

    path = ROOT / "scenarios" / "talos_torque.yaml"
    assert main(["validate", str(path)]) == 0
    assert "torque level, robot talos, 2 contacts" in capsys.readouterr().out
    out = tmp_path / "cmp"
    assert main(["compare", str(path), "-o", str(out), "--duration", "0.6", "-q"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {"classic", "smooth"}
    assert metrics["smooth"]["fell"] is False
    assert (out / "index.html").is_file()
    # Options a torque scenario cannot honour are refused, not ignored.
    assert main(["run", str(path), "-o", str(tmp_path / "x"), "--tracking"]) == 2
    assert "--tracking: not for a torque scenario" in capsys.readouterr().err


GRIP = """
formulation: torque
robot: talos
rate: 1000
duration: 1.5
stack: {duration: 0.1, damping: 1.0e-6}
contacts: {left_foot: left_sole_link, right_foot: right_sole_link}
tasks:
  com: {type: com, kp: 40, kd: 13}
  waist: {type: frame, frame: base_link, mask: [false, false, true, true, true, true], kp: 60,
          kd: 16}
  chest: {type: frame, frame: torso_2_link, mask: angular, kp: 60, kd: 16}
  grip: {type: relative_frame, frame: gripper_left_base_link,
         reference_frame: gripper_right_base_link, kp: 30, kd: 11, damping: 1.0e-3,
         offset: {position: [0.0, -0.06, 0.0]}}
  posture: {type: posture, kp: 10, kd: 6}
timeline:
  - {t: 0.0, op: push, task: com, duration: 0}
  - {t: 0.0, op: push, task: waist, duration: 0}
  - {t: 0.0, op: push, task: chest, duration: 0}
  - {t: 0.0, op: push, task: posture, duration: 0}
  - {t: 0.1, op: insert, task: grip, level: 3}
"""


def test_a_relative_frame_task_brings_the_hands_together(tmp_path):
    import pinocchio as pin

    path = tmp_path / "grip.yaml"
    path.write_text(GRIP)
    sc = load_torque_scenario(path)
    from smoothstack.physics import TorqueSimulation, place_on_floor
    from smoothstack.robot import Robot

    robot = Robot.from_example("talos")
    q0 = place_on_floor(robot, robot.q0, feet=list(sc.contacts.values()))
    sim = TorqueSimulation(robot, q0, timestep=sc.timestep, feet=list(sc.contacts.values()))
    controller = torque.TorqueController(robot, q0, sc.contacts, sc.tasks, sc.stack, "smooth")
    model, data = robot.model, robot.model.createData()

    def gap(q):  # the left hand's position in the right hand's frame [m]
        pin.framesForwardKinematics(model, data, q)
        a = data.oMf[model.getFrameId("gripper_left_base_link")]
        b = data.oMf[model.getFrameId("gripper_right_base_link")]
        return b.actInv(a).translation

    start = gap(q0)
    pending = list(sc.timeline)  # the library's loop: requests, then the cycle
    for k in range(1500):
        while pending and pending[0].time <= k * 1e-3 + 1e-9:
            controller.apply(pending.pop(0), k * 1e-3)
        q, v = sim.state()
        _, tau = controller.step(k * 1e-3, 1e-3, q, v)
        sim.step(tau)
    q, _ = sim.state()
    moved = gap(q) - start
    assert abs(moved[1] + 0.06) < 0.01, moved  # 6 cm closer along B's y, within 1 cm
    assert abs(q[2] - q0[2]) < 0.01  # standing


# ----------------------------------------------------------------------------- one runner

FALL = """
formulation: torque
robot: talos
rate: 500
duration: 2.0
simulator: {timestep: 0.001}
stack: {duration: 0.2, damping: 1.0e-6}
contacts: {left_foot: left_sole_link, right_foot: right_sole_link}
tasks:
  com: {type: com, kp: 40, kd: 13}
  posture: {type: posture, kp: 10, kd: 6}
timeline:
  - {t: 0.0, op: push, task: com, duration: 0}
  - {t: 0.0, op: push, task: posture, duration: 0}
  - {t: 0.1, op: target, task: com, offset: [0.4, 0.0, 0.0], over: 0.3}
"""


def test_a_torque_run_is_a_run_and_round_trips_through_npz(runs, tmp_path):
    out, sc = runs
    run = out[1000]["smooth"]
    assert isinstance(run, Run) and run.formulation == "torque"
    n = run.n_steps
    assert run.qdot.shape == (n, 38 + 12)  # x = (v̇, f): TALOS's nv, two 6D contacts
    assert run.signals["tau"].shape == (n, 32) and run.signals["base_height"].shape == (n,)
    # The command of a torque run is its torques: the one definition of a jump uses them.
    np.testing.assert_array_equal(run.command, run.signals["tau"])
    # The stack's content is recorded as for a velocity run (the hand enters at t = 0.1 s).
    k = int(round(0.5 * run.rate))
    assert run.level["right_hand"][k] >= 0 and run.level["right_hand"][50] == -1
    # J x of a task in the stack: the commanded task acceleration, finite while it is in.
    assert np.all(np.isfinite(run.task_velocity["com"][k]))
    loaded = Run.load_npz(run.save_npz(tmp_path / "torque_run"))
    assert loaded.formulation == "torque" and loaded.meta["fell"] is False
    for name, values in run.signals.items():
        np.testing.assert_array_equal(loaded.signals[name], values)
    np.testing.assert_array_equal(loaded.qdot, run.qdot)


def test_a_fall_ends_the_run_and_every_record_has_its_length(tmp_path):
    path = tmp_path / "fall.yaml"
    path.write_text(FALL)
    run = run_torque_scenario(load_torque_scenario(path), "smooth")
    assert run.meta["fell"] is True and run.n_steps < 1000  # the CoM target is off the feet
    assert run.meta["fall_time"] == pytest.approx(run.t[-1])
    for values in (*run.signals.values(), run.q, run.qdot, run.step_time, *run.level.values()):
        assert len(values) == run.n_steps


def test_settings_replace_the_files_and_unknown_ones_are_refused(tmp_path):
    sc = scenario(tmp_path)
    assert sc.settings("classic", damping=1e-4) == {
        "mode": "classic", "duration": 0.2, "damping": 1e-4
    }  # fmt: skip
    with pytest.raises(ScenarioError, match="not a setting of a torque scenario"):
        sc.settings(limits=False)  # a velocity stack's setting
    with pytest.raises(ScenarioError, match="duration"):
        sc.settings(duration=-1.0)
    run = run_torque_scenario(sc, "smooth", duration=0.05, settings={"damping": 1e-4})
    assert run.meta["settings"]["damping"] == 1e-4 and run.n_steps == 50


def test_the_command_line_sets_and_compares_settings_of_a_torque_scenario(tmp_path, capsys):
    from smoothstack.cli import main

    path = tmp_path / "short.yaml"
    path.write_text(SHORT.format(rate=1000))
    out = tmp_path / "run"
    args = ["run", str(path), "-o", str(out), "--duration", "0.3", "-q"]
    assert main([*args, "--set", "duration=0.05", "--set", "mode=classic"]) == 0
    run = Run.load_npz(out / "run_classic.npz")
    assert run.meta["settings"] == {"mode": "classic", "duration": 0.05, "damping": 1e-6}
    events = json.loads((out / "events.json").read_text())
    assert events["runs"]["classic"]["settings"]["duration"] == 0.05
    # The hand's insertion at 0.1 s finishes within 0.05 s: its level is held from 0.15 s.
    assert run.state["right_hand"][160] == run.state["com"][160]
    cmp = tmp_path / "cmp"
    assert (
        main(["compare", str(path), "-o", str(cmp), "--duration", "0.3", "-q",
              "--a", "damping=1.0e-6", "--b", "damping=1.0e-5"]) == 0
    )  # fmt: skip
    metrics = json.loads((cmp / "metrics.json").read_text())
    assert set(metrics) == {"damping=1e-06", "damping=1e-05"}
    saved = sorted(cmp.glob("run_*.npz"))
    assert len(saved) == 2
    assert sorted(Run.load_npz(f).meta["settings"]["damping"] for f in saved) == [1e-6, 1e-5]
    assert "max |Δτ| per step" in capsys.readouterr().out
    assert main([*args, "--set", "limits=false"]) == 2
    assert "not a setting of a torque scenario" in capsys.readouterr().err


def test_a_kinematic_run_refuses_the_torque_operations():
    import smoothstack as ss
    from smoothstack.runner import run_schedule
    from smoothstack.scenario import PointRobot

    robot = PointRobot(2, ["a", "b"], np.zeros(2))
    stack = ss.Stack(2)
    release = Operation(0.0, "release", name="left_foot")
    with pytest.raises(InvalidInputError, match="not an operation of the velocity formulation"):
        run_schedule(robot, stack, {}, [release], rate=100.0, duration=0.1)
    assert stack.time == 0.0  # refused before anything ran
    with pytest.raises(InvalidInputError, match="offset"):
        Operation(0.0, "target", task="com", offset=(0.0, float("nan"), 0.0))
    from smoothstack.plants import KinematicPlant

    plant = KinematicPlant(robot, np.zeros(2))
    with pytest.raises(InvalidInputError, match="q0 and plant"):  # not accepted and ignored
        run_schedule(robot, stack, {}, [], rate=100.0, duration=0.1, q0=np.ones(2), plant=plant)
    assert stack.time == 0.0
