"""Schedule fuzzer at the torque level (issue 22): the velocity fuzzer's schedules over x = (v̇, f).

Stacks over x on TALOS (two 6D soles) and Solo-12 (four point feet) at a seeded random state:
level 0 is the floating-base rows (``FloatingBaseTask``) and one level per declared contact,
rigid (``ContactTask``) or released (``ZeroForceTask``); then three acceleration tasks drawn
from a CoM task, a hand (or foot) frame task, a posture task on some joints and a task written
in Python (a ``smoothstack.tasks.Task`` subclass, on a carrier robot of nx coordinates, that
raises at random steps); then the force regularisation. Random schedules of insert / remove /
swap / move / replace of the acceleration tasks and contact releases and makes
(``Stack.replace`` ContactTask ↔ ZeroForceTask), with random durations (0 included), run
concurrently, in both modes and both strategies, with invalid requests mixed in. At every step:

* x is finite and the event log stays within ``max_events``;
* the floating-base rows hold (to 1e-8 m·g), every contact no transition involves holds if
  rigid (J_c v̇ + J̇_c v = 0) and has no force if released;
* x is exactly the blend the stack reports: Σ weight · law over ``stack.blend()``, each law
  the strict law of its stack from the equations (:func:`blended`; the activation method's
  weighted levels are checked at rest only), and, blend method, in the componentwise box of
  the strict laws of every order of every subset of the tasks below level 0, for every
  rigid/released state of the contacts (:func:`law_box`);
* in classic mode, and at rest in every mode, x is the strict law of the requested stack;
* a failing step (the Python task raising, or a task made before a contact change) raises
  InvalidInputError and changes nothing, and the next good step gives the x of a twin stack
  that had the same requests and no failure; an invalid request raises its typed error and
  changes nothing.

The state (q, v) is fixed during a schedule, so the laws are computed once per schedule (the
numpy cascade of reference.py, from the equations).
"""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import smoothstack as ss
from smoothstack import _core
from smoothstack.exceptions import DuplicateTaskError, InvalidInputError, UnknownTaskError

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as R  # noqa: E402

DT = 0.01
DURATIONS = [None, 0.0, 0.02, 0.05]
OPS = ["insert", "insert", "remove", "swap", "move", "replace", "contact", "contact", "bad", "bad"]
BAD = ["duplicate", "unknown", "self_swap", "level", "duration", "columns", "contact"]
#: The robots: example-robot-data name, contacts {name: (frame, type)}, the contacts that the
#: schedules release and make, the frame task's frame, the posture task's joints.
ROBOTS = {
    "talos": (
        {"left": ("left_sole_link", "frame_6d"), "right": ("right_sole_link", "frame_6d")},
        ("left", "right"),
        "gripper_right_base_link",
        ("arm_left_2_joint", "arm_left_4_joint", "head_1_joint", "torso_1_joint"),
    ),
    "solo12": (
        {f: (f"{f}_FOOT", "point_3d") for f in ("FL", "FR", "HL", "HR")},
        ("FL", "HR"),
        "HL_FOOT",
        ("FL_KFE", "FR_HFE", "HR_KFE"),
    ),
}
_ROBOTS: dict = {}


def robot(name):
    if name not in _ROBOTS:
        r = ss.Robot.from_example(name)
        weight = pin.computeTotalMass(r.model) * 9.81
        _ROBOTS[name] = (r, weight, {})
    return _ROBOTS[name]


def carrier(name, nx):
    """A robot of nx prismatic coordinates without limits: what a Python task over x reads."""
    _, _, carriers = robot(name)
    if nx not in carriers:
        link = '<link name="l{0}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"'
        link += ' ixy="0" ixz="0" iyz="0"/></inertial></link>'
        joint = (
            '<joint name="x{0}" type="prismatic"><parent link="l{1}"/><child link="l{0}"/>'
            '<axis xyz="1 0 0"/><limit lower="-1e12" upper="1e12" effort="0" velocity="0"/>'
            "</joint>"
        )
        body = [link.format(i) for i in range(nx + 1)]
        body += [joint.format(i + 1, i) for i in range(nx)]
        c = ss.Robot(f'<robot name="x">{"".join(body)}</robot>')
        c.update(np.zeros(nx))
        carriers[nx] = c
    return carriers[nx]


