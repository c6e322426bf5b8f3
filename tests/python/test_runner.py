"""The generic schedule runner on a small arm (fast)."""

from __future__ import annotations

import numpy as np
import pytest

import smoothstack
from smoothstack.exceptions import InvalidInputError
from smoothstack.robot import Robot
from smoothstack.runner import STATES, Operation, Run, run_schedule
from smoothstack.tasks import FrameTask, PostureTask


@pytest.fixture(scope="module")
def arm():
    ur5 = Robot.from_example("ur5")
    return Robot(ur5.urdf_path, q0=np.full(ur5.nq, 0.3), name="sample")


def _tasks(robot):
    tip = FrameTask("tip", robot, "tool0", target=None, mask="xyz", gain=3.0)
    tip.set_target_from_current(np.array([0.05, -0.05, 0.05]), reference="world")
    posture = PostureTask("posture", robot, target=np.zeros(robot.nq), gain=1.0)
    return {"tip": tip, "posture": posture}


def _schedule():
    return [
        Operation(0.1, "push", "tip"),
        Operation(0.2, "push", "posture"),
        Operation(0.5, "remove", name="tip"),
    ]


@pytest.mark.parametrize("mode", ["classic", "smooth"])
def test_records_shapes_and_presence(arm, mode):
    tasks = _tasks(arm)
    stack = smoothstack.Stack(arm.nv, duration=0.1, mode=mode)
    run = run_schedule(arm, stack, tasks, _schedule(), rate=100, duration=1.0, q0=arm.q0)
    n = 100
    assert run.t.shape == (n,) and run.q.shape == (n, arm.nq) and run.qdot.shape == (n, arm.nv)
    assert run.step_time.shape == (n,) and np.all(run.step_time > 0)
    assert np.allclose(run.t, np.arange(n) / 100)
    assert run.task_velocity["tip"].shape == (n, 3)
    # Before its push the tip task is absent: NaN velocity, level -1; error still evaluated.
    assert np.all(np.isnan(run.task_velocity["tip"][:10]))
    assert np.all(run.level["tip"][:10] == -1)
    assert np.all(np.isfinite(run.error["tip"]))
    assert np.all(np.isnan(run.error_norm["tip"][:10]))
    # Pushed at t = 0.1: present from step 10 on, at level 0.
    assert run.level["tip"][10] == 0
    assert np.all(run.qdot[:10] == 0.0)
    assert np.any(run.qdot[11] != 0.0)  # (the smooth activation starts at alpha = 0)
    assert run.level["posture"][25] == 1
    # q is integrated from q̇.
    q1 = arm.integrate(run.q[40], run.qdot[40], 0.01)
    np.testing.assert_allclose(run.q[41], q1, atol=1e-14)
    kinds = {e["kind"] for e in run.events}
    assert "activation_started" in kinds
    assert run.operations[0] == {
        "time": 0.1,
        "op": "push",
        "task": "tip",
        "other": None,
        "level": None,
        "duration": None,
    }


def test_classic_removal_is_immediate_smooth_is_not(arm):
    runs = {}
    for mode in ("classic", "smooth"):
        stack = smoothstack.Stack(arm.nv, duration=0.1, mode=mode)
        runs[mode] = run_schedule(arm, stack, _tasks(arm), _schedule(), 100, 1.0)
    k = 50  # the removal of tip at t = 0.5
    assert runs["classic"].level["tip"][k] == -1
    assert runs["smooth"].level["tip"][k] >= 0
    assert STATES[runs["smooth"].state["tip"][k]] in ("deactivating", "swapping")
    assert runs["smooth"].level["tip"][-1] == -1
    assert 0.0 < runs["smooth"].alpha["tip"][k] <= 1.0


def test_save_and_load_roundtrip(arm, tmp_path):
    stack = smoothstack.Stack(arm.nv, duration=0.1)
    run = run_schedule(arm, stack, _tasks(arm), _schedule(), 50, 0.6, meta={"label": "x"})
    path = run.save_npz(tmp_path / "run.npz")
    with np.load(path) as f:
        assert {"t", "q", "qdot", "step_time", "events"} <= set(f.files)
    back = Run.load_npz(path)
    np.testing.assert_array_equal(back.qdot, run.qdot)
    np.testing.assert_array_equal(back.task_velocity["tip"], run.task_velocity["tip"])
    np.testing.assert_array_equal(back.level["posture"], run.level["posture"])
    assert back.events == run.events
    assert back.meta == {"formulation": "velocity", "label": "x"}
    assert back.joint_names == run.joint_names and back.rate == run.rate


def test_all_operations_and_task_objects(arm):
    tasks = _tasks(arm)
    ops = [
        Operation(0.0, "push", tasks["posture"]),  # an object, not a name
        Operation(0.0, "insert", "tip", level=0),
        Operation(0.2, "swap", name="tip", other="posture"),
        Operation(0.4, "move", name="tip", level=0),
        Operation(0.6, "clear"),
    ]
    stack = smoothstack.Stack(arm.nv, mode="classic")
    run = run_schedule(arm, stack, {"tip": tasks["tip"]}, ops, 50, 0.8)
    assert "posture" in run.task_names
    assert run.level["tip"][5] == 0 and run.level["posture"][5] == 1
    assert run.level["tip"][15] == 1
    assert run.level["tip"][25] == 0
    assert run.level["tip"][-1] == -1 and run.level["posture"][-1] == -1


def test_invalid_operations():
    with pytest.raises(InvalidInputError):
        Operation(0.0, "jump", "x")
    with pytest.raises(InvalidInputError):
        Operation(0.0, "push")
    with pytest.raises(InvalidInputError):
        Operation(0.0, "insert", "x")
    with pytest.raises(InvalidInputError):
        Operation(0.0, "swap", name="a")
    with pytest.raises(InvalidInputError):
        Operation(-1.0, "clear")


def test_invalid_run_arguments(arm):
    stack = smoothstack.Stack(arm.nv)
    with pytest.raises(InvalidInputError):
        run_schedule(arm, stack, {}, [], rate=0.0, duration=1.0)
    with pytest.raises(InvalidInputError):
        run_schedule(arm, stack, {}, [], rate=10.0, duration=1.0, q0=np.zeros(2))
