"""The Stack: scheduling properties, continuity, reversal, bad input, threads."""

from __future__ import annotations

import itertools
import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from point_robot import PyLinearTask, point_robot

import smoothstack as ss
from smoothstack.exceptions import (
    DuplicateTaskError,
    InvalidInputError,
    SmoothstackError,
    UnknownTaskError,
)

I3 = np.eye(3)


def paper_tasks():
    """Section III: e1 (x = 1, y = 1) and e2 (x = 2, z = 2) on 3 DOF."""
    return (
        ss.LinearTask("e1", I3[[0, 1]], np.array([1.0, 1.0])),
        ss.LinearTask("e2", I3[[0, 2]], np.array([2.0, 2.0])),
    )


def run(stack, steps, dt, schedule=None):
    """Steps the stack, applying schedule[k] (a callable) before step k; returns q̇ (steps, nv)."""
    schedule = schedule or {}
    out = []
    for k in range(steps):
        if k in schedule:
            schedule[k](stack)
        out.append(stack.step(dt))
    return np.array(out)


def max_step_change(qdots):
    return float(np.abs(np.diff(qdots, axis=0)).max()) if len(qdots) > 1 else 0.0


# ----------------------------------------------------------------------------- basics


def test_outside_transitions_step_is_the_exact_hierarchy():
    rng = np.random.default_rng(0)
    tasks = [
        ss.LinearTask(f"t{i}", rng.standard_normal((3, 7)), rng.standard_normal(3))
        for i in range(4)
    ]
    stack = ss.Stack(7, duration=0.05)
    for t in tasks:
        stack.push(t)
    run(stack, 40, 0.01)
    assert not stack.busy
    expected = ss.solve([(t.J, t.ref) for t in tasks])
    np.testing.assert_allclose(stack.step(0.01), expected, atol=1e-10)
    assert [a.name for a in stack.active] == stack.order == ["t0", "t1", "t2", "t3"]
    assert all(a.state == "active" and a.weight == 1.0 for a in stack.active)


def test_section3_swap_passes_through_eq18():
    e1, e2 = paper_tasks()
    D, dt = 0.2, 0.01
    stack = ss.Stack(3, duration=D, profile="linear")
    stack.push(e1, duration=0.0)
    stack.push(e2, duration=0.0)
    np.testing.assert_allclose(stack.step(dt), [1, 1, 2])
    stack.swap("e1", "e2")
    q12, q21 = np.array([1.0, 1, 2]), np.array([2.0, 1, 2])
    for k in range(int(D / dt) + 1):
        alpha = min(1.0, k * dt / D)
        np.testing.assert_allclose(stack.step(dt), alpha * q21 + (1 - alpha) * q12, atol=1e-9)
    assert stack.order == ["e2", "e1"] and not stack.busy


@pytest.mark.parametrize("profile", ["linear", "smoothstep", "quintic"])
def test_profiles(profile):
    s = np.linspace(0, 1, 1001)
    a = np.array([ss._core.profile_value(profile, x) for x in s])
    assert a[0] == 0.0 and a[-1] == 1.0 and np.all(np.diff(a) >= -1e-15)
    slope = np.abs(np.diff(a) / np.diff(s)).max()
    assert slope <= ss._core.profile_max_slope(profile) + 1e-3
    assert slope >= ss._core.profile_max_slope(profile) - 1e-2
    if profile != "linear":  # C1: zero slope at both ends
        assert (a[1] - a[0]) / (s[1] - s[0]) < 1e-2


@pytest.mark.parametrize("profile", ["linear", "smoothstep", "quintic"])
def test_profile_derivatives_integrate_back_to_the_profile(profile):
    # Independent of the closed forms: the trapezoidal integrals of alpha'' and alpha' give
    # alpha' and alpha back (the reference moves of the torque level use all three).
    s = np.linspace(0.0, 1.0, 20001)
    d = {k: np.array([ss._core.profile_derivative(profile, x, k) for x in s]) for k in (0, 1, 2)}
    ds = s[1] - s[0]
    for k in (1, 2):
        integral = np.concatenate([[0.0], np.cumsum((d[k][1:] + d[k][:-1]) / 2 * ds)])
        start = d[k - 1][1] - integral[1]  # the constant, at the first inner point
        np.testing.assert_allclose(integral[1:-1] + start, d[k - 1][1:-1], atol=2e-6)
    np.testing.assert_array_equal(d[0], [ss._core.profile_value(profile, x) for x in s])
    assert ss._core.profile_derivative(profile, 1.5) == 0.0  # constant outside [0, 1]
    with pytest.raises(ss.InvalidInputError, match="order"):
        ss._core.profile_derivative(profile, 0.5, 3)
    with pytest.raises(ss.InvalidInputError, match="finite"):
        ss._core.profile_derivative(profile, float("nan"))


