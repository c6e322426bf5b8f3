"""Property-based schedule fuzzer (issue 10): random stacks of LinearTasks, random schedules.

Random stacks (nv 2..6, tasks of 1..3 rows, random, rank-deficient and conflicting Jacobians,
damping 0 or > 0) go through random schedules of push / insert / remove / swap / move / clear
/ replace with random durations (0 included), reversals (an operation undone while it is under
way) and invalid requests mixed in, in every mode, strategy and method. At every step:

* q̇ is finite;
* q̇ is exactly the blend the stack reports: the sum over ``stack.blend()`` of each law's
  weight times that law's strict hierarchy computed by the numpy reference from the tasks'
  J and ref (its levels' scales and dampings as reported), the weights positive and summing
  to 1, every law made of the stack's tasks (both methods, every strategy);
* in classic mode, and at rest in every mode, q̇ is the strict hierarchy of the requested order;
* an invalid request raises the documented error and changes nothing;
* the event log stays within ``max_events``.

At the end, once the stack is at rest, the active stack is the requested order.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import smoothstack as ss
from smoothstack.exceptions import DuplicateTaskError, InvalidInputError, UnknownTaskError

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

DT = 0.01
OPS = [
    "push",
    "insert",
    "remove",
    "remove",
    "swap",
    "swap",
    "move",
    "move",
    "clear",
    "replace",
    "replace",
    "undo",
    "undo",
    "bad",
]
BAD = ["duplicate", "unknown", "self_swap", "level", "duration", "columns"]
DURATIONS = [None, 0.0, 0.02, 0.05, 0.1, 0.2]


def draw_tasks(rng, nv):
    """Name -> (J, ref): random, rank-deficient, sparse, or conflicting with an earlier task."""
    tasks = {}
    for i in range(rng.integers(1, 5)):
        m = int(rng.integers(1, 4))
        kind = rng.choice(["random", "rank_deficient", "conflict", "sparse"])
        J = rng.standard_normal((m, nv))
        if kind == "sparse":  # on some coordinates only: often compatible with the others
            J[:, rng.random(nv) < 0.5] = 0.0
        elif kind == "rank_deficient" and m > 1:
            J = np.outer(rng.standard_normal(m), rng.standard_normal(nv))
        elif kind == "conflict" and tasks:
            # rows of an earlier task (exactly: their projected rank is 0 below it), new refs
            J0, _ = tasks[sorted(tasks)[int(rng.integers(len(tasks)))]]
            J = np.vstack([J0, rng.standard_normal((m, nv))])[:m]
        tasks[f"t{i}"] = (J, rng.standard_normal(m))
    return tasks


def law_of(tasks, law, nv):
    """The numpy reference of one law of ``stack.blend()``: its scaled levels, their dampings."""
    levels, dampings = [], []
    for level in law.levels:
        J = np.vstack([s * tasks[n][0] for n, s in zip(level.tasks, level.scales, strict=True)])
        r = np.concatenate(
            [s * tasks[n][1] for n, s in zip(level.tasks, level.scales, strict=True)]
        )
        levels.append((J, r))
        dampings.append(level.damping)
    return R.hierarchy(levels, nv, damping=dampings) if levels else np.zeros(nv)


def blended(stack, tasks, nv):
    """Sum of weight * reference(law) over the laws the last step reports, checking the laws."""
    laws = stack.blend()
    assert laws, "a step always blends at least one law"
    weights = np.array([law.weight for law in laws])
    assert np.all(weights > 0.0) and abs(weights.sum() - 1.0) <= 1e-12, weights
    for law in laws:
        names = [n for level in law.levels for n in level.tasks]
        assert set(names) <= set(tasks) and len(names) == len(set(names)), names
    return sum(law.weight * law_of(tasks, law, nv) for law in laws), laws


def strict(tasks, order, nv, damping):
    if not order:
        return np.zeros(nv)
    return R.hierarchy([tasks[n] for n in order], nv, damping=damping)


def snapshot(stack):
    return (
        stack.order,
        len(stack.events),
        [(t.kind, tuple(t.tasks), t.progress, t.reversed) for t in stack.transitions],
        stack.busy,
    )


class Schedule:
    """Applies drawn operations to a stack and, in plain Python, to the order a user expects."""

    def __init__(self, stack, objects, nv):
        self.stack, self.objects, self.nv = stack, objects, nv
        self.expected: list[str] = []
        self.last = None  # the last valid operation, for "undo"

    def valid(self, op, pick, level, duration):
        s, exp = self.stack, self.expected
        absent = [n for n in self.objects if n not in exp]
        if op in ("push", "insert") and absent:
            name = absent[pick % len(absent)]
            if op == "push":
                s.push(self.objects[name], duration)
                exp.append(name)
            else:
                level %= len(exp) + 1
                s.insert(self.objects[name], level, duration)
                exp.insert(level, name)
            self.last = ("remove", name)
        elif op == "remove" and exp:
            name = exp[pick % len(exp)]
            i = exp.index(name)
            s.remove(name, duration)
            exp.remove(name)
            self.last = ("insert", name, i)
        elif op == "swap" and len(exp) > 1:
            i = pick % len(exp)
            j = (i + 1 + level % (len(exp) - 1)) % len(exp)
            a, b = exp[i], exp[j]
            s.swap(a, b, duration)
            exp[i], exp[j] = b, a
            self.last = ("swap", a, b)
        elif op == "move" and exp:
            name = exp[pick % len(exp)]
            old = exp.index(name)
            level %= len(exp)
            s.move(name, level, duration)
            exp.remove(name)
            exp.insert(level, name)
            self.last = ("move", name, old)
        elif op == "replace" and exp and absent:
            name = exp[pick % len(exp)]
            new = absent[level % len(absent)]
            s.replace(name, self.objects[new], duration)
            exp[exp.index(name)] = new
            self.last = ("replace", new, name)
        elif op == "clear":
            s.clear(duration)
            self.last = ("restore", list(exp))
            exp.clear()
        elif op == "undo" and self.last is not None:
            self.undo(duration)

    def undo(self, duration):
        # The inverse of the last operation: it reverses the transitions it started.
        s, exp, last = self.stack, self.expected, self.last
        self.last = None
        kind = last[0]
        if kind == "remove" and last[1] in exp:
            s.remove(last[1], duration)
            exp.remove(last[1])
        elif kind == "insert" and last[1] not in exp:
            level = min(last[2], len(exp))
            s.insert(self.objects[last[1]], level, duration)
            exp.insert(level, last[1])
        elif kind == "swap" and last[1] in exp and last[2] in exp:
            s.swap(last[1], last[2], duration)
            i, j = exp.index(last[1]), exp.index(last[2])
            exp[i], exp[j] = exp[j], exp[i]
        elif kind == "move" and last[1] in exp:
            level = min(last[2], len(exp) - 1)
            s.move(last[1], level, duration)
            exp.remove(last[1])
            exp.insert(level, last[1])
        elif kind == "replace" and last[1] in exp and last[2] not in exp:
            s.replace(last[1], self.objects[last[2]], duration)
            exp[exp.index(last[1])] = last[2]
        elif kind == "restore":
            for name in last[1]:
                if name not in exp:
                    s.push(self.objects[name], duration)
                    exp.append(name)

    def invalid(self, kind, pick):
        """A request that is invalid in the current state; returns (call, expected error)."""
        s, exp = self.stack, self.expected
        n = len(exp)
        if kind == "duplicate" and exp:
            return lambda: s.push(self.objects[exp[pick % n]]), DuplicateTaskError
        if kind == "self_swap" and exp:
            name = exp[pick % n]
            return lambda: s.swap(name, name), InvalidInputError
        if kind == "level":
            if exp and pick % 2:
                return lambda: s.move(exp[0], n + pick % 3), InvalidInputError
            absent = [x for x in self.objects if x not in exp]
            if absent:
                task = self.objects[absent[0]]
                return lambda: s.insert(task, n + 1 + pick % 3), InvalidInputError
        if kind == "duration":
            bad = [-0.1, math.nan, math.inf][pick % 3]
            if exp:
                return lambda: s.remove(exp[0], bad), InvalidInputError
            return lambda: s.clear(bad), InvalidInputError
        if kind == "columns":
            wrong = ss.LinearTask("wrong", np.ones((1, self.nv + 1)), np.ones(1))
            return lambda: s.push(wrong), InvalidInputError
        return lambda: s.remove("no such task"), UnknownTaskError


def check_schedule(tasks, nv, options, ops):
    """Runs ``ops`` = [(step, op, pick, level, duration, bad)] on a new stack, checking every step.

    ``op`` is one of OPS; ``pick`` and ``level`` choose, modulo what exists at that moment, the
    task and level of a valid request; ``bad`` the kind of an invalid one (op ``"bad"``).
    """
    stack = ss.Stack(nv, **options)
    damping, mode = options["damping"], options["mode"]
    objects = {n: ss.LinearTask(n, J, ref) for n, (J, ref) in tasks.items()}
    schedule = Schedule(stack, objects, nv)
    by_step: dict[int, list] = {}
    for op in sorted(ops, key=lambda o: o[0]):
        by_step.setdefault(op[0], []).append(op[1:])

    def step():
        q = stack.step(DT)
        assert np.all(np.isfinite(q))
        assert len(stack.events) <= options["max_events"]
        expected, laws = blended(stack, tasks, nv)
        np.testing.assert_allclose(q, expected, atol=1e-8 * (1 + np.abs(expected).max()))
        if mode == "classic" or not stack.busy:
            law = strict(tasks, stack.order, nv, damping)
            np.testing.assert_allclose(q, law, atol=1e-8 * (1 + np.abs(law).max()))
            assert len(laws) == 1 and [lv.tasks for lv in laws[0].levels] == [
                [n] for n in stack.order
            ]
        return q

    for k in range(max(by_step, default=0) + 1):
        for op, pick, level, duration, bad in by_step.get(k, []):
            if op == "bad":
                call, error = schedule.invalid(bad, pick)
                before = snapshot(stack)
                try:
                    call()
                except error:
                    pass
                else:
                    raise AssertionError(f"{bad}: no {error.__name__}")
                assert snapshot(stack) == before
            else:
                schedule.valid(op, pick, level, duration)
            assert stack.order == schedule.expected
        step()
    # Every transition ends: at most a few durations per task and operation.
    for _ in range(400):
        if not stack.busy:
            break
        step()
    assert not stack.busy
    assert [a.name for a in stack.active] == stack.order == schedule.expected
    step()
    return stack


def random_op(rng, last_step=20):
    return (
        int(rng.integers(0, last_step)),
        OPS[rng.integers(len(OPS))],
        int(rng.integers(100)),  # which task
        int(rng.integers(100)),  # which level
        DURATIONS[rng.integers(len(DURATIONS))],
        BAD[rng.integers(len(BAD))],
    )


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_random_schedules_keep_the_laws_of_the_stack(seed):
    # Everything comes from the seed: hypothesis' own choices favour the first of each list,
    # and every combination of mode, strategy, method and damping must be well covered.
    rng = np.random.default_rng(seed)
    nv = int(rng.integers(2, 7))
    tasks = draw_tasks(rng, nv)
    options = {
        "duration": float(rng.choice([0.0, 0.05, 0.15])),
        "profile": str(rng.choice(["linear", "smoothstep", "quintic"])),
        "mode": str(rng.choice(["smooth", "smooth", "classic"])),
        "damping": float(rng.choice([0.0, 1e-3, 1e-2, 0.1])),
        "strategy": str(rng.choice(["sequential", "direct"])),
        "method": str(rng.choice(["blend", "blend", "activation"])),
        "max_events": int(rng.integers(4, 41)),
    }
    # Dense schedules (4 to 16 requests over 20 steps), after most tasks were pushed at the
    # start with their own durations (concurrent activations).
    ops = [
        (0, "push", 0, 0, DURATIONS[rng.integers(len(DURATIONS))], "")
        for _ in range(len(tasks) - rng.integers(2))
    ]
    ops += [random_op(rng) for _ in range(rng.integers(4, 17))]
    check_schedule(tasks, nv, options, ops)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_removals_of_damped_compatible_tasks(seed):
    # Tasks that fit together (rows <= nv): undamped, their orders give the same law, so a
    # removal deactivates the task in place instead of swapping it down (issue 10, section 8);
    # with reversals (the task pushed back) and other requests under way.
    rng = np.random.default_rng(seed)
    nv = int(rng.integers(3, 7))
    tasks, rows = {}, 0
    for i in range(rng.integers(2, 4)):
        m = int(rng.integers(1, 3)) if i else 1  # two tasks always fit (nv >= 3)
        if rows + m > nv:
            break
        rows += m
        tasks[f"t{i}"] = (rng.standard_normal((m, nv)), rng.standard_normal(m))
    options = {
        "duration": float(rng.choice([0.05, 0.15])),
        "profile": "smoothstep",
        "mode": "smooth",
        "damping": float(rng.choice([1e-3, 1e-2])),
        "strategy": "sequential",
        "method": "blend",
        "max_events": 30,
    }
    ops = [(0, "push", 0, 0, 0.0, "") for _ in tasks]
    ops += [(1, "remove", int(rng.integers(len(tasks) - 1)), 0, None, "")]
    ops += [random_op(rng, 15) for _ in range(rng.integers(0, 4))]
    check_schedule(tasks, nv, options, ops)
