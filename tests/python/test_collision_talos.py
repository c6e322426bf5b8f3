"""TALOS's arms crossing in front of its torso: self-collision avoidance on a humanoid (issue 23).

The scene of ``benchmarks/bench_inequalities.py``: TALOS (free flyer, 38 DOF) at 500 Hz, the
waist held, the two hands' targets moving across the midline (each hand 0.6 m towards the
other side, 0.15 m forward, 0.1 m up, over 1 s), so that the arms cross in front of the torso;
posture below, damping 1e-2, joint limits on. A ``CollisionTask`` of TALOS's self pairs (the
SRDF's disabled pairs removed; safety 1 cm, influence 5 cm, gain 0.5 m/s) goes above the hands.

Without it, the arms pass through each other (the smallest self distance reaches -2.8 cm, so
the test can fail). With it, the smallest distance never goes below d_s by more than the
linearisation error of a step: the row keeps the linearised distance above d_s; the true
distance differs from it by ½ |q̇|² dt² times the curvature of d (|q̇| < 3 rad/s, dt = 2 ms,
curvature ~ 1 m per rad²: < 2e-5 m), plus the jump of the convex hulls' witness points when the
closest features switch (docs/architecture.md, "Inequalities at any level"), which is why the
allowance is 2 mm and not 2e-5 m. The targets are beyond reach; the hands get as close to them
as without the task, to 3 cm: the collision rows cost the hands little.
"""

from __future__ import annotations

import numpy as np
import pytest
from qp_reference import Level, lexicographic

import smoothstack as ss
from smoothstack.tasks import FrameTask, PostureTask

DT = 1.0 / 500.0
SAFETY, INFLUENCE, GAIN = 0.01, 0.05, 0.5
ALLOWANCE = 2e-3  # m below d_s, see the module docstring
HANDS = {
    "right_hand": ("gripper_right_base_link", 1.0),
    "left_hand": ("gripper_left_base_link", -1.0),
}


def _levels(stack) -> list[dict]:
    """The stack's levels as solved at its last step (each task's rows, in priority order)."""
    levels = []
    for name in stack.order:
        task = stack.task(name)
        level = {"J": np.array(task.J), "ref": np.array(task.ref)}
        if getattr(task, "inequality_dim", 0):
            level |= {"C": np.array(task.C), "lower": np.array(task.lower)}
            level["upper"] = np.array(task.upper)
        levels.append(level)
    return levels


def _reference(levels: list[dict], nv: int, bounds=None) -> np.ndarray:
    """The cascade of QPs's optimum of ``_levels``' levels (damping 1e-2) under the box."""
    ref_levels = []
    for lv in levels:
        rows = {"C": lv["C"], "lower": lv["lower"], "upper": lv["upper"]} if "C" in lv else {}
        ref_levels.append(Level(A=lv["J"], b=lv["ref"], damping=1e-2, **rows))
    lower, upper = bounds if bounds is not None else (None, None)
    return lexicographic(ref_levels, nv, lower, upper).x


def _talos_stack(capacity: int, joint_limits: bool = True):
    """TALOS at q0 and its stack: the self-collision level (capacity 0: none), the waist held,
    the two hands (gain 2, targets at their start), the posture; damping 1e-2. Returns the
    robot, the collision model, the stack, the hands' start placements and their tasks."""
    robot = ss.Robot.from_example("talos")
    robot.update(robot.q0)
    model = ss.CollisionModel(robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs)
    stack = ss.Stack(robot.nv, damping=1e-2, joint_limits=joint_limits)
    if capacity:
        avoid = ss.CollisionTask("self", robot, model, capacity, SAFETY, INFLUENCE, GAIN, "self")
        stack.push(avoid, 0.0)
    waist = FrameTask("waist", robot, "base_link", target=robot.frame_placement("base_link"))
    stack.push(waist, 0.0)
    start, tasks = {}, {}
    for name, (frame, _) in HANDS.items():
        start[name] = robot.frame_placement(frame)
        tasks[name] = FrameTask(name, robot, frame, target=start[name], gain=2.0)
        stack.push(tasks[name], 0.0)
    stack.push(PostureTask("posture", robot, gain=1.0), 0.0)
    return robot, model, stack, start, tasks


