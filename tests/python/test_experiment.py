"""Section VI-A on TALOS: what the paper claims about the classic and the smooth stack.

Both runs take about half a second each at the paper's 500 Hz, so the claims are checked
at the real rate (per-step changes scale with the control period).
"""

from __future__ import annotations

import numpy as np
import pytest
from paper_runs import PAPER, paper_runs

from smoothstack.report.metrics import operation_jumps, step_changes, typical_change
from smoothstack.scenario import load_scenario

DURATION = 4.5  # the smooth removals end at 3.9 s


@pytest.fixture(scope="module")
def runs():
    return paper_runs(duration=DURATION)


def _scheduled_ops(run):
    # The waist push at t = 0 changes nothing (its error is zero): leave it out.
    return [op for op in operation_jumps(run) if op["time"] > 0]


def test_schedule_is_the_papers():
    ops = load_scenario(PAPER).build()[3]
    assert [(o.time, o.op, o.target_name) for o in ops] == [
        (0.0, "push", "waist"),
        (0.5, "push", "head"),
        (1.0, "push", "right_hand"),
        (1.5, "push", "left_hand"),
        (2.0, "remove", "head"),
        (3.0, "remove", "right_hand"),
        (3.5, "remove", "left_hand"),
    ]


def test_classic_jumps_at_every_insertion_and_removal(runs):
    run = runs["classic"]
    ops = _scheduled_ops(run)
    assert len(ops) == 6
    for op in ops:
        assert op["over_typical"] > 20.0, op


def test_smooth_has_no_jump(runs):
    smooth, classic = runs["smooth"], runs["classic"]
    d = step_changes(smooth)
    assert d.max() < 10.0 * typical_change(smooth)
    for op in _scheduled_ops(smooth):
        assert op["over_typical"] < 3.0, op
    assert step_changes(classic).max() > 20.0 * d.max()


def test_waist_holds_exactly_while_others_move(runs):
    for run in runs.values():
        assert np.nanmax(run.error_norm["waist"]) < 1e-8
        head = run.error_norm["head"]
        assert np.nanmax(head) - np.nanmin(head) > 0.05  # the head task does move
        assert np.abs(run.q[:, :7] - run.q[0, :7]).max() < 1e-10  # the free flyer stays


def test_head_task_is_infeasible_and_hands_need_the_torso(runs):
    run = runs["classic"]
    k = int(2.0 * run.rate) - 1  # last step with the head
    assert run.error_norm["head"][k] > 0.03
    # With the head gone the hands converge much further (they get the torso back).
    k_rh = int(3.0 * run.rate) - 1
    assert run.error_norm["right_hand"][k_rh] < 0.3 * run.error_norm["right_hand"][k]


def test_removing_head_jumps_left_hand_velocity_in_classic_only(runs):
    # Fig. 3 vs Fig. 5: the left hand's task-space velocity at the head's removal.
    jumps = {}
    for mode, run in runs.items():
        v = run.task_velocity["left_hand"]
        k = int(2.0 * run.rate)
        sel = slice(int(1.6 * run.rate), int(3.4 * run.rate))
        dv = np.abs(np.diff(v[sel], axis=0)).max(axis=1)
        jumps[mode] = (np.abs(v[k] - v[k - 1]).max(), np.median(dv))
    assert jumps["classic"][0] > 20.0 * jumps["classic"][1]
    assert jumps["smooth"][0] < 5.0 * jumps["smooth"][1]


def test_final_stack_and_smooth_sequence(runs):
    for run in runs.values():
        assert run.meta["final_stack"] == ["waist"]
        for name in ("head", "right_hand", "left_hand"):
            assert run.level[name][-1] == -1
    ev = [(e["kind"], e["task"], e["other"]) for e in runs["smooth"].events]
    # The head is swapped below both hands before it is deactivated (Section VI-A).
    i1 = ev.index(("swap_started", "head", "right_hand"))
    i2 = ev.index(("swap_started", "head", "left_hand"))
    i3 = ev.index(("deactivation_started", "head", ""))
    assert i1 < i2 < i3
    finished = [
        e["time"]
        for e in runs["smooth"].events
        if e["kind"] == "deactivation_finished" and e["task"] == "head"
    ]
    assert finished and 2.8 < finished[0] < 3.0