def test_classic_jumps_where_smooth_does_not():
    dt = 0.002
    schedule = {
        10: lambda s: s.push(paper_tasks()[0]),
        300: lambda s: s.push(paper_tasks()[1]),
        600: lambda s: s.swap("e1", "e2"),
        900: lambda s: s.remove("e2"),
    }
    classic = run(ss.Stack(3, mode="classic"), 1300, dt, schedule)
    smooth = run(ss.Stack(3, duration=0.3, mode="smooth"), 1300, dt, schedule)
    assert max_step_change(classic) >= 0.99
    # Each smooth step moves by at most (largest law difference) * max alpha' * dt / D.
    assert max_step_change(smooth) <= 2.0 * 1.5 * dt / 0.3 + 1e-12
    np.testing.assert_allclose(classic[-1], smooth[-1], atol=1e-12)


def test_insertion_in_the_middle_is_activation_then_swaps():
    rng = np.random.default_rng(1)
    a, b, c = (ss.LinearTask(n, rng.standard_normal((2, 6)), rng.standard_normal(2)) for n in "abc")
    stack = ss.Stack(6, duration=0.1, skip_compatible=False)
    stack.push(a, duration=0)
    stack.push(b, duration=0)
    stack.step(0.01)
    stack.insert(c, 0)
    run(stack, 40, 0.01)
    kinds = [(e.kind, e.task, e.other) for e in stack.events if e.kind.endswith("started")]
    assert kinds[-3:] == [
        ("activation_started", "c", ""),
        ("swap_started", "b", "c"),
        ("swap_started", "a", "c"),
    ]
    assert stack.order == ["c", "a", "b"] == [x.name for x in stack.active]


def test_removal_swaps_down_then_deactivates_and_compatible_swaps_are_skipped():
    # w (waist-like) and h conflict; r is compatible with h.
    w = ss.LinearTask("w", I3[[0]], np.array([1.0]))
    h = ss.LinearTask("h", I3[[0, 1]], np.array([2.0, 1.0]))
    r = ss.LinearTask("r", I3[[2]], np.array([3.0]))
    stack = ss.Stack(3, duration=0.1)
    for t in (w, h, r):
        stack.push(t, duration=0)
    stack.step(0.01)
    stack.remove("h")
    run(stack, 30, 0.01)
    kinds = [e.kind for e in stack.events if e.task == "h"]
    assert "swap_skipped" in kinds and kinds[-1] == "deactivation_finished"
    assert stack.order == ["w", "r"] == [x.name for x in stack.active]


def test_reversal_of_an_insertion_is_continuous():
    e1, _ = paper_tasks()
    stack = ss.Stack(3, duration=0.1, profile="linear")
    schedule = {0: lambda s: s.push(e1), 5: lambda s: s.remove("e1")}
    q = run(stack, 20, 0.01, schedule)
    assert max_step_change(q) <= np.sqrt(2) * 0.1 + 1e-9
    np.testing.assert_allclose(q[-1], 0.0)
    assert any(e.kind == "reversed" for e in stack.events)
    assert stack.order == [] and not stack.busy


def test_swap_back_reverses_from_current_alpha():
    e1, e2 = paper_tasks()
    stack = ss.Stack(3, duration=0.1, profile="linear")
    stack.push(e1, duration=0)
    stack.push(e2, duration=0)
    stack.step(0.01)
    q = run(stack, 12, 0.01, {0: lambda s: s.swap("e1", "e2"), 4: lambda s: s.swap("e1", "e2")})
    assert max_step_change(q) <= 0.1 + 1e-9  # |q[2|1] - q[1|2]| * dt / D
    np.testing.assert_allclose(q[-1], [1, 1, 2], atol=1e-12)
    assert stack.order == ["e1", "e2"]
    assert [tr.reversed for tr in stack.transitions] == []


