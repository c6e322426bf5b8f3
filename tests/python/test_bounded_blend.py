"""A swap under joint bounds, above damped levels: what the bounded walk gives.

The two orders of the swapped pair are solved under the box from the levels above, blended by
eq. 18 where they rejoin, and the levels below are solved once, under the box, from the blend
(docs/architecture.md, "Joint limits"). Checked on seeded random conflicting problems against
``HierarchicalSolver`` solving each order whole under the same box:

* every step inside the box;
* the levels above the pair keep exactly what they reach alone, and the pair's rows get exactly
  the eq. 18 blend of what each whole order gives them (the levels below move in the null space
  of their rows);
* q̇ is the eq. 18 blend of the two whole laws where both hold the same bounds (joint, side,
  first level holding it), and the whole laws at the swap's ends; where they hold different
  ones, the two differ (by up to the box's width on these seeds: the levels below are solved
  from the blend, not blended);
* the largest per-step change halves when the period halves (Lipschitz in time).
"""

from __future__ import annotations

import numpy as np
import pytest

import smoothstack as ss

NV = 9
BOX = 0.4
DAMPING = 1e-2
DURATION = 0.2


def problem(seed: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Four levels whose least squares leave the box: top, a, b (swapped), low."""
    rng = np.random.default_rng(seed)
    rows = {"top": 2, "a": 2, "b": 2, "low": 2}
    return {n: (rng.standard_normal((m, NV)), rng.standard_normal(m)) for n, m in rows.items()}


def held(solver: ss.HierarchicalSolver) -> set[tuple[int, str, int]]:
    return {(s.joint, str(s.side), s.level) for s in solver.saturation}


def whole_law(levels, names: list[str]) -> tuple[np.ndarray, set]:
    solver = ss.HierarchicalSolver(NV)
    lower, upper = -BOX * np.ones(NV), BOX * np.ones(NV)
    q = solver.solve([levels[n] for n in names], damping=DAMPING, lower=lower, upper=upper)
    return q, held(solver)


def both_orders(levels) -> tuple[np.ndarray, set, np.ndarray, set]:
    """The whole laws of the order a-b and of the order b-a, each with the bounds it holds."""
    return (
        *whole_law(levels, ["top", "a", "b", "low"]),
        *whole_law(levels, ["top", "b", "a", "low"]),
    )


def run_swap(levels, dt: float):
    """Steps of a Stack through the swap of a and b: (q̇, weight of the order b-a) per step."""
    stack = ss.Stack(NV, damping=DAMPING, duration=DURATION, skip_compatible=False)
    for n in ("top", "a", "b", "low"):
        stack.push(ss.LinearTask(n, *levels[n]), 0.0)
    stack.set_bounds(-BOX * np.ones(NV), BOX * np.ones(NV))
    before = stack.step(dt).copy()
    stack.step(dt)
    stack.swap("a", "b")
    out = []
    while True:
        q = stack.step(dt).copy()
        laws = {tuple(lv.tasks[0] for lv in law.levels): law.weight for law in stack.blend()}
        out.append((q, laws.get(("top", "b", "a", "low"), 0.0)))
        if not stack.busy:
            break
    return before, out


@pytest.mark.parametrize("seed", range(12))
def test_a_bounded_swap_keeps_the_levels_above_and_blends_the_pair_exactly(seed):
    levels = problem(seed)
    law_ab, held_ab, law_ba, held_ba = both_orders(levels)
    top_alone, _ = whole_law(levels, ["top"])
    assert held_ab or held_ba, "test premise: a bound holds"
    before, steps = run_swap(levels, 0.01)
    np.testing.assert_allclose(before, law_ab, atol=1e-9)  # the swap's ends: the whole laws
    np.testing.assert_allclose(steps[-1][0], law_ba, atol=1e-9)
    J = {n: levels[n][0] for n in levels}
    blended = 0
    for q, w in steps:
        assert np.all(np.abs(q) <= BOX + 1e-12)
        np.testing.assert_allclose(J["top"] @ q, J["top"] @ top_alone, atol=1e-9)
        for n in ("a", "b"):
            pair = (1 - w) * (J[n] @ law_ab) + w * (J[n] @ law_ba)
            np.testing.assert_allclose(J[n] @ q, pair, atol=1e-9)
        if held_ab == held_ba:
            np.testing.assert_allclose(q, (1 - w) * law_ab + w * law_ba, atol=1e-9)
        blended += 0.0 < w < 1.0
    assert blended >= 10, "test premise: the swap blends over several steps"


def test_a_bounded_swap_where_the_levels_below_hold_other_bounds_is_lipschitz_in_time():
    # Seeds where the two orders hold different bounds: the walk's law differs from the blend of
    # the whole laws there, and must still change by O(dt) per step.
    found = 0
    for seed in range(40):
        levels = problem(seed)
        _, held_ab, _, held_ba = both_orders(levels)
        if held_ab == held_ba:
            continue
        found += 1
        largest = []
        for dt in (0.01, 0.005):
            _, steps = run_swap(levels, dt)
            qs = np.array([q for q, _ in steps])
            largest.append(np.abs(np.diff(qs, axis=0)).max())
        assert largest[1] <= 0.6 * largest[0] + 1e-12, (seed, largest)
        if found == 4:
            break
    assert found == 4, "test premise: seeds whose orders hold different bounds"


def test_some_seeds_hold_the_same_bounds_in_both_orders():
    # The premise of the exact comparison above: it runs on some of its seeds.
    same = 0
    for seed in range(12):
        levels = problem(seed)
        _, held_ab, _, held_ba = both_orders(levels)
        same += held_ab == held_ba and bool(held_ab)
    assert same >= 2
