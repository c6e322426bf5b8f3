"""The Stack's control law during transitions, against the numpy reference (eq. 18, eq. 19).

Timing convention under test: a request is applied at the next step(); the first step after
it has alpha = 0, and alpha advances by profile(k dt / D) per step (k = 0, 1, ...).
dt = 1/16 and D = 1/2 are exact in binary, so progress k/8 has no rounding.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

DT = 1.0 / 16.0
D = 0.5
K = int(round(D / DT))  # 8 steps per transition
TOL = 1e-9

PROFILES = {
    "linear": lambda s: s,
    "smoothstep": lambda s: 3 * s**2 - 2 * s**3,
    "quintic": lambda s: 10 * s**3 - 15 * s**4 + 6 * s**5,
}


@pytest.fixture(scope="module")
def ss():
    import smoothstack

    smoothstack.Stack  # noqa: B018 -- raises if the Stack is not available
    smoothstack.LinearTask  # noqa: B018
    return smoothstack


assert_close = R.assert_close


def settle(stack, max_steps=2000):
    """Step until no request or transition is pending; return the last qdot."""
    for _ in range(max_steps):
        stack.step(DT)
        if not stack.busy:
            return np.array(stack.step(DT), float)
    raise AssertionError("stack still busy")


def make_stack(ss, tasks, nv, **kwargs):
    opts = dict(duration=D, profile="linear", mode="smooth")
    opts.update(kwargs)
    stack = ss.Stack(nv, **opts)
    for name, (J, ref) in tasks.items():
        stack.push(ss.LinearTask(name, J, ref))
    settle(stack)
    assert list(stack.order) == list(tasks)
    return stack


def levels_of(order, tasks):
    return [tasks[name] for name in order]


def random_tasks(seed, nv=6, sizes=(2, 2, 2, 2), prefix="t"):
    rng = np.random.default_rng(seed)
    return {
        f"{prefix}{i}": (rng.standard_normal((m, nv)), rng.standard_normal(m))
        for i, m in enumerate(sizes)
    }


def chain_tasks(seed, nv=6, count=4):
    """Tasks t_k acting on span(u_k, u_{k+1}) of a random orthonormal basis.

    Consecutive tasks share one direction with different references: every adjacent pair
    conflicts, yet the levels below keep some freedom (the stack's rank is count + 1).
    """
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.standard_normal((nv, nv)))
    tasks = {}
    for k in range(count):
        M = rng.standard_normal((2, 2)) + 2 * np.eye(2)
        tasks[f"t{k}"] = (M @ U[:, [k, k + 1]].T, rng.standard_normal(2))
    return tasks


# ----------------------------------------------------------------------------- Section III


def section3_tasks():
    e1, e2 = R.section3_example()
    return {"e1": e1, "e2": e2}


class TestSection3Swap:
    def test_before_swap_is_hierarchy(self, ss):
        stack = make_stack(ss, section3_tasks(), 3)
        np.testing.assert_allclose(stack.step(DT), [1.0, 1.0, 2.0], atol=1e-12)

    def test_linear_swap_passes_through_segment(self, ss):
        stack = make_stack(ss, section3_tasks(), 3)
        stack.swap("e1", "e2")
        q12, q21 = np.array([1.0, 1.0, 2.0]), np.array([2.0, 1.0, 2.0])
        for k in range(K + 1):
            q = np.array(stack.step(DT), float)
            alpha = k * DT / D
            expected = alpha * q21 + (1 - alpha) * q12
            np.testing.assert_allclose(q, expected, atol=1e-10, err_msg=f"step {k}, alpha {alpha}")
        for _ in range(3):
            np.testing.assert_allclose(stack.step(DT), q21, atol=1e-12)
        assert list(stack.order) == ["e2", "e1"]
        assert not stack.busy

    @pytest.mark.parametrize("profile", ["smoothstep", "quintic"])
    def test_profiles(self, ss, profile):
        stack = make_stack(ss, section3_tasks(), 3, profile=profile)
        stack.swap("e1", "e2")
        for k in range(K + 1):
            q = np.array(stack.step(DT), float)
            alpha = PROFILES[profile](k * DT / D)
            np.testing.assert_allclose(q, [1 + alpha, 1, 2], atol=1e-10, err_msg=f"step {k}")

    def test_transition_alpha_reported(self, ss):
        stack = make_stack(ss, section3_tasks(), 3)
        stack.swap("e1", "e2")
        seen = []
        for _ in range(K):
            q = np.array(stack.step(DT), float)
            tr = list(stack.transitions)
            assert len(tr) == 1, tr
            assert tr[0].kind == "swap"
            seen.append(tr[0].alpha)
            # the reported alpha is the one of the qdot just computed
            assert tr[0].alpha == pytest.approx(q[0] - 1.0, abs=1e-10)
        np.testing.assert_allclose(seen, np.arange(K) / K, atol=1e-10)

    def test_classic_swap_is_instant(self, ss):
        stack = make_stack(ss, section3_tasks(), 3, mode="classic")
        stack.swap("e1", "e2")
        np.testing.assert_allclose(stack.step(DT), [2.0, 1.0, 2.0], atol=1e-12)

    def test_swap_duration_argument(self, ss):
        stack = make_stack(ss, section3_tasks(), 3)
        stack.swap("e1", "e2", duration=2 * D)
        for k in range(2 * K + 1):
            q = np.array(stack.step(DT), float)
            np.testing.assert_allclose(q[0], 1 + k / (2 * K), atol=1e-10, err_msg=f"step {k}")


# ----------------------------------------------------------------------------- n tasks


@pytest.mark.parametrize("seed", range(4))
class TestStackMath:
    def test_steady_state_is_reference_hierarchy(self, ss, seed):
        tasks = random_tasks(seed)
        stack = make_stack(ss, tasks, 6)
        for _ in range(3):
            assert_close(stack.step(DT), R.hierarchy(levels_of(stack.order, tasks), 6))

    @pytest.mark.parametrize("i", [0, 1, 2])
    def test_adjacent_swap_blends_both_orders(self, ss, seed, i):
        tasks = chain_tasks(10 + seed)
        stack = make_stack(ss, tasks, 6, skip_compatible=False)
        order_a = list(stack.order)
        order_b = list(order_a)
        order_b[i], order_b[i + 1] = order_b[i + 1], order_b[i]
        q_a = R.hierarchy(levels_of(order_a, tasks), 6)
        q_b = R.hierarchy(levels_of(order_b, tasks), 6)
        assert np.linalg.norm(q_a - q_b) > 1e-3, "test premise: the two orders must differ"
        stack.swap(order_a[i], order_a[i + 1])
        for k in range(K + 1):
            q = stack.step(DT)
            alpha = k * DT / D
            assert_close(q, (1 - alpha) * q_a + alpha * q_b, what=f"step {k}")
            # eq. 18 at level i+1 then eq. 5 below is the same (affine cascade)
            assert_close(q, R.blend_swap(levels_of(order_a, tasks), i, alpha, 6))
        settle(stack)
        assert list(stack.order) == order_b
        assert_close(stack.step(DT), q_b)

    def test_damped_swap_blends_damped_orders(self, ss, seed):
        tasks = chain_tasks(20 + seed)
        delta = 0.05
        stack = make_stack(ss, tasks, 6, skip_compatible=False, damping=delta)
        order_a = list(stack.order)
        assert_close(stack.step(DT), R.hierarchy(levels_of(order_a, tasks), 6, damping=delta))
        stack.swap(order_a[1], order_a[2])
        for k in range(K + 1):
            q = stack.step(DT)
            expected = R.blend_swap(levels_of(order_a, tasks), 1, k * DT / D, 6, damping=delta)
            assert_close(q, expected, what=f"step {k}")

    def test_activation_at_bottom_is_eq19(self, ss, seed):
        tasks = random_tasks(30 + seed, sizes=(2, 1, 2))
        stack = make_stack(ss, tasks, 6)
        rng = np.random.default_rng(seed)
        new = (rng.standard_normal((2, 6)), rng.standard_normal(2))
        stack.push(ss.LinearTask("new", *new))
        levels = levels_of(list(tasks), tasks) + [new]
        q_without = R.hierarchy(levels[:-1], 6)
        q_with = R.hierarchy(levels, 6)
        assert np.linalg.norm(q_with - q_without) > 1e-2, "test premise"
        for k in range(K + 1):
            q = stack.step(DT)
            assert_close(q, R.activation_bottom(levels, k * DT / D, 6), what=f"step {k}")
        settle(stack)
        assert list(stack.order) == [*tasks, "new"]
        assert_close(stack.step(DT), q_with)

    def test_deactivation_at_bottom_is_eq19(self, ss, seed):
        tasks = random_tasks(40 + seed, sizes=(2, 1, 2))
        stack = make_stack(ss, tasks, 6)
        levels = levels_of(list(tasks), tasks)
        stack.remove("t2")
        for k in range(K + 1):
            q = stack.step(DT)
            assert_close(q, R.activation_bottom(levels, 1 - k * DT / D, 6), what=f"step {k}")
        settle(stack)
        assert list(stack.order) == ["t0", "t1"]
        assert_close(stack.step(DT), R.hierarchy(levels[:2], 6))

    def test_levels_above_swap_unaffected(self, ss, seed):
        # during a swap of levels 2, 3 the residual of levels 0, 1 stays the strict one
        tasks = chain_tasks(50 + seed)
        stack = make_stack(ss, tasks, 6, skip_compatible=False)
        order = list(stack.order)
        q0 = R.hierarchy(levels_of(order, tasks), 6)
        stack.swap(order[2], order[3])
        for k in range(K + 1):
            q = np.asarray(stack.step(DT), float)
            for name in order[:2]:
                J, _ = tasks[name]
                assert_close(J @ q, J @ q0, what=f"step {k}, task {name}")


class TestDistantSwap:
    def test_distant_swap_ends_on_target_order(self, ss):
        tasks = chain_tasks(60)
        stack = make_stack(ss, tasks, 6, skip_compatible=False)
        stack.swap("t0", "t3")
        qs = [np.array(stack.step(DT), float)]
        while stack.busy:
            qs.append(np.array(stack.step(DT), float))
            assert len(qs) < 1000
        assert list(stack.order) == ["t3", "t1", "t2", "t0"]
        assert_close(stack.step(DT), R.hierarchy(levels_of(stack.order, tasks), 6))
        # the control stays continuous: steps of at most O(dt / D) of the total change
        jumps = np.abs(np.diff(np.array(qs), axis=0)).max()
        span = np.abs(np.array(qs)).max()
        assert jumps < 0.5 * span, f"jump {jumps:.3g} vs span {span:.3g}"


# ----------------------------------------------------------------------------- composed ops


def follow(outputs, phases, what=""):
    """Check that ``outputs`` walk through ``phases`` in order.

    ``phases`` is a list of functions ``alpha -> q``; each output must equal
    ``phases[p](j / K)`` for some (p, j) that never goes back (lexicographically), and the
    last output must be the end of the last phase. Robust to whether a new phase starts on
    the step where the previous one ends or on the next one.
    """
    grid = [[np.asarray(ph(j / K), float) for j in range(K + 1)] for ph in phases]
    cur = (0, 0)
    for k, q in enumerate(outputs):
        q = np.asarray(q, float)
        found = None
        for p in range(cur[0], len(phases)):
            for j in range(cur[1] if p == cur[0] else 0, K + 1):
                ref = grid[p][j]
                if np.linalg.norm(q - ref) <= TOL * max(1.0, np.linalg.norm(ref)):
                    found = (p, j)
                    break
            if found:
                break
        assert found is not None, f"{what}: step {k} matches no later phase point: {q}"
        cur = found
    last = grid[-1][K]
    err = np.linalg.norm(np.asarray(outputs[-1], float) - last)
    assert err <= TOL * max(1.0, np.linalg.norm(last)), f"{what}: did not end on the last phase"


def run_until_idle(stack, max_steps=500):
    out = [np.array(stack.step(DT), float)]
    while stack.busy:
        out.append(np.array(stack.step(DT), float))
        assert len(out) < max_steps, "stack still busy"
    return out


class TestComposedOperations:
    def test_insert_is_activation_then_swaps_up(self, ss):
        tasks = chain_tasks(70, count=3)
        stack = make_stack(ss, tasks, 6, skip_compatible=False)
        rng = np.random.default_rng(70)
        new = (rng.standard_normal((2, 6)), rng.standard_normal(2))
        stack.insert(ss.LinearTask("new", *new), 1)
        base = levels_of(["t0", "t1", "t2"], tasks)
        bottom = [*base, new]  # t0 t1 t2 new
        mid = [base[0], base[1], new, base[2]]  # t0 t1 new t2

        phases = [
            lambda a: R.activation_bottom(bottom, a, 6),
            lambda a: R.blend_swap(bottom, 2, a, 6),
            lambda a: R.blend_swap(mid, 1, a, 6),
        ]
        follow(run_until_idle(stack), phases, "insert")
        assert list(stack.order) == ["t0", "new", "t1", "t2"]

    def test_remove_is_swaps_down_then_deactivation(self, ss):
        tasks = chain_tasks(71, count=3)
        stack = make_stack(ss, tasks, 6, skip_compatible=False)
        stack.remove("t0")
        lv = levels_of(["t0", "t1", "t2"], tasks)
        after1 = [lv[1], lv[0], lv[2]]  # t1 t0 t2
        after2 = [lv[1], lv[2], lv[0]]  # t1 t2 t0
        phases = [
            lambda a: R.blend_swap(lv, 0, a, 6),
            lambda a: R.blend_swap(after1, 1, a, 6),
            lambda a: R.activation_bottom(after2, 1 - a, 6),
        ]
        follow(run_until_idle(stack), phases, "remove")
        assert list(stack.order) == ["t1", "t2"]
        assert_close(stack.step(DT), R.hierarchy(after2[:2], 6))

    def test_move_down_is_successive_adjacent_swaps(self, ss):
        tasks = chain_tasks(72, count=4)
        stack = make_stack(ss, tasks, 6, skip_compatible=False)
        stack.move("t0", 2)
        lv = levels_of(["t0", "t1", "t2", "t3"], tasks)
        after1 = [lv[1], lv[0], lv[2], lv[3]]
        phases = [
            lambda a: R.blend_swap(lv, 0, a, 6),
            lambda a: R.blend_swap(after1, 1, a, 6),
        ]
        follow(run_until_idle(stack), phases, "move")
        assert list(stack.order) == ["t1", "t2", "t0", "t3"]

    def test_classic_push_is_instant(self, ss):
        tasks = chain_tasks(73, count=2)
        stack = make_stack(ss, tasks, 6, mode="classic")
        rng = np.random.default_rng(73)
        new = (rng.standard_normal((2, 6)), rng.standard_normal(2))
        stack.push(ss.LinearTask("new", *new))
        q = stack.step(DT)
        assert_close(q, R.hierarchy([*levels_of(["t0", "t1"], tasks), new], 6))

    def test_compatible_swap_is_skipped_without_jump(self, ss):
        # two tasks on orthogonal directions: the order does not matter, swap at once
        eye = np.eye(4)
        tasks = {"a": (eye[[0, 1]], np.array([1.0, 2.0])), "b": (eye[[2]], np.array([3.0]))}
        stack = make_stack(ss, tasks, 4)
        q0 = np.array(stack.step(DT), float)
        stack.swap("a", "b")
        q1 = np.array(stack.step(DT), float)
        np.testing.assert_allclose(q1, q0, atol=1e-12)
        np.testing.assert_allclose(q1, [1.0, 2.0, 3.0, 0.0], atol=1e-12)
        assert list(stack.order) == ["b", "a"]
        assert not stack.busy


class TestDirectStrategy:
    def test_direct_distant_swap_is_one_blend(self, ss):
        # strategy="direct": one blend between the old and the new stack's laws
        tasks = chain_tasks(80)
        stack = make_stack(ss, tasks, 6, skip_compatible=False, strategy="direct")
        old = list(stack.order)
        stack.swap("t0", "t3")
        new = ["t3", "t1", "t2", "t0"]
        q_old = R.hierarchy(levels_of(old, tasks), 6)
        q_new = R.hierarchy(levels_of(new, tasks), 6)
        assert np.linalg.norm(q_old - q_new) > 1e-3
        for k in range(K + 1):
            alpha = k * DT / D
            assert_close(stack.step(DT), (1 - alpha) * q_old + alpha * q_new, what=f"step {k}")
        settle(stack)
        assert list(stack.order) == new


class TestReportedWeights:
    def test_active_alpha_is_the_weight_used_in_the_step(self, ss):
        # contract: stack.active is "the stack as computed now": ActiveEntry(..., weight)
        tasks = chain_tasks(90, count=2)
        stack = make_stack(ss, tasks, 6)
        rng = np.random.default_rng(90)
        new = (rng.standard_normal((2, 6)), rng.standard_normal(2))
        stack.push(ss.LinearTask("new", *new))
        levels = [*levels_of(["t0", "t1"], tasks), new]
        for k in range(K):
            q = stack.step(DT)
            alpha = k * DT / D
            assert_close(q, R.activation_bottom(levels, alpha, 6), what=f"step {k}")
            entry = {e.name: e for e in stack.active}["new"]
            assert entry.weight == pytest.approx(alpha, abs=1e-12), f"step {k}"
            assert {e.name: e for e in stack.active}["t0"].weight == pytest.approx(1.0)