class PythonAcceleration(ss.tasks.Task):
    """Over x, written in Python: v̇_j = a_j − kd v_j on some coordinates (j in ``columns``).

    ``fail`` makes it raise (a sensor that drops out): the step must fail with nothing changed.
    """

    def __init__(self, name, carrier_robot, dyn, v, columns, acceleration, kd=4.0):
        super().__init__(name, carrier_robot, len(columns))
        self.dyn, self.v, self.columns = dyn, v, list(columns)
        self.acceleration, self.kd, self.fail = np.asarray(acceleration, float), kd, False

    def compute_error(self):
        if self.fail:
            raise RuntimeError("sensor dropout")
        return -(self.acceleration - self.kd * self.v[self.columns])  # gain 1

    def compute_jacobian(self):
        J = np.zeros((len(self.columns), self.dyn.nx))
        J[np.arange(len(self.columns)), self.columns] = 1.0
        return J


class Problem:
    """A robot at a random state, its dynamics, and task factories for the stacks."""

    def __init__(self, name, rng):
        self.name = name
        self.robot, self.weight, _ = robot(name)
        contacts, self.changing, self.frame, self.joints = ROBOTS[name]
        self.contacts = list(contacts)
        r = self.robot
        self.dyn = ss.InverseDynamics(r)
        for c, (frame, kind) in contacts.items():
            self.dyn.add_contact(c, frame, ss.ContactType(kind))
        self.q = r.integrate(r.q0, rng.uniform(-0.05, 0.05, r.nv), 1.0)
        self.v = rng.uniform(-0.3, 0.3, r.nv)
        self.dyn.compute(self.q, self.v)
        self.nv, self.nx = r.nv, self.dyn.nx
        share = np.zeros(self.dyn.nf)
        for c in self.contacts:  # an even share of the weight, vertical in the world
            info = self.dyn.contact(c)
            share[info.offset + 2] = self.weight / len(self.contacts)
        self.share = share
        data = r.model.createData()
        pin.framesForwardKinematics(r.model, data, self.q)
        target = np.array(data.oMf[r.model.getFrameId(self.frame)])
        target[:3, 3] += rng.uniform(-0.05, 0.05, 3)
        self.frame_target = target
        self.com = pin.centerOfMass(r.model, data, self.q) + rng.uniform(-0.02, 0.02, 3)
        self.posture = r.integrate(r.q0, rng.uniform(-0.1, 0.1, r.nv), 1.0)
        cols = sorted(rng.choice(np.arange(6, r.nv), size=3, replace=False))
        self.py_columns, self.py_acceleration = cols, rng.uniform(-2.0, 2.0, 3)
        self.damping = {"hand": 1e-3, "posture": None, "com": None, "py": 1e-4}
        self.carrier = carrier(name, self.nx)

    def tasks(self):
        """A fresh set of task objects (a stack's own), name -> task."""
        d = self.dyn
        out = {"base": ss.FloatingBaseTask("base", d)}
        for c in self.contacts:
            out[f"contact:{c}"] = ss.ContactTask(f"contact:{c}", d, c)
            out[f"released:{c}"] = ss.ZeroForceTask(f"released:{c}", d, c)
        target = ss.FrameAccelerationTarget(self.frame_target, kp=30.0, kd=11.0)
        out["hand"] = ss.FrameAccelerationTask("hand", d, self.frame, target)
        out["com"] = ss.ComAccelerationTask("com", d, position=self.com, kp=40.0, kd=13.0)
        out["posture"] = ss.PostureAccelerationTask(
            "posture", d, target=self.posture, kp=10.0, kd=6.0, joints=list(self.joints)
        )
        out["py"] = PythonAcceleration(
            "py", self.carrier, d, self.v, self.py_columns, self.py_acceleration
        )
        for name, damping in self.damping.items():
            out[name].damping = damping
        out["forces"] = ss.ForceRegularisationTask("forces", d)
        for c in self.contacts:
            info = d.contact(c)
            d.set_force_reference(c, self.share[info.offset : info.offset + info.size])
        return out

    def stale_task(self):
        """A task made before a contact change (its dynamics' contacts changed since)."""
        other = ss.InverseDynamics(self.robot)
        contacts = ROBOTS[self.name][0]
        for c, (frame, kind) in contacts.items():
            other.add_contact(c, frame, ss.ContactType(kind))
        task = ss.ComAccelerationTask("stale", other, position=self.com, kp=40.0, kd=13.0)
        last = self.contacts[-1]
        frame, kind = contacts[last]
        other.remove_contact(last)
        other.add_contact(last, frame, ss.ContactType(kind))
        other.compute(self.q, self.v)
        assert other.nx == self.nx
        return task