def test_motion_stays_inside_joint_limits(runs):
    for run in runs.values():
        margin = run.meta["joint_limit_margin"]["margin"]
        assert margin > 0.05


def test_recorded_steps_are_the_damped_hierarchy_of_eq8_and_integrate(runs):
    """Every recorded q̇ off a transition is eq. 8 at the recorded q; q integrates q̇.

    A claim against the numpy reference (tests/python/reference.py), not a golden file: at
    every 10th control step where no task is entering, leaving or swapping and no joint is held
    at a bound (so the box of the joint limits is inactive and the bounded solve is the
    unbounded one), q̇_k must be the damped cascade of eq. 8 (delta = 1e-2, the file's) of
    the tasks (J, ė*) evaluated at the recorded q_k, in the recorded order. Classic mode has
    no transition, so all its sampled steps are checked; smooth mode the ones between its
    transitions (the blends themselves are checked against eq. 18/19 in test_stack_math.py).
    The tolerance, 1e-8 of ‖q̇‖, is round-off for a 38-DOF cascade, far below any
    error of the law. q_{k+1} must be Pinocchio's integration of (q_k, q̇_k dt).
    """
    import pinocchio as pin
    from reference import hierarchy

    from smoothstack.runner import STATES

    active = STATES.index("active")
    checked = {}
    for mode, run in runs.items():
        robot, _, tasks, _, _ = load_scenario(PAPER).build(mode)
        damping = 1e-2
        dt = 1.0 / run.rate
        checked[mode] = 0
        for k in range(0, len(run.t), 10):
            present = [n for n in run.task_names if run.level[n][k] >= 0]
            if any(run.state[n][k] != active for n in present) or run.saturation[k].any():
                continue
            order = sorted(present, key=lambda n: run.level[n][k])
            robot.update(run.q[k])
            levels = [tasks[n].compute() for n in order]
            expected = hierarchy(levels, robot.nv, damping=damping)
            scale = 1.0 + np.linalg.norm(expected)
            assert np.linalg.norm(run.qdot[k] - expected) < 1e-8 * scale, (mode, k, order)
            checked[mode] += 1
        q_next = np.array(
            [
                pin.integrate(robot.model, q, v * dt)
                for q, v in zip(run.q[:-1], run.qdot[:-1], strict=True)
            ]
        )
        np.testing.assert_allclose(run.q[1:], q_next, rtol=0, atol=1e-12, err_msg=mode)
    # Test premise: most of classic's steps and a good share of smooth's are checked.
    assert checked["classic"] > 0.9 * len(runs["classic"].t) / 10, checked
    assert checked["smooth"] > 0.2 * len(runs["smooth"].t) / 10, checked


def test_damped_compatible_hands_are_not_swapped_at_removal(runs):
    # Issue 10, section 8 (Section VI-A): once the head is gone, removing the right hand needs
    # no swap with the left one; with damping 1e-2 their two orders differ by O(delta), which
    # the absolute test never accepted. The head's swaps with the hands are real ones.
    ev = [(e["kind"], e["task"], e["other"]) for e in runs["smooth"].events]
    assert ("swap_finished", "head", "right_hand") in ev
    assert ("swap_finished", "head", "left_hand") in ev
    assert not any(k == "swap_skipped" and "head" in (t, o) for k, t, o in ev)
    i = ev.index(("swap_skipped", "right_hand", "left_hand"))
    assert ev[i + 1] == ("deactivation_started", "right_hand", "")
    assert ("swap_finished", "right_hand", "left_hand") not in ev
    t_skip = next(e["time"] for e in runs["smooth"].events if e["kind"] == "swap_skipped")
    assert abs(t_skip - 3.0) < 1e-6
