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

import smoothstack as ss
from smoothstack.tasks import FrameTask, PostureTask

DT = 1.0 / 500.0
SAFETY, INFLUENCE, GAIN = 0.01, 0.05, 0.5
ALLOWANCE = 2e-3  # m below d_s, see the module docstring
HANDS = {
    "right_hand": ("gripper_right_base_link", 1.0),
    "left_hand": ("gripper_left_base_link", -1.0),
}


def _run(avoid: bool, seconds: float = 1.0) -> dict:
    """Move the hands across; the smallest self distance, the largest |q̇|, the hands' miss."""
    robot = ss.Robot.from_example("talos")
    robot.update(robot.q0)
    model = ss.CollisionModel(robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs)
    stack = ss.Stack(robot.nv, damping=1e-2)
    if avoid:
        stack.push(ss.CollisionTask("self", robot, model, 32, SAFETY, INFLUENCE, GAIN, "self"), 0.0)
    waist = FrameTask("waist", robot, "base_link", target=robot.frame_placement("base_link"))
    stack.push(waist, 0.0)
    start, tasks = {}, {}
    for name, (frame, _) in HANDS.items():
        start[name] = robot.frame_placement(frame)
        tasks[name] = FrameTask(name, robot, frame, target=start[name], gain=2.0)
        stack.push(tasks[name], 0.0)
    stack.push(PostureTask("posture", robot, gain=1.0), 0.0)
    q, smallest, qdot_max = robot.q0.copy(), np.inf, 0.0
    steps = round(seconds / DT)
    for k in range(steps):
        s = 0.5 * (1.0 - np.cos(np.pi * (k + 1) / steps))  # 0 -> 1 over the run
        for name, (_, sign) in HANDS.items():
            target = start[name].copy()
            target.translation = target.translation + [0.15 * s, sign * 0.6 * s, 0.1 * s]
            tasks[name].target = target
        qdot, q = stack.step_integrate(DT, q, robot)
        qdot_max = max(qdot_max, float(np.max(np.abs(qdot))))
        robot.update(q)
        pairs = model.compute(INFLUENCE)
        if pairs:
            smallest = min(smallest, min(p.distance for p in pairs))
    miss = max(
        float(np.linalg.norm(robot.frame_placement(f).translation - tasks[n].target.translation))
        for n, (f, _) in HANDS.items()
    )
    return {"smallest": smallest, "qdot_max": qdot_max, "miss": miss}


@pytest.fixture(scope="module")
def runs():
    return {avoid: _run(avoid) for avoid in (False, True)}


def test_without_the_collision_task_the_arms_go_through_each_other(runs):
    assert runs[False]["smallest"] < 0.0


def test_the_collision_task_keeps_the_arms_apart_to_the_linearisation_error(runs):
    r = runs[True]
    assert r["smallest"] < INFLUENCE, r  # pairs came into reach: the bound below is not vacuous
    assert r["smallest"] >= SAFETY - ALLOWANCE, r
    assert r["qdot_max"] < 3.0  # the linearisation bound above assumes it


def test_the_hands_get_as_close_to_their_targets_as_without_the_task(runs):
    assert runs[True]["miss"] <= runs[False]["miss"] + 0.03, runs