def rows(task):
    """(J, ref) of a task at the dynamics' state (a Python task through its own methods)."""
    if isinstance(task, PythonAcceleration):
        return task.compute_jacobian(), -task.compute_error()
    task.update()
    return np.array(task.J), np.array(task.ref)


def strict_laws(problem, tasks, pool, stack_damping):
    """The strict law of every stack the schedule can pass through, by its order below level 0.

    Level 0 (the base, then each contact rigid or released), then the force regularisation and
    any subset of ``pool`` in any order: a cascade from the equations (reference.py), shared
    along the prefixes.

    Returns:
        {(contact states, order): x}.
    """
    levels = {n: rows(t) for n, t in tasks.items()}

    def damping(name):
        d = tasks[name].damping
        return stack_damping if d is None else d

    laws = {}
    n = problem.nx
    for states in itertools.product((True, False), repeat=len(problem.changing)):
        held = dict(zip(problem.changing, states, strict=True))
        top = ["base"] + [
            f"contact:{c}" if held.get(c, True) else f"released:{c}" for c in problem.contacts
        ]

        def visit(order, x, Js, top=tuple(top)):
            if "forces" in order:  # never removed: every stack of a schedule has it
                laws[(top, tuple(order))] = x
            for name in (*pool, "forces"):
                if name in order:
                    continue
                J, ref = levels[name]
                P = R.projector(Js, n)
                Minv, _ = R.pinv(J @ P, scale=R.spectral_norm(J), damping=damping(name))
                visit(order + [name], x + Minv @ (ref - J @ x), Js + [J], top)

        x, Js = np.zeros(n), []
        for name in top:
            J, ref = levels[name]
            P = R.projector(Js, n)
            Minv, _ = R.pinv(J @ P, scale=R.spectral_norm(J))
            x, Js = x + Minv @ (ref - J @ x), Js + [J]
        visit([], x, Js)
    return laws


def law_box(laws):
    """Componentwise bounds of the laws: their convex hull lies in this box."""
    values = np.array(list(laws.values()))
    return values.min(axis=0), values.max(axis=0)


def snapshot(stack):
    return (
        stack.order,
        len(stack.events),
        [(t.kind, tuple(t.tasks), t.progress, t.reversed) for t in stack.transitions],
        stack.busy,
        stack.time,
    )


