"""Soak test: random stack operations at 1 kHz simulated time, memory and logs bounded.

``make soak`` (10 minutes) or ``python benchmarks/soak.py --minutes M``. No robot: a few
stacks of :class:`smoothstack.LinearTask` (one per mode / strategy / method / profile),
stepped in turn at dt = 1 ms. At random steps it changes J and ref of random tasks and
makes random requests -- push, insert, remove, swap, move, clear, with random durations
(0 included), which also reverse transitions under way -- and invalid ones (duplicate and
unknown names, levels out of range, negative or NaN durations, a wrong nv, a bad dt),
which must raise InvalidInputError and leave the order and the clock unchanged.

Checked at every step: q̇ finite, no exception but the expected refusals. At every
simulated second of each stack and after every burst of requests: the event log within
``max_events``; transitions and task names (requested or present) within the size of the
task pool. Memory: the resident set size (VmRSS of
/proc/self/status) is sampled every 2 s of wall clock; after a warm-up (the first tenth of
the run, at least 10 s; half of the steps with ``--steps``) it must not grow by more than
``--rss-slack`` MB. Prints the figures (steps, steps/s, RSS at start / after the
warm-up / end / max, longest logs, requests, refusals) and every failure; exits 1 on a
failure. Single-threaded: it uses one core.

With ``--torque`` (``make soak``), a torque-level stack too (issue 22): Solo-12 on four
point feet, a stack over x = (v̇, f) of the floating-base rows, the contacts (two of them
released and made at random: ``Stack.replace`` ContactTask <-> ZeroForceTask), three
acceleration tasks inserted, removed, swapped and moved at random, and the force
regularisation; ``InverseDynamics.compute`` at every step, as a controller does. Checked at
every step: x finite and the floating-base rows within 1e-8 m·g; its logs as the others'.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import random
import resource
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import smoothstack as ss

DT = 1e-3  # s: 1 kHz simulated
NAMES = [f"t{i}" for i in range(8)]
CONFIGS = [
    {"mode": "smooth", "strategy": "sequential", "method": "blend", "profile": "smoothstep"},
    {"mode": "smooth", "strategy": "direct", "method": "blend", "profile": "quintic"},
    {"mode": "smooth", "strategy": "sequential", "method": "activation", "profile": "linear"},
    {"mode": "classic", "strategy": "sequential", "method": "blend", "profile": "smoothstep"},
    {"mode": "smooth", "strategy": "sequential", "method": "blend", "profile": "linear",
     "damping": 1e-3, "skip_compatible": False},
]  # fmt: skip


def rss_mb() -> float:
    """Resident set size of this process [MB] (VmRSS; getrusage's peak where absent)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


@dataclass
class Soaked:
    """One stack under test and its task pool."""

    stack: ss.Stack
    tasks: dict[str, ss.LinearTask]
    nv: int
    max_events: int
    config: dict
    longest_events: int = 0
    most_transitions: int = 0
    most_names: int = 0
    pool: int = len(NAMES)  # the task names it can have
    torque: Any = None  # a TorqueSetup for the torque-level stack


@dataclass
class Figures:
    steps: int = 0
    requests: int = 0
    refused: int = 0
    updates: int = 0
    rss_start: float = 0.0
    rss_warm: float = 0.0
    rss_end: float = 0.0
    rss_max: float = 0.0
    wall: float = 0.0
    stacks: list[Soaked] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)


def make_soaked(rng: random.Random, nprng: np.random.Generator, config: dict, nv: int, bound: int):
    stack = ss.Stack(nv, duration=0.2, max_events=bound, **config)
    tasks = {}
    for name in NAMES:
        dim = rng.randint(1, 3)
        tasks[name] = ss.LinearTask(name, nprng.standard_normal((dim, nv)), nprng.normal(size=dim))
    return Soaked(stack, tasks, nv, bound, config)


def random_duration(rng: random.Random) -> float | None:
    r = rng.random()
    if r < 0.15:
        return 0.0
    if r < 0.3:
        return None  # the stack's default
    return rng.uniform(0.001, 0.5)