def test_removal_of_a_task_while_others_are_removed_runs_concurrently():
    # The paper (Fig. 4): e_R starts its removal while e_H's removal is still going.
    rng = np.random.default_rng(2)
    w, h, r, l_ = (
        ss.LinearTask(n, rng.standard_normal((2, 8)), rng.standard_normal(2)) for n in "whrl"
    )
    stack = ss.Stack(8, duration=0.1, skip_compatible=False)
    for t in (w, h, r, l_):
        stack.push(t, duration=0)
    stack.step(0.01)
    schedule = {0: lambda s: s.remove("h"), 15: lambda s: s.remove("r")}
    run(stack, 80, 0.01, schedule)
    assert stack.order == ["w", "l"] == [x.name for x in stack.active]
    h_end = max(e.time for e in stack.events if e.task == "h" and e.kind.endswith("finished"))
    r_start = min(
        e.time
        for e in stack.events
        if "r" in (e.task, e.other) and e.kind == "swap_started" and e.time > 0.1
    )
    assert r_start < h_end


# ----------------------------------------------------------------------------- strategies, methods


def test_direct_strategy_is_one_blend_and_faster():
    rng = np.random.default_rng(3)
    tasks = [ss.LinearTask(n, rng.standard_normal((2, 6)), rng.standard_normal(2)) for n in "abc"]

    def make(strategy):
        s = ss.Stack(6, duration=0.1, strategy=strategy, profile="linear", skip_compatible=False)
        for t in tasks:
            s.push(t, duration=0)
        s.step(0.01)
        return s

    seq, direct = make("sequential"), make("direct")
    q_old = seq.step(0.01)
    direct.step(0.01)
    q_new = ss.solve([(t.J, t.ref) for t in tasks[::-1]])
    seq.swap("a", "c")
    direct.swap("a", "c")
    steps_seq = steps_direct = 0
    for _ in range(200):
        if seq.busy:
            seq.step(0.01)
            steps_seq += 1
        if direct.busy:
            q = direct.step(0.01)
            steps_direct += 1
            if direct.busy:  # the direct law is the blend of the old and new stacks' laws
                alpha = direct.transitions[0].alpha
                np.testing.assert_allclose(q, (1 - alpha) * q_old + alpha * q_new, atol=1e-9)
    assert seq.order == direct.order == ["c", "b", "a"]
    np.testing.assert_allclose(seq.step(0.01), direct.step(0.01), atol=1e-10)
    # One blend against three adjacent swaps (Section IV-C).
    assert steps_direct == 11 and steps_seq >= 3 * 10


def test_activation_method_reproduces_the_damped_shadowing_jump():
    # Section IV-A.2: with damping, alpha << delta shadows the task entering the blend.
    a = ss.LinearTask("a", I3[[0]], np.array([1.0]))
    b = ss.LinearTask("b", I3[[2]], np.array([2.0]))

    def jumps(method):
        s = ss.Stack(3, duration=0.2, damping=1e-2, method=method, skip_compatible=False)
        s.push(a, duration=0)
        s.push(b, duration=0)
        s.step(0.002)
        return max_step_change(run(s, 150, 0.002, {1: lambda st: st.swap("a", "b")}))

    assert jumps("activation") > 0.5
    assert jumps("blend") < 0.05


def test_activation_method_insertion_jumps_undamped():
    s = ss.Stack(3, duration=0.2, method="activation")
    q = run(s, 20, 0.01, {1: lambda st: st.push(ss.LinearTask("a", I3[[0]], np.array([1.0])))})
    assert max_step_change(q) >= 0.99  # (a J)^+ (a e) = J^+ e for any a > 0


# ----------------------------------------------------------------------------- bad input


def snapshot(stack):
    return (
        stack.order,
        stack.time,
        [(a.name, a.state, a.weight) for a in stack.active],
        [(t.kind, t.progress) for t in stack.transitions],
        len(stack.events),
    )