class Schedule:
    """Requests on stack A (the one that fails) and its twin B, and the order a user expects."""

    def __init__(self, problem, options, pool, stale):
        self.p, self.options = problem, options
        self.a, self.b = (_core.Stack(problem.nx, joint_limits=False, **options) for _ in "ab")
        self.ta, self.tb = problem.tasks(), problem.tasks()
        self.held = dict.fromkeys(problem.contacts, True)
        self.expected = []  # the acceleration tasks, in order
        for s, t in ((self.a, self.ta), (self.b, self.tb)):
            for name in self.top() + ["forces"]:
                s.push(t[name], 0.0)
            # Level 0 in place first: a blend from the empty stack (direct strategy) would
            # start from x = 0, which no dynamics satisfies.
            s.step(DT)
        self.pool = tuple(pool)
        self.stale = problem.stale_task() if stale else None

    def top(self):
        return ["base"] + [
            f"contact:{c}" if self.held[c] else f"released:{c}" for c in self.p.contacts
        ]

    def order(self):
        return self.top() + self.expected + ["forces"]

    def both(self, method, *args, task_at=None):
        # The same request on both stacks; args[task_at] names a task: each stack's own object.
        for s, tasks in ((self.a, self.ta), (self.b, self.tb)):
            call = list(args)
            if task_at is not None:
                call[task_at] = tasks[call[task_at]]
            getattr(s, method)(*call)

    def valid(self, op, pick, level, duration):
        exp, l0 = self.expected, len(self.p.contacts) + 1
        absent = [n for n in self.pool if n not in exp]
        if op == "insert" and absent:
            name = absent[pick % len(absent)]
            level %= len(exp) + 1
            self.both("insert", name, l0 + level, duration, task_at=0)
            exp.insert(level, name)
        elif op == "remove" and exp:
            name = exp[pick % len(exp)]
            self.both("remove", name, duration)
            exp.remove(name)
        elif op == "swap" and len(exp) > 1:
            i = pick % len(exp)
            j = (i + 1 + level % (len(exp) - 1)) % len(exp)
            self.both("swap", exp[i], exp[j], duration)
            exp[i], exp[j] = exp[j], exp[i]
        elif op == "move" and exp:
            name = exp[pick % len(exp)]
            level %= len(exp)
            self.both("move", name, l0 + level, duration)
            exp.remove(name)
            exp.insert(level, name)
        elif op == "replace" and exp and absent:
            name, new = exp[pick % len(exp)], absent[level % len(absent)]
            self.both("replace", name, new, duration, task_at=1)
            exp[exp.index(name)] = new
        elif op == "contact":
            c = self.p.changing[pick % len(self.p.changing)]
            old = f"contact:{c}" if self.held[c] else f"released:{c}"
            new = f"released:{c}" if self.held[c] else f"contact:{c}"
            self.both("replace", old, new, duration, task_at=1)
            self.held[c] = not self.held[c]

    def invalid(self, kind, pick):
        """A request invalid in the current state: (call, expected error)."""
        s, exp, tasks = self.a, self.expected, self.ta
        l0 = len(self.p.contacts) + 1
        if kind == "duplicate" and exp:
            return lambda: s.insert(tasks[exp[pick % len(exp)]], l0), DuplicateTaskError
        if kind == "self_swap" and exp:
            name = exp[pick % len(exp)]
            return lambda: s.swap(name, name), InvalidInputError
        if kind == "level":
            absent = [n for n in self.pool if n not in exp]
            if absent:
                task = tasks[absent[0]]
                return lambda: s.insert(task, len(self.order()) + 1 + pick % 3), InvalidInputError
        if kind == "duration":
            bad = [-0.1, math.nan, math.inf][pick % 3]
            if exp:
                return lambda: s.remove(exp[0], bad), InvalidInputError
            return lambda: s.insert(tasks["com"], l0, bad), InvalidInputError
        if kind == "columns":
            wrong = ss.LinearTask("wrong", np.ones((1, self.p.nx + 1)), np.ones(1))
            return lambda: s.insert(wrong, l0), InvalidInputError
        if kind == "contact":  # release a released contact (or make a rigid one)
            c = self.p.contacts[pick % len(self.p.contacts)]
            old, new = (f"released:{c}", f"contact:{c}")[:: 1 if self.held[c] else -1]
            return lambda: s.replace(old, tasks[new]), UnknownTaskError
        return lambda: s.remove("no such task"), UnknownTaskError