def _run(avoid: bool, seconds: float = 1.0, sample_every: int = 0) -> dict:
    """Move the hands across; the smallest self distance, the largest |q̇|, the hands' miss;
    every ``sample_every`` steps (0: never), the step's levels, box and q̇."""
    robot, model, stack, start, tasks = _talos_stack(32 if avoid else 0)
    q, smallest, qdot_max, samples = robot.q0.copy(), np.inf, 0.0, []
    steps = round(seconds / DT)
    for k in range(steps):
        s = 0.5 * (1.0 - np.cos(np.pi * (k + 1) / steps))  # 0 -> 1 over the run
        for name, (_, sign) in HANDS.items():
            target = start[name].copy()
            target.translation = target.translation + [0.15 * s, sign * 0.6 * s, 0.1 * s]
            tasks[name].target = target
        qdot, q = stack.step_integrate(DT, q, robot)
        qdot_max = max(qdot_max, float(np.max(np.abs(qdot))))
        if sample_every and k % sample_every == 0:
            samples.append((k, _levels(stack), stack.bounds, qdot.copy()))
        robot.update(q)
        pairs = model.compute(INFLUENCE)
        if pairs:
            smallest = min(smallest, min(p.distance for p in pairs))
    miss = max(
        float(np.linalg.norm(robot.frame_placement(f).translation - tasks[n].target.translation))
        for n, (f, _) in HANDS.items()
    )
    return {"smallest": smallest, "qdot_max": qdot_max, "miss": miss, "samples": samples}


@pytest.fixture(scope="module")
def runs():
    return {avoid: _run(avoid, sample_every=5 if avoid else 0) for avoid in (False, True)}


def test_without_the_collision_task_the_arms_go_through_each_other(runs):
    assert runs[False]["smallest"] < 0.0


def test_the_collision_task_keeps_the_arms_apart_to_the_linearisation_error(runs):
    r = runs[True]
    assert r["smallest"] < INFLUENCE, r  # pairs came into reach: the bound below is not vacuous
    assert r["smallest"] >= SAFETY - ALLOWANCE, r
    assert r["qdot_max"] < 3.0  # the linearisation bound above assumes it


def test_the_hands_get_as_close_to_their_targets_as_without_the_task(runs):
    assert runs[True]["miss"] <= runs[False]["miss"] + 0.03, runs


def test_every_sampled_step_is_the_cascade_of_qps(runs):
    """Every 5th step of the run with the collision level: the stack's q̇ is the lexicographic
    optimum of its levels under its box, by the cascade of QPs of the tests (ProxQP, polished).
    (This run never met the constant row of the next test: it passed before that fix too.)"""
    binding = 0
    for k, levels, bounds, qdot in runs[True]["samples"]:
        expected = _reference(levels, qdot.size, bounds)
        np.testing.assert_allclose(qdot, expected, atol=1e-7, err_msg=f"step {k}")
        C, lo = levels[0]["C"], levels[0]["lower"]
        binding += bool(np.any(np.abs(C @ qdot - lo) < 1e-9))
    assert binding >= 5  # collision rows held at their bound at some of the samples


def test_the_grippers_crossing_at_250_hz_is_the_cascade_of_qps_where_a_row_was_constant():
    """bench_collision_talos_peers.py's smoothstack run (each gripper 0.30 m forward, 0.20 m
    up, 0.15 m past the midline, along a 1 s ramp; no joint limits; 250 Hz): from t = 1.3 s a
    collision row held at its bound is a combination of the hand levels' rows, and the
    posture level used to stop short of its optimum there (the legs moved at 0.34 rad/s)."""
    dt = 1.0 / 250.0
    robot, _, stack, start, tasks = _talos_stack(64, joint_limits=False)
    q, compared = robot.q0.copy(), 0
    for k in range(345):
        s = 0.5 * (1.0 - np.cos(np.pi * min((k + 1) * dt, 1.0)))
        for name, (_, sign) in HANDS.items():
            target = start[name].copy()
            p = start[name].translation + s * np.array([0.3, 0.0, 0.2])
            p[1] = (1 - s) * start[name].translation[1] + s * sign * 0.15
            target.translation = p
            tasks[name].target = target
        qdot, q = stack.step_integrate(dt, q, robot)
        if k >= 315 and k % 3 == 0:
            expected = _reference(_levels(stack), robot.nv)
            np.testing.assert_allclose(qdot, expected, atol=1e-7, err_msg=f"step {k}")
            compared += 1
    assert compared == 10
