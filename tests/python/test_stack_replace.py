"""Stack.replace: one blend of the stack with the old task and the stack with the new one at
its level, against the numpy reference, on seeded random problems of every kind."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import smoothstack
from smoothstack.exceptions import DuplicateTaskError, InvalidInputError, UnknownTaskError

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

DT = 1.0 / 16.0
D = 0.5
K = int(round(D / DT))


def settled(tasks, n, **options):
    stack = smoothstack.Stack(n, duration=0.0, profile="linear", **options)
    for i, (J, ref) in enumerate(tasks):
        stack.push(smoothstack.LinearTask(f"t{i}", J, ref))
    stack.step(DT)
    return stack


@pytest.mark.parametrize("kind", R.KINDS)
@pytest.mark.parametrize("damping", [0.0, 1e-2])
def test_replace_blends_the_strict_laws_of_both_stacks(kind, damping):
    rng = np.random.default_rng(2026)
    for _ in range(5):
        levels, n = R.random_problem(rng, kind)
        i = int(rng.integers(0, len(levels)))
        m = int(rng.integers(1, 4))
        new = (rng.standard_normal((m, n)), rng.standard_normal(m))
        replaced = levels[:i] + [new] + levels[i + 1 :]
        stack = settled(levels, n, damping=damping)
        stack.replace(f"t{i}", smoothstack.LinearTask("new", *new), duration=D)
        before = R.hierarchy(levels, n, damping=damping)
        after = R.hierarchy(replaced, n, damping=damping)
        for k in range(K + 1):
            alpha = k / K
            q = np.asarray(stack.step(DT))
            R.assert_close(q, (1 - alpha) * before + alpha * after, 1e-8)
            # The levels above the replaced one are the same in both stacks: undisturbed.
            for J, ref in levels[:i]:
                R.assert_close(J @ q - ref, J @ before - ref, 1e-8)
        names = [f"t{j}" for j in range(len(levels))]
        names[i] = "new"
        assert list(stack.order) == names
        assert [e.name for e in stack.active] == names
        assert not stack.busy


def test_bad_replacements_raise_and_change_nothing():
    rng = np.random.default_rng(4)
    levels = [(rng.standard_normal((2, 4)), rng.standard_normal(2)) for _ in range(2)]
    stack = settled(levels, 4)
    q = np.asarray(stack.step(DT))
    task = smoothstack.LinearTask("c", rng.standard_normal((1, 4)), np.zeros(1))
    with pytest.raises(UnknownTaskError):
        stack.replace("nope", task)
    with pytest.raises(DuplicateTaskError):
        stack.replace("t0", smoothstack.LinearTask("t1", np.eye(4)[:1], np.zeros(1)))
    with pytest.raises(InvalidInputError):
        stack.replace("t0", smoothstack.LinearTask("c", np.eye(5)[:1], np.zeros(1)))
    for duration in (-1.0, float("nan"), float("inf")):
        with pytest.raises(InvalidInputError):
            stack.replace("t0", task, duration=duration)
    with pytest.raises(InvalidInputError):
        stack.replace("t0", "not a task")
    assert list(stack.order) == ["t0", "t1"]
    assert not stack.busy
    np.testing.assert_allclose(np.asarray(stack.step(DT)), q, atol=1e-12)


def test_replace_is_a_stack_operation_and_is_logged():
    assert "replace" in smoothstack.stack.OPERATIONS
    rng = np.random.default_rng(8)
    stack = settled([(rng.standard_normal((2, 3)), rng.standard_normal(2))], 3)
    stack.replace("t0", smoothstack.LinearTask("new", np.eye(3)[:2], np.ones(2)), duration=D)
    stack.step(DT)
    requested = [e for e in stack.events if e.kind == "requested" and e.other == "replace"]
    assert [e.task for e in requested] == ["t0,new"]
    assert [t.kind for t in stack.transitions] == ["direct"]


SCENARIO = """
title: replace in a scenario
nv: 3
rate: 16
duration: 2.0
stack: {{duration: 0.5, profile: linear}}
tasks:
  old: {{type: linear, J: [[1, 0, 0], [0, 1, 0]], ref: [1, 1]}}
  new: {{type: linear, J: [[1, 0, 0], [0, 0, 1]], ref: [2, 2]}}
timeline:
  - {{t: 0.0, op: push, task: old, duration: 0}}
  - {{t: 0.5, op: replace, task: {first}, other: {second}}}
"""


def test_a_scenario_replaces_a_task_and_refuses_an_unknown_one(tmp_path):
    from smoothstack.exceptions import ScenarioError
    from smoothstack.scenario import load_scenario, run_scenario

    path = tmp_path / "replace.yaml"
    path.write_text(SCENARIO.format(first="old", second="new"))
    run = run_scenario(load_scenario(path), "smooth")
    assert run.meta["final_stack"] == ["new"]
    i = int(round(0.5 * 16))  # the request's step: alpha 0, then 1/8 per step
    for k in range(9):
        alpha = k / 8
        R.assert_close(run.qdot[i + k], (1 - alpha) * np.r_[1, 1, 0] + alpha * np.r_[2, 0, 2])
    path.write_text(SCENARIO.format(first="nope", second="new"))
    with pytest.raises(ScenarioError, match=r"replace.yaml:12: timeline\[1\]\.task"):
        load_scenario(path)
