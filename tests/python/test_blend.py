"""The blend of a step as a value (``Stack.blend()``): the laws each rule blends, by the paper.

Each test sets up one transition and checks the laws and weights the stack reports against
the paper's equations (eq. 18 for a swap, eq. 19 for a bottom (de)activation, its extension
above other levels, the direct blend, the activation method's eq. 15/16 levels), and q̇ against
the numpy reference of those laws. The schedule fuzzer (test_schedule_fuzz.py) checks the same
identity q̇ = Σ w·law on random schedules.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import smoothstack as ss

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

DT = 0.01


def orders(stack):
    """The laws of the last step as {tuple of level task tuples: weight}."""
    return {tuple(tuple(lv.tasks) for lv in law.levels): law.weight for law in stack.blend()}


def section3_stack(**options):
    (J1, r1), (J2, r2) = R.section3_example()
    stack = ss.Stack(3, damping=0.0, **options)
    stack.push(ss.LinearTask("e1", J1, r1), 0.0)
    stack.push(ss.LinearTask("e2", J2, r2), 0.0)
    stack.step(DT)
    return stack


def test_blend_is_empty_before_the_first_step_and_one_law_at_rest():
    stack = ss.Stack(3)
    assert stack.blend() == []
    stack = section3_stack()
    assert orders(stack) == {(("e1",), ("e2",)): 1.0}
    np.testing.assert_allclose(stack.qdot, [1.0, 1.0, 2.0], atol=1e-12)  # q̇[1|2]


@pytest.mark.parametrize("profile", ["linear", "smoothstep", "quintic"])
def test_a_swap_blends_its_two_orders_by_eq18(profile):
    # Section III: q̇[1|2] = [1 1 2], q̇[2|1] = [2 1 2]; during the swap,
    # q̇ = (1 - α) q̇[1|2] + α q̇[2|1] with α = profile(s).
    stack = section3_stack(profile=profile, skip_compatible=False)
    stack.swap("e1", "e2", 0.1)
    for _ in range(5):
        q = stack.step(DT)
        (tr,) = stack.transitions
        alpha = tr.alpha
        laws = orders(stack)
        if alpha == 0.0:
            assert laws == {(("e1",), ("e2",)): 1.0}
        else:
            assert laws == pytest.approx({(("e1",), ("e2",)): 1 - alpha, (("e2",), ("e1",)): alpha})
        np.testing.assert_allclose(
            q, (1 - alpha) * np.array([1, 1, 2]) + alpha * np.array([2, 1, 2])
        )
    assert 0.0 < alpha < 1.0


def test_an_activation_at_the_bottom_blends_with_and_without_it_by_eq19():
    rng = np.random.default_rng(3)
    levels = [(rng.standard_normal((2, 5)), rng.standard_normal(2)) for _ in range(3)]
    stack = ss.Stack(5, damping=0.0, duration=0.1)
    for i, (J, r) in enumerate(levels[:2]):
        stack.push(ss.LinearTask(f"t{i}", J, r), 0.0)
    stack.step(DT)
    stack.push(ss.LinearTask("t2", *levels[2]))
    for _ in range(4):
        q = stack.step(DT)
    (entry,) = [e for e in stack.active if e.name == "t2"]
    a = entry.weight
    assert 0.0 < a < 1.0
    assert orders(stack) == pytest.approx(
        {(("t0",), ("t1",), ("t2",)): a, (("t0",), ("t1",)): 1.0 - a}
    )
    np.testing.assert_allclose(q, R.activation_bottom(levels, a, 5), atol=1e-10)


def test_a_level_activated_above_others_forks_the_whole_stack_below_it():
    # Docs, "Levels below a level being (de)activated": a level being activated above the
    # bottom blends everything below it between the stacks with and without it.
    rng = np.random.default_rng(4)
    levels = {f"t{i}": (rng.standard_normal((2, 6)), rng.standard_normal(2)) for i in range(3)}
    # t2 is activated at the bottom while t1, above it, is still being activated.
    stack2 = ss.Stack(6, damping=1e-3, duration=0.1)
    stack2.push(ss.LinearTask("t0", *levels["t0"]), 0.0)
    stack2.step(DT)
    stack2.push(ss.LinearTask("t1", *levels["t1"]))
    stack2.step(DT)
    stack2.push(ss.LinearTask("t2", *levels["t2"]))
    for _ in range(2):
        q = stack2.step(DT)
    w1, w2 = (next(e.weight for e in stack2.active if e.name == n) for n in ("t1", "t2"))
    assert 0.0 < w2 < w1 < 1.0
    assert orders(stack2) == pytest.approx(
        {
            (("t0",), ("t1",), ("t2",)): w1 * w2,
            (("t0",), ("t1",)): w1 * (1 - w2),
            (("t0",), ("t2",)): (1 - w1) * w2,
            (("t0",),): (1 - w1) * (1 - w2),
        }
    )
    t = {n: levels[n] for n in levels}
    expected = (
        w1 * w2 * R.hierarchy([t["t0"], t["t1"], t["t2"]], 6, damping=1e-3)
        + w1 * (1 - w2) * R.hierarchy([t["t0"], t["t1"]], 6, damping=1e-3)
        + (1 - w1) * w2 * R.hierarchy([t["t0"], t["t2"]], 6, damping=1e-3)
        + (1 - w1) * (1 - w2) * R.hierarchy([t["t0"]], 6, damping=1e-3)
    )
    np.testing.assert_allclose(q, expected, atol=1e-10)


def test_a_replacement_is_one_direct_blend_of_two_stacks():
    rng = np.random.default_rng(5)
    J = {n: rng.standard_normal((2, 5)) for n in ("a", "b", "c")}
    r = {n: rng.standard_normal(2) for n in ("a", "b", "c")}
    stack = ss.Stack(5, damping=0.0, duration=0.1)
    stack.push(ss.LinearTask("a", J["a"], r["a"]), 0.0)
    stack.push(ss.LinearTask("b", J["b"], r["b"]), 0.0)
    stack.step(DT)
    stack.replace("a", ss.LinearTask("c", J["c"], r["c"]))
    for _ in range(4):
        q = stack.step(DT)
    (tr,) = stack.transitions
    a = tr.alpha
    assert tr.kind == "direct" and 0.0 < a < 1.0
    assert orders(stack) == pytest.approx({(("a",), ("b",)): 1 - a, (("c",), ("b",)): a})
    expected = (1 - a) * R.hierarchy([(J["a"], r["a"]), (J["b"], r["b"])], 5) + a * R.hierarchy(
        [(J["c"], r["c"]), (J["b"], r["b"])], 5
    )
    np.testing.assert_allclose(q, expected, atol=1e-10)


def test_the_activation_method_reports_its_weighted_levels():
    # Eq. 15/16 (a baseline): a swap is one level [(1-α) J_1; α J_2], not a blend of laws.
    stack = section3_stack(method="activation", skip_compatible=False)
    stack.swap("e1", "e2", 0.1)
    for _ in range(4):
        q = stack.step(DT)
    (law,) = stack.blend()
    (level,) = law.levels
    alpha = stack.transitions[0].alpha
    assert law.weight == 1.0 and level.tasks == ["e1", "e2"]
    np.testing.assert_allclose(level.scales, [1 - alpha, alpha])
    e1, e2 = R.section3_example()
    np.testing.assert_allclose(q, R.activation_eq15([e1, e2], [1 - alpha, alpha], 3), atol=1e-10)


def test_a_bounded_swap_blends_its_two_orders_inside_the_box():
    rng = np.random.default_rng(6)
    stack = ss.Stack(4, damping=1e-3, duration=0.1, skip_compatible=False)
    J = {n: rng.standard_normal((2, 4)) for n in ("a", "b")}
    r = {n: 3.0 * rng.standard_normal(2) for n in ("a", "b")}
    stack.push(ss.LinearTask("a", J["a"], r["a"]), 0.0)
    stack.push(ss.LinearTask("b", J["b"], r["b"]), 0.0)
    stack.set_bounds(-0.5 * np.ones(4), 0.5 * np.ones(4))
    stack.step(DT)
    stack.swap("a", "b")
    for _ in range(5):
        q = stack.step(DT)
    laws = orders(stack)
    assert set(laws) == {(("a",), ("b",)), (("b",), ("a",))}  # both orders, each under the box
    assert sum(laws.values()) == pytest.approx(1.0)
    assert stack.saturation, "test premise: a bound holds"
    assert np.all(np.abs(q) <= 0.5 + 1e-12)