def test_bad_requests_raise_and_change_nothing():
    e1, e2 = paper_tasks()
    stack = ss.Stack(3, duration=0.1)
    stack.push(e1)
    stack.step(0.01)
    stack.step(0.01)
    before = snapshot(stack)
    cases = [
        (UnknownTaskError, lambda: stack.remove("nope")),
        (UnknownTaskError, lambda: stack.swap("e1", "nope")),
        (UnknownTaskError, lambda: stack.move("nope", 0)),
        (DuplicateTaskError, lambda: stack.push(ss.LinearTask("e1", I3[[2]], np.ones(1)))),
        (InvalidInputError, lambda: stack.insert(e2, 3)),
        (InvalidInputError, lambda: stack.insert(e2, -1)),
        (InvalidInputError, lambda: stack.move("e1", 1)),
        (InvalidInputError, lambda: stack.swap("e1", "e1")),
        (InvalidInputError, lambda: stack.push(e2, duration=-1.0)),
        (InvalidInputError, lambda: stack.push(e2, duration=float("nan"))),
        (InvalidInputError, lambda: stack.push(ss.LinearTask("w", np.ones((1, 4)), np.ones(1)))),
        (InvalidInputError, lambda: stack.step(-0.01)),
        (InvalidInputError, lambda: stack.step(float("nan"))),
        (InvalidInputError, lambda: stack.step(float("inf"))),
        (InvalidInputError, lambda: stack.push("not a task")),
    ]
    for exc, call in cases:
        with pytest.raises(exc):
            call()
        assert snapshot(stack) == before
    assert issubclass(UnknownTaskError, ValueError) and issubclass(
        UnknownTaskError, SmoothstackError
    )


def test_bad_task_values_raise_and_keep_the_old_ones():
    e1, _ = paper_tasks()
    J, ref = e1.J, e1.ref
    for bad in (np.full((2, 3), np.nan), np.ones((2, 4)), np.ones((3, 3))):
        with pytest.raises(InvalidInputError):
            e1.J = bad
    with pytest.raises(InvalidInputError):
        e1.set(J, np.array([np.inf, 0.0]))
    np.testing.assert_array_equal(e1.J, J)
    np.testing.assert_array_equal(e1.ref, ref)
    with pytest.raises(InvalidInputError):
        ss.LinearTask("", J, ref)
    with pytest.raises(InvalidInputError):
        ss.LinearTask("x", J, np.ones(3))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"duration": -1.0},
        {"damping": -1.0},
        {"damping": float("nan")},
        {"profile": "cubic"},
        {"mode": "fast"},
        {"strategy": "magic"},
        {"method": "svd"},
        {"compatibility_tolerance": -1.0},
    ],
)
def test_bad_settings(kwargs):
    with pytest.raises(InvalidInputError):
        ss.Stack(3, **kwargs)
    with pytest.raises(InvalidInputError):
        ss.Stack(0)


def test_python_task_producing_nan_raises_before_any_state_change():
    t = PyLinearTask("p", point_robot(), I3[[0]], np.array([1.0]))
    stack = ss.Stack(3, duration=0.05)
    stack.push(t)
    q = np.zeros(3)
    run_q = [stack.step(0.01, q) for _ in range(10)]
    np.testing.assert_allclose(run_q[-1], [1, 0, 0])
    before = snapshot(stack)
    t.bad = True
    with pytest.raises(InvalidInputError):
        stack.step(0.01, q)
    assert snapshot(stack) == before
    t.bad = False
    np.testing.assert_allclose(stack.step(0.01, q), [1, 0, 0])


def test_step_never_returns_nan_near_singularities():
    # Nearly parallel rows: the undamped law is large but finite; the damped one bounded.
    for damping in (0.0, 1e-3):
        stack = ss.Stack(2, damping=damping, duration=0.05)
        J = np.array([[1.0, 0.0], [1.0, 1e-9]])
        stack.push(ss.LinearTask("a", J, np.array([1.0, 2.0])))
        q = run(stack, 10, 0.01)
        assert np.all(np.isfinite(q))
        if damping:
            assert np.abs(q).max() < 1e3


# ----------------------------------------------------------------------------- threads


def test_requests_from_other_threads_while_stepping():
    rng = np.random.default_rng(4)
    stack = ss.Stack(6, duration=0.02)
    pool = [
        ss.LinearTask(f"t{i}", rng.standard_normal((2, 6)), rng.standard_normal(2))
        for i in range(5)
    ]
    stop = threading.Event()
    errors = []

    def hammer(seed):
        r = np.random.default_rng(seed)
        while not stop.is_set():
            t = pool[r.integers(5)]
            op = r.integers(4)
            try:
                if op == 0:
                    stack.push(t)
                elif op == 1:
                    stack.remove(t.name)
                elif op == 2:
                    stack.swap(t.name, pool[r.integers(5)].name)
                else:
                    stack.move(t.name, 0)
            except (UnknownTaskError, DuplicateTaskError, InvalidInputError):
                pass
            except Exception as err:  # noqa: BLE001 - any other error fails the test
                errors.append(err)

    threads = [threading.Thread(target=hammer, args=(i,)) for i in range(3)]
    for th in threads:
        th.start()
    try:
        for _ in range(2000):
            assert np.all(np.isfinite(stack.step(0.001)))
    finally:
        stop.set()
        for th in threads:
            th.join()
    assert not errors
    for _ in range(2000):
        if not stack.busy:
            break
        stack.step(0.01)
    assert [a.name for a in stack.active] == stack.order