def valid_request(s: Soaked, rng: random.Random) -> None:
    """One random valid request on ``s`` (push/insert/remove/swap/move/clear)."""
    st = s.stack
    order = st.order
    # Not in the requested order; a task still being removed comes back (a reversal).
    free = [n for n in NAMES if n not in order]
    d = random_duration(rng)
    op = rng.choices(["push", "insert", "remove", "swap", "move", "clear"], [3, 3, 3, 4, 3, 0.2])
    op = op[0]
    if op in ("push", "insert") and free:
        task = s.tasks[rng.choice(free)]
        try:
            if op == "push":
                st.push(task, d)
            else:
                st.insert(task, rng.randint(0, len(order)), d)
        except ss.DuplicateTaskError:
            pass  # a task of that name is being removed: refused, as documented
    elif op == "remove" and order:
        st.remove(rng.choice(order), d)
    elif op == "swap" and len(order) >= 2:
        a, b = rng.sample(order, 2)
        st.swap(a, b, d)
    elif op == "move" and order:
        st.move(rng.choice(order), rng.randint(0, len(order) - 1), d)
    elif op == "clear":
        st.clear(d)


def burst(s: Soaked, rng: random.Random) -> int:
    """Several requests before one step: random ones, or a swap undone at once (a
    reversal from alpha = 0) repeated; returns how many."""
    order = s.stack.order
    n = rng.randint(2, 8)
    if len(order) >= 2 and rng.random() < 0.5:
        a, b = rng.sample(order, 2)
        for _ in range(n // 2):
            s.stack.swap(a, b, random_duration(rng))
            s.stack.swap(a, b, random_duration(rng))
        return 2 * (n // 2)
    for _ in range(n):
        valid_request(s, rng)
    return n


def invalid_request(s: Soaked, rng: random.Random, nprng: np.random.Generator) -> None:
    """One random invalid request; it must raise InvalidInputError and change nothing."""
    st = s.stack
    order, now = st.order, st.time
    present = [n for n in NAMES if n in order]
    choices = [
        lambda: st.remove("nope"),
        lambda: st.swap("nope", present[0] if present else "other"),
        lambda: st.push(s.tasks[present[0]]) if present else st.remove(""),
        lambda: st.insert(ss.LinearTask("w", np.ones((1, s.nv + 1)), np.ones(1)), 0),
        lambda: st.insert(ss.LinearTask("x", np.ones((1, s.nv)), np.ones(1)), len(order) + 1),
        lambda: st.move(present[0], len(order)) if present else st.move("nope", 0),
        lambda: st.push(ss.LinearTask("y", np.ones((1, s.nv)), np.ones(1)), -0.1),
        lambda: st.swap(*(present[:2] if len(present) >= 2 else ["a", "b"]), float("nan")),
        lambda: st.clear(math.inf),
        lambda: st.step(-DT),
        lambda: st.step(float("nan")),
        lambda: st.push(ss.LinearTask("z", np.ones((1, s.nv)), np.ones(1)), "0.1"),
    ]
    refused(st, rng.choice(choices), order, now)


def refused(st: Any, call: Any, order: list[str], now: float) -> None:
    """``call()`` must raise InvalidInputError and leave the order and the clock as they were."""
    try:
        call()
    except ss.InvalidInputError:
        pass
    else:
        raise AssertionError("an invalid request was accepted")
    if st.order != order or st.time != now:
        raise AssertionError(f"an invalid request changed the stack: {order} -> {st.order}")


def change_tasks(s: Soaked, rng: random.Random, nprng: np.random.Generator) -> None:
    task = s.tasks[rng.choice(NAMES)]
    J = task.J
    if rng.random() < 0.5:
        task.set(J + 0.05 * nprng.standard_normal(J.shape), nprng.normal(size=J.shape[0]))
    else:
        task.ref = nprng.normal(size=J.shape[0])


def check_bounds(s: Soaked, where: str) -> list[tuple[str, str]]:
    """(log, message) of every log of ``s`` beyond its bound."""
    st = s.stack
    out = []
    n_events = len(st.events)
    n_trans = len(st.transitions)
    n_names = len(st.tasks)
    s.longest_events = max(s.longest_events, n_events)
    s.most_transitions = max(s.most_transitions, n_trans)
    s.most_names = max(s.most_names, n_names)
    if s.max_events and n_events > s.max_events:
        out.append(("events", f"{where}: {n_events} events > max_events = {s.max_events}"))
    if n_trans > 2 * s.pool:
        out.append(("transitions", f"{where}: {n_trans} transitions for {s.pool} tasks"))
    if n_names > s.pool:
        out.append(("names", f"{where}: {n_names} task names for a pool of {s.pool}"))
    return out


# ---------------------------------------------------------------------- the torque level

FEET = ("FL", "FR", "HL", "HR")
CHANGING = ("FL", "HR")  # the contacts released and made
ACCELERATION = ("com", "foot", "posture")


@dataclass
class TorqueSetup:
    """The dynamics of a torque-level stack, its state and its task pool."""

    dyn: Any
    q: np.ndarray
    v: np.ndarray
    weight: float
    tasks: dict
    held: dict


def make_torque(bound: int) -> Soaked:
    import pinocchio as pin

    robot = ss.Robot.from_example("solo12")
    dyn = ss.InverseDynamics(robot)
    for foot in FEET:
        dyn.add_contact(foot, f"{foot}_FOOT", ss.ContactType.POINT_3D)
    q, v = robot.q0, np.zeros(robot.nv)
    dyn.compute(q, v)
    weight = pin.computeTotalMass(robot.model) * 9.81
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    foot = np.array(data.oMf[robot.model.getFrameId("HL_FOOT")])
    foot[2, 3] += 0.03
    tasks = {
        "base": ss.FloatingBaseTask("base", dyn),
        "com": ss.ComAccelerationTask(
            "com", dyn, position=pin.centerOfMass(robot.model, data, q), kp=20.0, kd=9.0
        ),
        "foot": ss.FrameAccelerationTask(
            "foot", dyn, "HL_FOOT", ss.FrameAccelerationTarget(foot, kp=30.0, kd=11.0)
        ),
        "posture": ss.PostureAccelerationTask("posture", dyn, target=q, kp=10.0, kd=6.0),
        "forces": ss.ForceRegularisationTask("forces", dyn),
    }
    tasks["foot"].damping = 1e-3
    for c in FEET:
        tasks[f"contact:{c}"] = ss.ContactTask(f"contact:{c}", dyn, c)
        tasks[f"released:{c}"] = ss.ZeroForceTask(f"released:{c}", dyn, c)
        dyn.set_force_reference(c, np.array([0.0, 0.0, weight / len(FEET)]))
    config = {"mode": "smooth", "strategy": "sequential", "method": "blend", "profile": "quintic"}
    stack = ss.Stack(dyn.nx, duration=0.2, max_events=bound, damping=1e-6, **config)
    for name in ["base", *(f"contact:{c}" for c in FEET), "forces"]:
        stack.push(tasks[name], 0.0)
    setup = TorqueSetup(dyn, q, v, weight, tasks, dict.fromkeys(FEET, True))
    return Soaked(stack, {}, dyn.nx, bound, config | {"robot": "solo12"}, pool=11, torque=setup)


def torque_request(s: Soaked, rng: random.Random) -> None:
    """One random valid request on the torque-level stack (levels below the contacts)."""
    st, t = s.stack, s.torque
    order, top = st.order, 1 + len(FEET)
    present = [n for n in ACCELERATION if n in order]
    free = [n for n in ACCELERATION if n not in order]
    d = random_duration(rng)
    op = rng.choice(["insert", "insert", "remove", "swap", "move", "contact"])
    if op == "insert" and free:
        try:
            st.insert(t.tasks[rng.choice(free)], rng.randint(top, top + len(present)), d)
        except ss.DuplicateTaskError:
            pass  # still being removed
    elif op == "remove" and present:
        st.remove(rng.choice(present), d)
    elif op == "swap" and len(present) >= 2:
        st.swap(*rng.sample(present, 2), d)
    elif op == "move" and present:
        st.move(rng.choice(present), rng.randint(top, top + len(present) - 1), d)
    elif op == "contact":
        c = rng.choice(CHANGING)
        old, new = (f"contact:{c}", f"released:{c}")[:: 1 if t.held[c] else -1]
        st.replace(old, t.tasks[new], d)
        t.held[c] = not t.held[c]


def torque_invalid(s: Soaked, rng: random.Random) -> None:
    """One random invalid request on the torque-level stack: refused, nothing changed."""
    st, t = s.stack, s.torque
    order, now = st.order, st.time
    choices = [
        lambda: st.remove("nope"),
        lambda: st.replace("nope", t.tasks["released:FL"]),
        lambda: st.insert(ss.LinearTask("w", np.ones((1, s.nv + 1)), np.ones(1)), 0),
        lambda: st.insert(t.tasks["com"], len(order) + 1),
        lambda: st.replace("base", t.tasks["forces"], math.nan),
        lambda: t.dyn.set_force_reference("FL", np.array([0.0, math.nan, 1.0])),
        lambda: st.step(float("nan")),
    ]
    refused(st, rng.choice(choices), order, now)


def torque_step(s: Soaked) -> np.ndarray:
    t = s.torque
    t.dyn.compute(t.q, t.v)
    x = np.asarray(s.stack.step(DT))
    nu = t.dyn.nu
    residual = t.dyn.level_zero_matrix[:nu] @ x - t.dyn.level_zero_vector[:nu]
    if not np.abs(residual).max() <= 1e-8 * t.weight:
        raise AssertionError(f"floating-base rows off by {np.abs(residual).max():.3g} N")
    return x


def soak(
    minutes: float,
    seed: int,
    nv: int,
    bound: int,
    rss_slack: float,
    rounds: int | None = None,
    torque: bool = False,
) -> Figures:
    """Runs the soak for ``minutes`` of wall clock (or ``rounds`` steps of every stack).

    The logs are checked at every simulated second and after every burst of requests, so
    that a run of given ``seed`` and ``rounds`` checks the same things on any machine.
    """
    rng = random.Random(seed)
    nprng = np.random.default_rng(seed)
    stacks = [make_soaked(rng, nprng, c, nv, bound) for c in CONFIGS]
    if torque:
        stacks.append(make_torque(bound))
    fig = Figures(rss_start=rss_mb())
    fig.rss_max = fig.rss_start
    start = time.perf_counter()
    total = minutes * 60.0
    warmup = max(10.0, 0.1 * total) if total > 20.0 else 0.5 * total
    warm_done = False
    next_sample = start
    reported: set[tuple[int, str]] = set()

    def check(k: int, s: Soaked) -> None:
        for log, msg in check_bounds(s, f"stack {k}"):
            if (k, log) not in reported:  # each overflow once, when first seen
                reported.add((k, log))
                fig.failures.append(f"t_sim = {s.stack.time:.3f} s: {msg}")

    done = 0
    while True:
        now = time.perf_counter()
        if now >= next_sample:
            rss = rss_mb()
            fig.rss_max = max(fig.rss_max, rss)
            warm = now - start >= warmup if rounds is None else done >= rounds // 2
            if not warm_done and warm:
                fig.rss_warm, warm_done = rss, True
            next_sample = now + 2.0
        if (now - start >= total) if rounds is None else done >= rounds:
            break
        for _ in range(200):  # 200 steps of each stack between clock reads
            done += 1
            for k, s in enumerate(stacks):
                try:
                    r = rng.random()
                    if s.torque is not None:
                        if r < 0.005:
                            torque_request(s, rng)
                            fig.requests += 1
                            check(k, s)
                        elif r < 0.006:
                            torque_invalid(s, rng)
                            fig.refused += 1
                        torque_step(s)
                        fig.steps += 1
                        if done % 1000 == 0:
                            check(k, s)
                        continue
                    if r < 0.02:
                        valid_request(s, rng)
                        fig.requests += 1
                    elif r < 0.0215:
                        fig.requests += burst(s, rng)
                        check(k, s)
                    elif r < 0.025:
                        invalid_request(s, rng, nprng)
                        fig.refused += 1
                    if rng.random() < 0.05:
                        change_tasks(s, rng, nprng)
                        fig.updates += 1
                    qdot = s.stack.step(DT)
                    fig.steps += 1
                    if not np.all(np.isfinite(qdot)):
                        raise AssertionError(f"non-finite qdot {qdot}")
                    if done % 1000 == 0:
                        check(k, s)
                except Exception as err:  # noqa: BLE001 - every failure is reported
                    fig.failures.append(
                        f"stack {k} at t_sim = {s.stack.time:.3f} s: {type(err).__name__}: {err}"
                    )
                    if len(fig.failures) > 50:
                        fig.wall, fig.stacks = time.perf_counter() - start, stacks
                        return fig
                    if s.torque is not None:
                        stacks[k] = make_torque(bound)
                    else:
                        stacks[k] = make_soaked(rng, nprng, s.config, nv, bound)
    for k, s in enumerate(stacks):
        check(k, s)
    fig.rss_end = rss_mb()
    fig.rss_max = max(fig.rss_max, fig.rss_end)
    if warm_done and fig.rss_end - fig.rss_warm > rss_slack:
        fig.failures.append(
            f"RSS grew by {fig.rss_end - fig.rss_warm:.1f} MB after the warm-up "
            f"(> {rss_slack} MB): {fig.rss_warm:.1f} -> {fig.rss_end:.1f} MB"
        )
    fig.wall, fig.stacks = time.perf_counter() - start, stacks
    return fig


def report(fig: Figures, json_path: str | None = None) -> int:
    """Prints the figures (and writes them as JSON); 1 if anything failed, else 0."""
    stacks, wall = fig.stacks, fig.wall
    lines = [
        f"soak: {wall / 60:.1f} min wall, {fig.steps} steps ({fig.steps / max(wall, 1e-9):.0f} "
        f"steps/s), {fig.steps * DT:.0f} s simulated in {len(stacks)} stacks at 1 kHz",
        f"  requests {fig.requests} valid, {fig.refused} invalid (all refused, state unchanged), "
        f"{fig.updates} J/ref changes",
        f"  RSS [MB]: start {fig.rss_start:.1f}, after warm-up {fig.rss_warm:.1f}, "
        f"end {fig.rss_end:.1f}, max {fig.rss_max:.1f}",
    ]
    for k, s in enumerate(stacks):
        c = s.config
        label = "torque-level (Solo-12) " if s.torque is not None else ""
        lines.append(
            f"  {label}stack {k} {c['mode']}/{c['strategy']}/{c['method']}/{c['profile']}: "
            "longest event "
            f"log {s.longest_events} (max_events {s.max_events}), most transitions "
            f"{s.most_transitions}, most task names {s.most_names}"
        )
    lines.append(f"  failures: {len(fig.failures)}")
    lines += [f"    {f}" for f in fig.failures]
    print("\n".join(lines), flush=True)
    if json_path:
        data = {
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}",
            "wall_s": wall,
            "steps": fig.steps,
            "steps_per_s": fig.steps / max(wall, 1e-9),
            "requests": fig.requests,
            "refused": fig.refused,
            "rss_mb": {
                "start": fig.rss_start,
                "warm": fig.rss_warm,
                "end": fig.rss_end,
                "max": fig.rss_max,
            },
            "longest_event_log": max(s.longest_events for s in stacks),
            "failures": fig.failures,
        }
        Path(json_path).write_text(json.dumps(data, indent=2))
    return 1 if fig.failures else 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--minutes", type=float, default=10.0, help="wall-clock duration (10)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--nv", type=int, default=6, help="variables of every stack (6)")
    p.add_argument("--max-events", type=int, default=500, help="event-log bound (500)")
    p.add_argument("--rss-slack", type=float, default=8.0, help="allowed RSS growth [MB] (8)")
    p.add_argument("--json", default=None, help="also write the figures to this file")
    p.add_argument(
        "--steps", type=int, default=None, help="stop after this many steps of each stack instead"
    )
    p.add_argument("--torque", action="store_true", help="also soak a torque-level stack (Solo-12)")
    a = p.parse_args(argv)
    if not a.minutes > 0 or a.max_events < 1 or (a.steps is not None and a.steps < 1):
        p.error("--minutes must be > 0, --max-events and --steps >= 1")
    fig = soak(a.minutes, a.seed, a.nv, a.max_events, a.rss_slack, a.steps, a.torque)
    return report(fig, a.json)


if __name__ == "__main__":
    sys.exit(main())
