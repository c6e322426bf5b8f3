"""Tasks with inequality rows in the stack (issue 23): scheduled like the others.

Each step's q̇ is checked against the blend the stack reports (``stack.blend()``), each law
solved by the cascade of QPs of ``qp_reference.py`` (ProxQP, polished; nothing of smoothstack),
on seeded random schedules of insertions, removals, swaps and moves of equality and inequality
tasks, with and without a box. Then the properties: the levels above a transition keep what they
reach, the largest per-step change halves with the control period (and classic scheduling
jumps), the final stack is as asked, and bad rows are refused before anything changes.
"""

from __future__ import annotations

import numpy as np
import pytest
from qp_reference import Level, lexicographic

import smoothstack as ss
from smoothstack import InvalidInputError

DT = 0.01


def _law_levels(stack: ss.Stack, tasks: dict[str, ss.LinearTask]):
    """Each law of the last step as (weight, [Level]) for the QP cascade."""
    out = []
    for law in stack.blend():
        levels = []
        for lv in law.levels:
            assert len(lv.tasks) == 1  # the blend method: one task per level
            t = tasks[lv.tasks[0]]
            s = lv.scales[0]
            levels.append(
                Level(
                    A=s * t.J if t.dim else None,
                    b=s * t.ref if t.dim else None,
                    C=t.C if t.inequality_dim else None,
                    lower=t.lower if t.inequality_dim else None,
                    upper=t.upper if t.inequality_dim else None,
                    damping=lv.damping,
                )
            )
        out.append((law.weight, levels))
    return out


def _oracle(stack, tasks, nv, lower=None, upper=None):
    q = np.zeros(nv)
    total = 0.0
    for w, levels in _law_levels(stack, tasks):
        q += w * lexicographic(levels, nv, lower, upper).x
        total += w
    assert total == pytest.approx(1.0)
    return q


def _random_tasks(rng, nv):
    tasks = {}
    for i in range(2):
        m = int(rng.integers(1, 3))
        tasks[f"eq{i}"] = ss.LinearTask(
            f"eq{i}", rng.standard_normal((m, nv)), rng.standard_normal(m)
        )
    for i in range(2):
        p = int(rng.integers(1, 4))
        lo = rng.uniform(-0.3, 0.6, p)  # often above 0: binding against the posture
        hi = lo + rng.uniform(0.0, 0.5, p)
        hi[rng.random(p) < 0.4] = np.inf
        with_eq = rng.random() < 0.3
        J = rng.standard_normal((1, nv)) if with_eq else None
        ref = rng.standard_normal(1) if with_eq else None
        tasks[f"in{i}"] = ss.LinearTask(
            f"in{i}", J, ref, C=rng.standard_normal((p, nv)), lower=lo, upper=hi
        )
    tasks["posture"] = ss.LinearTask("posture", np.eye(nv), np.zeros(nv))
    return tasks


@pytest.mark.parametrize("seed", range(6))
def test_every_step_is_the_blend_of_its_laws_each_the_cascade_of_qps(seed):
    rng = np.random.default_rng(100 + seed)
    nv = int(rng.integers(5, 9))
    tasks = _random_tasks(rng, nv)
    lower = upper = None
    stack = ss.Stack(nv, duration=0.05, damping=1e-2 if seed % 2 else 1e-3)
    if seed % 3 == 2:
        half = rng.uniform(0.3, 0.8, nv)
        lower, upper = -half, half
        stack.set_bounds(lower, upper)
    for name in ("eq0", "in0", "posture"):
        stack.push(tasks[name], 0.0)
    worst = 0.0
    blended = 0
    for step in range(120):
        if step % 8 == 0:
            order = stack.order
            kind = rng.integers(0, 4)
            absent = [n for n in tasks if n not in order and n != "posture"]
            movable = [n for n in order if n != "posture"]
            if kind == 0 and absent:
                stack.insert(
                    tasks[absent[int(rng.integers(len(absent)))]], int(rng.integers(0, len(order)))
                )
            elif kind == 1 and len(movable) > 1:
                stack.remove(movable[int(rng.integers(len(movable)))])
            elif kind == 2 and len(movable) > 1:
                a, b = rng.choice(len(movable), 2, replace=False)
                stack.swap(movable[a], movable[b])
            elif kind == 3 and len(movable) > 1:
                stack.move(
                    movable[int(rng.integers(len(movable)))], int(rng.integers(0, len(order) - 1))
                )
        q = stack.step(DT)
        expected = _oracle(stack, tasks, nv, lower, upper)
        worst = max(worst, float(np.max(np.abs(q - expected))))
        blended += len(stack.blend()) > 1
        if lower is not None:
            assert np.all(q >= lower - 1e-12) and np.all(q <= upper + 1e-12)
    assert worst < 1e-7, worst
    assert blended > 10  # the schedule did blend laws