# ----------------------------------------------------------------------------- properties

NV = 5
NAMES = ["a", "b", "c", "d"]


@st.composite
def scenarios(draw):
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    tasks = {}
    for name in NAMES:
        m = draw(st.integers(1, 3))
        J = rng.standard_normal((m, NV))
        if draw(st.booleans()):  # rank deficient
            J = np.outer(rng.standard_normal(m), rng.standard_normal(NV))
        tasks[name] = (J, rng.standard_normal(m))
    ops = draw(
        st.lists(
            st.tuples(
                st.integers(0, 60),  # step index
                st.sampled_from(["push", "insert", "remove", "swap", "move", "clear"]),
                st.sampled_from(NAMES),
                st.sampled_from(NAMES),
                st.integers(-1, 4),
                st.sampled_from([None, 0.03, 0.05, 0.1]),
            ),
            max_size=12,
        )
    )
    profile = draw(st.sampled_from(["linear", "smoothstep", "quintic"]))
    damping = draw(st.sampled_from([0.0, 1e-3]))
    strategy = draw(st.sampled_from(["sequential", "direct"]))
    return tasks, sorted(ops, key=lambda o: o[0]), profile, damping, strategy


def _weighted_cascade(levels, damping):
    """Eq. 8 with each level's contribution scaled by its weight (eq. 19), plain numpy."""
    q, P = np.zeros(NV), np.eye(NV)
    for J, ref, w in levels:
        A = J @ P
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        k = int((s > 1e-10 * np.linalg.norm(J)).sum())
        b = ref - J @ q
        q = q + w * (Vt[:k].T * (s[:k] / (s[:k] ** 2 + damping))) @ (U[:, :k].T @ b)
        P = P - Vt[:k].T @ Vt[:k]
    return q


def pure_law_diameter(tasks, damping):
    """Largest distance between the laws the stack blends, for these tasks.

    During transitions q̇ is a multilinear blend, in the alphas, of the laws of stacks made of
    any ordered subset of the tasks where a level being (de)activated counts with weight 0 or
    1 (a level being added below another one still being added sees that one's null space).
    """
    laws = [np.zeros(NV)]
    for k in range(1, len(NAMES) + 1):
        for perm in itertools.permutations(NAMES, k):
            for weights in itertools.product((0.0, 1.0), repeat=k):
                levels = [(*tasks[n], w) for n, w in zip(perm, weights, strict=True)]
                laws.append(_weighted_cascade(levels, damping))
    laws = np.array(laws)
    return max(np.abs(laws[:, None, :] - laws[None, :, :]).max(axis=2).max(), 1e-12)