def check_x(p, x, stack, box, slack, options):
    assert np.all(np.isfinite(x))
    assert len(stack.events) <= options["max_events"]
    A0, b0 = p.dyn.level_zero_matrix, p.dyn.level_zero_vector
    nu = p.dyn.nu
    assert np.abs(A0[:nu] @ x - b0[:nu]).max() <= 1e-8 * p.weight
    # The contacts as the step had them (a replacement waits for the other transitions: the
    # requested order may be ahead), but for those a transition is changing.
    busy = {n for t in stack.transitions for n in t.tasks}
    active = {e.name for e in stack.active}
    Jc, drift = p.dyn.contact_jacobian, p.dyn.contact_drift
    for c in p.contacts:
        if {f"contact:{c}", f"released:{c}"} & busy:
            continue
        info = p.dyn.contact(c)
        rows_c = slice(info.offset, info.offset + info.size)
        assert (f"contact:{c}" in active) != (f"released:{c}" in active)
        if f"contact:{c}" in active:
            acc = Jc[rows_c] @ x[: p.nv] + drift[rows_c]
            assert np.abs(acc).max() <= 1e-8 * (9.81 + np.abs(drift).max()), (c, acc)
        else:
            f = x[p.nv + info.offset : p.nv + info.offset + info.size]
            assert np.abs(f).max() <= 1e-9 * p.weight, (c, f)
    low, high = box
    if options["method"] == "blend":
        assert np.all(x >= low - slack) and np.all(x <= high + slack), stack.transitions


def blended(p, stack, laws):
    """Σ weight · law over ``stack.blend()``, each law from :func:`strict_laws` (the exact oracle).

    None if the step blends a law that is not a strict law of whole tasks in ``laws`` (the
    activation method's weighted levels).
    """
    top = len(p.contacts) + 1
    total = np.zeros(p.nx)
    for law in stack.blend():
        if any(len(lv.tasks) != 1 or lv.scales != [1.0] for lv in law.levels):
            return None
        names = tuple(lv.tasks[0] for lv in law.levels)
        key = (names[:top], names[top:])
        if key not in laws:
            return None
        total += law.weight * laws[key]
    return total


def check_strict(p, x, stack, laws):
    order = list(stack.order)
    top = len(p.contacts) + 1
    law = laws[(tuple(order[:top]), tuple(order[top:]))]
    np.testing.assert_allclose(x, law, rtol=0, atol=1e-7 * (1.0 + np.abs(law).max()))