def _binding_scene(nv=4):
    reach = ss.LinearTask("reach", np.array([[1.0, 1.0, 0.0, 0.0]]), np.array([1.0]))
    floor = ss.LinearTask("floor", C=np.array([[0.0, 1.0, 0.0, 0.0]]), lower=[0.6])
    posture = ss.LinearTask("posture", np.eye(nv), np.zeros(nv))
    return reach, floor, posture


def _largest_change(dt, duration):
    """Insert floor between reach and posture, then remove it; the largest |Δq̇| of the run."""
    reach, floor, posture = _binding_scene()
    stack = ss.Stack(4, duration=duration, damping=1e-3)
    stack.push(reach, 0.0)
    stack.push(posture, 0.0)
    last = stack.step(dt).copy()
    reached = reach.J @ last
    jump = 0.0
    for op in (lambda: stack.insert(floor, 1), lambda: stack.remove("floor")):
        op()
        for _ in range(round(0.5 / dt)):
            q = stack.step(dt).copy()
            np.testing.assert_allclose(reach.J @ q, reached, atol=1e-9)  # above: undisturbed
            jump = max(jump, float(np.max(np.abs(q - last))))
            last = q
        assert not stack.busy
    assert stack.order == ["reach", "posture"]
    return jump


def test_an_inequality_task_blends_in_and_out_and_its_jump_halves_with_the_period():
    coarse, fine = _largest_change(0.01, 0.2), _largest_change(0.005, 0.2)
    assert 0.0 < fine < 0.6 * coarse
    # Classic scheduling: the row's whole effect (x1 from 0.5 to 0.6) in one step, at any period.
    assert _largest_change(0.005, 0.0) == pytest.approx(0.1, abs=2e-3)


def test_a_task_below_a_binding_row_gets_what_the_row_leaves_and_diagnostics_say_so():
    reach, floor, posture = _binding_scene()
    low = ss.LinearTask("low", np.array([[0.0, 1.0, 0.0, 0.0]]), np.array([0.3]))
    stack = ss.Stack(4, damping=0.0)
    for t in (reach, floor, low, posture):
        stack.push(t, 0.0)
    q = stack.step(DT)
    np.testing.assert_allclose(q, [0.4, 0.6, 0.0, 0.0], atol=1e-12)
    by_name = {e.name: d for e, d in zip(stack.active, stack.diagnostics, strict=True)}
    assert by_name["floor"].violation == 0.0
    assert by_name["low"].residual == pytest.approx(0.3)
    stack.swap("floor", "low", 0.0)
    q = stack.step(DT)
    np.testing.assert_allclose(q, [0.7, 0.3, 0.0, 0.0], atol=1e-12)
    by_name = {e.name: d for e, d in zip(stack.active, stack.diagnostics, strict=True)}
    assert by_name["floor"].violation == pytest.approx(0.3)
    assert stack.order == ["reach", "low", "floor", "posture"]


def test_linear_task_inequalities_are_validated_before_anything_changes():
    C = np.ones((1, 3))
    t = ss.LinearTask("t", C=C, lower=[0.0], upper=[1.0])
    assert (t.dim, t.inequality_dim, t.nv) == (0, 1, 3)
    assert t.C.shape == (1, 3)
    assert "inequality_dim=1" in repr(t)
    bad = [
        dict(C=C, lower=[2.0], upper=[1.0]),  # lower > upper
        dict(C=C, lower=[np.nan]),
        dict(C=C, upper=[-np.inf]),
        dict(C=C * np.inf, lower=[0.0]),
        dict(C=C, lower=[0.0, 1.0]),
        dict(C=C),  # no bound
        dict(lower=[0.0]),  # bounds without C
        dict(C="rows", lower=[0.0]),
    ]
    for kwargs in bad:
        with pytest.raises(InvalidInputError):
            ss.LinearTask("x", **kwargs)
    with pytest.raises(InvalidInputError, match="J and ref"):
        ss.LinearTask("x", np.ones((1, 3)), C=C, lower=[0.0])
    with pytest.raises(InvalidInputError):
        t.set_bounds([1.5], [1.0])
    with pytest.raises(InvalidInputError):
        t.set_inequalities(np.ones((2, 3)), [0.0, 0.0], [1.0, 1.0])
    np.testing.assert_array_equal(t.lower, [0.0])
    t.set_bounds([-np.inf], [0.5])
    np.testing.assert_array_equal(t.upper, [0.5])
    assert ss.LinearTask("eq", np.ones((1, 3)), [0.0]).inequality_dim == 0
    assert ss.LinearTask("eq", np.ones((1, 3)), [0.0]).C.shape == (0, 3)


def test_the_activation_method_refuses_an_inequality_task():
    stack = ss.Stack(3, method="activation")
    with pytest.raises(InvalidInputError, match="activation method"):
        stack.push(ss.LinearTask("t", C=np.ones((1, 3)), lower=[0.0]))
    assert stack.order == []