@settings(
    max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(scenarios())
def test_random_operation_sequences(case):
    tasks, ops, profile, damping, strategy = case
    dt, default = 0.01, 0.05
    stack = ss.Stack(NV, duration=default, profile=profile, damping=damping, strategy=strategy)
    objects = {n: ss.LinearTask(n, *tasks[n]) for n in NAMES}
    expected: list[str] = []  # the order a user expects, simulated in plain Python
    diameter = pure_law_diameter(tasks, damping)
    slope = ss._core.profile_max_slope(profile)
    prev = None
    ops_by_step: dict[int, list] = {}
    for op in ops:
        ops_by_step.setdefault(op[0], []).append(op)
    for k in range(400):
        for _, op, a, b, level, duration in ops_by_step.get(k, []):
            try:
                if op == "push":
                    stack.push(objects[a], duration)
                    expected.append(a)
                elif op == "insert":
                    stack.insert(objects[a], level, duration)
                    expected.insert(level, a)
                elif op == "remove":
                    stack.remove(a, duration)
                    expected.remove(a)
                elif op == "swap":
                    stack.swap(a, b, duration)
                    i, j = expected.index(a), expected.index(b)
                    expected[i], expected[j] = expected[j], expected[i]
                elif op == "move":
                    stack.move(a, level, duration)
                    expected.remove(a)
                    expected.insert(level, a)
                else:
                    stack.clear(duration)
                    expected.clear()
            except (UnknownTaskError, DuplicateTaskError, InvalidInputError):
                pass  # documented errors only; anything else fails the test
            assert stack.order == expected
        transitions = stack.transitions
        q = stack.step(dt)
        assert np.all(np.isfinite(q))
        if prev is not None:
            # Every transition moves alpha by at most max|alpha'| dt / D, and q̇ is a
            # multilinear blend of pure stack laws: |dq| <= diameter * sum |d alpha|.
            durations = [t.duration for t in stack.transitions] + [t.duration for t in transitions]
            n = max(len(stack.transitions), len(transitions))
            bound = diameter * slope * dt / min(durations, default=default) * max(n, 1) * 1.05
            assert np.abs(q - prev).max() <= bound + 2e-6, (k, stack.events[-5:])
        prev = q
        if k > 61 and not stack.busy:
            break
    assert not stack.busy
    assert [a.name for a in stack.active] == stack.order == expected
    # Outside transitions: the exact hierarchy of the final order.
    final = ss.solve([tasks[n] for n in expected], damping=damping) if expected else np.zeros(NV)
    np.testing.assert_allclose(stack.step(dt), final, atol=1e-9)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.integers(0, 2))
def test_levels_above_a_transition_keep_their_exact_solution(seed, level):
    rng = np.random.default_rng(seed)
    tasks = [
        ss.LinearTask(f"t{i}", rng.standard_normal((2, 9)), rng.standard_normal(2))
        for i in range(4)
    ]
    stack = ss.Stack(9, duration=0.1, skip_compatible=False)
    for t in tasks:
        stack.push(t, duration=0)
    stack.step(0.01)
    stack.swap(f"t{level}", f"t{level + 1}")
    top = ss.solve([(t.J, t.ref) for t in tasks[:level]]) if level else None
    for _ in range(12):
        q = stack.step(0.01)
        for i in range(level):
            expected = tasks[i].J @ top - tasks[i].ref
            np.testing.assert_allclose(tasks[i].J @ q - tasks[i].ref, expected, atol=1e-9)


def test_clear_during_a_direct_blend_with_python_tasks():
    # Regression: the blend's target tasks were released by a clear() under way, and the core
    # then evaluated a freed task (here Python tasks, called back from C++).
    robot = point_robot()
    a = PyLinearTask("a", robot, I3[[0]], np.array([1.0]))
    b = PyLinearTask("b", robot, I3[[1]], np.array([2.0]))
    stack = ss.Stack(3, strategy="direct", duration=0.3)
    q = np.zeros(3)
    schedule = {
        2: lambda s: s.push(a),
        4: lambda s: s.push(ss.LinearTask("l", I3[[2]], np.ones(1))),
    }
    schedule[10] = lambda s: s.push(b)
    schedule[16] = lambda s: s.clear()
    out = []
    for k in range(60):
        if k in schedule:
            schedule[k](stack)
        out.append(stack.step(0.05, q))
    assert np.all(np.isfinite(out))
    assert max_step_change(np.array(out)) <= 2.0 * 1.5 * 0.05 / 0.3 + 1e-9
    assert not stack.busy and stack.order == [] and stack.active == []


def test_event_log_is_bounded():
    stack = ss.Stack(3, duration=0.0, max_events=50)
    task = ss.LinearTask("a", I3[[0]], np.ones(1))
    for _ in range(100):
        stack.push(task)
        stack.step(0.01)
        stack.remove("a")
        stack.step(0.01)
    events = stack.events
    assert 25 <= len(events) <= 50
    assert events[-1].kind == "deactivation_finished"
    assert all(a.time <= b.time for a, b in zip(events, events[1:], strict=False))
    with pytest.raises(InvalidInputError):
        ss.Stack(3, max_events=-1)


def test_solve_of_no_level_is_zero():
    np.testing.assert_array_equal(ss.solve([], nv=4), np.zeros(4))
    np.testing.assert_array_equal(ss.HierarchicalSolver(4).solve([]), np.zeros(4))
    with pytest.raises(InvalidInputError):
        ss.solve([])
    with pytest.raises(InvalidInputError):
        ss.solve([(np.ones((1, 3)), np.ones(1))], nv=4)