def run_schedule(name, seed, stale=False):
    """One seeded schedule (also the stale-task kind); returns (steps, operations, bad)."""
    rng = np.random.default_rng(seed)
    p = Problem(name, rng)
    options = {
        "duration": float(rng.choice([0.0, 0.03, 0.08])),
        "profile": str(rng.choice(["linear", "smoothstep", "quintic"])),
        "mode": str(rng.choice(["smooth", "smooth", "classic"])),
        "damping": float(rng.choice([1e-6, 1e-4])),
        "strategy": str(rng.choice(["sequential", "direct"])),
        "method": str(rng.choice(["blend", "blend", "blend", "activation"])),
        "max_events": int(rng.integers(4, 41)),
    }
    # Three of the acceleration tasks (the laws of every order of every subset of four and the
    # forces would be 326 per contact state).
    pool = [str(n) for n in rng.permutation(["com", "hand", "posture", "py"])[:3]]
    if stale or rng.random() < 0.5:
        pool[-1] = "py" if "py" not in pool else pool[-1]
    sched = Schedule(p, options, pool, stale)
    laws = strict_laws(p, sched.ta, sched.pool, options["damping"])
    box = law_box(laws)
    slack = 1e-7 * max(np.abs(box[0]).max(), np.abs(box[1]).max())
    last = 16
    ops = sorted(
        [
            (
                int(rng.integers(0, last)),
                OPS[rng.integers(len(OPS))],
                int(rng.integers(100)),
                int(rng.integers(100)),
                DURATIONS[rng.integers(len(DURATIONS))],
                BAD[rng.integers(len(BAD))],
            )
            for _ in range(rng.integers(4, 13))
        ],
        key=lambda o: o[0],
    )
    # Failures: the Python task raises at some steps, a stale task is inserted at others.
    raises = set(rng.choice(last, size=3, replace=False).tolist())
    stale_steps = set(rng.choice(last, size=2, replace=False).tolist()) if stale else set()
    # Most tasks in at the start (concurrent activations), with their own durations.
    for _ in range(rng.integers(1, 4)):
        sched.valid("insert", int(rng.integers(100)), 0, DURATIONS[rng.integers(len(DURATIONS))])
    counts = {"steps": 0, "operations": 0, "bad": 0, "failed_steps": 0, "exact": 0}
    by_step = {}
    for op in ops:
        by_step.setdefault(op[0], []).append(op[1:])

    def step(k):
        xb = np.array(sched.b.step(DT))
        failures = []
        if k in raises and ("py" in sched.a.order):
            sched.ta["py"].fail = True
            failures.append("py")
        if k in stale_steps and "stale" not in sched.a.order:
            sched.a.insert(
                sched.stale, len(p.contacts) + 1 + int(rng.integers(len(sched.expected) + 1))
            )
            failures.append("stale")
        if failures:
            before = snapshot(sched.a)
            with pytest.raises(InvalidInputError):
                sched.a.step(DT)
            assert snapshot(sched.a) == before
            counts["failed_steps"] += 1
            sched.ta["py"].fail = False
            if "stale" in failures:
                if rng.random() < 0.5:
                    sched.a.remove("stale")
                else:
                    sched.a.remove("stale", 0.0)
        xa = np.array(sched.a.step(DT))
        np.testing.assert_allclose(xa, xb, rtol=0, atol=1e-12 * (1.0 + np.abs(xb).max()))
        assert list(sched.a.order) == list(sched.b.order) == sched.order()
        check_x(p, xa, sched.a, box, slack, options)
        expected = blended(p, sched.a, laws)
        if expected is not None:
            np.testing.assert_allclose(
                xa, expected, rtol=0, atol=1e-7 * (1 + np.abs(expected).max())
            )
            counts["exact"] += 1
        if options["mode"] == "classic" or not sched.a.busy:
            check_strict(p, xa, sched.a, laws)
        counts["steps"] += 1

    for k in range(last):
        for op, pick, level, duration, bad in by_step.get(k, []):
            if op == "bad":
                call, error = sched.invalid(bad, pick)
                before = snapshot(sched.a)
                with pytest.raises(error):
                    call()
                assert snapshot(sched.a) == before
                counts["bad"] += 1
            else:
                sched.valid(op, pick, level, duration)
                counts["operations"] += 1
            assert list(sched.a.order) == sched.order()
        step(k)
    for k in range(last, last + 300):
        if not (sched.a.busy or sched.b.busy):
            break
        step(k)
    assert not sched.a.busy
    assert [e.name for e in sched.a.active] == list(sched.a.order) == sched.order()
    step(k + 1)
    return counts


SEEDS = {"talos": range(12), "solo12": range(100, 106)}


@pytest.mark.parametrize(
    "name, seed", [(n, s) for n, seeds in SEEDS.items() for s in seeds], ids=str
)
def test_random_torque_schedules_keep_level_zero_and_the_laws(name, seed):
    counts = run_schedule(name, seed)
    assert counts["steps"] > 16
    assert counts["exact"] > 0  # x checked against the blend's laws at some steps at least


@pytest.mark.parametrize("name, seed", [("talos", 7), ("solo12", 103)], ids=str)
def test_a_stale_task_never_jams_the_torque_stack(name, seed):
    run_schedule(name, seed, stale=True)
