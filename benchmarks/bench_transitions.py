"""Per-step time by number of transitions under way, joint limits on and off (issue 21's table).

The run: TALOS (free flyer, 38 DOF) at 500 Hz, damping 1e-3, a head task, both hands and a
posture task (``smoothstack.tasks``), targets out of reach ahead of the hands and above the
head, so that joints reach their limits. The first second is not timed (the tasks leave q0 and
the limits engage), the next has no request (the quiet steps, limits holding); then every 80 ms
an operation is requested, cycling through
removals, insertions, swaps and moves of the three frame tasks (0.3 s transitions, so that
several run at once). Three stacks follow the same schedule in the same process, interleaved
step by step: ``joint_limits=True`` (the default, the bounded evaluator), ``joint_limits=False``
(the affine one) and ``joint_limits=True`` with the opt-in ``null_space_fade = 1``. The time
of a step is that of ``stack.step(dt, q)`` (the robot update, the tasks, the evaluation); the
integration is outside it.

Printed: per number of transitions under way at the step (0, 1, 2, 3, 4+), the number of
steps, the median and the worst step, for both stacks, and the ratios of the limits-on medians
to the quiet (0 transitions) limits-on median. The worst step of the run is what a real-time
controller is judged by (the issue's target: median with 1-4 transitions <= 1.5x the quiet
median, worst step <= 3x the quiet median).

Usage: ``python benchmarks/bench_transitions.py [--seconds 30] [--out PATH]``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

RATE = 500.0
DT = 1.0 / RATE
DAMPING = 1e-3
EVERY = 0.08  # s between two requests
SETTLE = 1.0  # s first, not timed
QUIET = 2.0  # s without requests first
FRAMES = {
    "head": "head_2_link",
    "right": "gripper_right_base_link",
    "left": "gripper_left_base_link",
}
REACH = {"head": [0.3, 0.0, 0.4], "right": [0.8, -0.3, 0.4], "left": [0.8, 0.3, 0.4]}


def build(robot, limits: bool, fade: float = 0.0):
    import smoothstack
    from smoothstack.tasks import FrameTask, PostureTask

    robot.update(robot.q0)
    tasks = {}
    for name, frame in FRAMES.items():
        pose = robot.frame_placement(frame)
        target = pin.SE3(pose.rotation, pose.translation + np.asarray(REACH[name]))
        tasks[name] = FrameTask(name, robot, frame, target=target, gain=2.0)
    tasks["posture"] = PostureTask("posture", robot, gain=1.0)
    stack = smoothstack.Stack(
        robot.nv, damping=DAMPING, joint_limits=limits, duration=0.3, null_space_fade=fade
    )
    for name in ("head", "right", "left", "posture"):
        stack.push(tasks[name], 0.0)
    return stack, tasks


def request(stack, tasks, k: int) -> None:
    """The k-th operation of the schedule: removals, insertions, swaps, moves."""
    order = list(stack.order)
    frames = [n for n in FRAMES if n in order]
    absent = [n for n in FRAMES if n not in order]
    kind = k % 4
    if kind == 0 and len(frames) > 1:
        stack.remove(frames[k % len(frames)])
    elif kind == 1 and absent:
        stack.insert(tasks[absent[0]], k % (len(order) + 1))
    elif kind == 2 and len(order) > 1:
        i = k % (len(order) - 1)
        stack.swap(order[i], order[i + 1])
    elif len(order) > 1:
        stack.move(order[k % len(order)], (k + 1) % len(order))
    elif absent:
        stack.push(tasks[absent[0]])


def run(seconds: float) -> dict:
    import smoothstack

    robot = smoothstack.Robot.from_example("talos")
    fade = smoothstack.SUGGESTED_NULL_SPACE_FADE
    cases = {"limits_on": (True, 0.0), "limits_off": (False, 0.0), "limits_on_faded": (True, fade)}
    stacks = {c: build(robot, *args) for c, args in cases.items()}
    q = {c: robot.q0.copy() for c in cases}
    times = {c: [] for c in cases}
    counts = {c: [] for c in cases}
    steps = int(round(seconds * RATE))
    every = int(round(EVERY * RATE))
    settle, quiet = int(round(SETTLE * RATE)), int(round(QUIET * RATE))
    for k in range(steps):
        for c, (stack, tasks) in stacks.items():
            if k > quiet and (k - quiet) % every == 0:
                request(stack, tasks, (k - quiet) // every)
            under_way = len(stack.transitions)
            t0 = time.perf_counter_ns()
            qdot = stack.step(DT, q[c])
            t1 = time.perf_counter_ns()
            q[c] = robot.integrate(q[c], qdot, DT)
            if k < settle:
                continue
            times[c].append((t1 - t0) * 1e-3)  # us
            counts[c].append(max(under_way, len(stack.transitions)))
    table = {}
    for c in cases:
        t, n = np.array(times[c]), np.minimum(np.array(counts[c]), 4)
        table[c] = {
            str(b): {
                "steps": int(np.sum(n == b)),
                "median_us": float(np.median(t[n == b])) if np.any(n == b) else None,
                "max_us": float(t[n == b].max()) if np.any(n == b) else None,
            }
            for b in range(5)
        }
        table[c]["all"] = {
            "steps": len(t),
            "median_us": float(np.median(t)),
            "p99_us": float(np.percentile(t, 99)),
            "max_us": float(t.max()),
        }
    return {"seconds": seconds, "rate": RATE, "damping": DAMPING, "table": table}


def report(result: dict) -> None:
    table = result["table"]
    quiet = table["limits_on"]["0"]["median_us"]
    print(
        f"TALOS, head + hands + posture, {result['rate']:.0f} Hz, damping {result['damping']}, "
        f"an operation every {EVERY * 1e3:.0f} ms, {result['seconds']:.0f} s (the first "
        f"{SETTLE:.0f} s untimed, the next {QUIET - SETTLE:.0f} s quiet)"
    )
    faded = table.get("limits_on_faded")  # absent from results older than the fade
    print(
        "transitions | steps |  limits on: median   max  (x quiet) | limits off: median   max"
        + (" | on, null_space_fade 1: median   max" if faded else "")
    )
    for b in range(5):
        on, off = table["limits_on"][str(b)], table["limits_off"][str(b)]
        if not on["steps"]:
            continue
        label = f"{b}+" if b == 4 else str(b)
        ratio = on["median_us"] / quiet if quiet else float("nan")
        line = (
            f"{label:>11} | {on['steps']:5d} | {on['median_us']:9.1f} {on['max_us']:8.1f} us "
            f"({ratio:4.2f}x) | {off['median_us']:9.1f} {off['max_us']:8.1f} us"
        )
        if faded and faded[str(b)]["steps"]:
            f = faded[str(b)]
            line += f" | {f['median_us']:9.1f} {f['max_us']:8.1f} us"
        print(line)
    on, off = table["limits_on"]["all"], table["limits_off"]["all"]
    print(
        f"whole run: limits on median {on['median_us']:.1f}, p99 {on['p99_us']:.1f}, worst "
        f"{on['max_us']:.1f} us ({on['max_us'] / quiet:.1f}x the quiet median); limits off "
        f"median {off['median_us']:.1f}, worst {off['max_us']:.1f} us"
    )
    if faded:
        f = faded["all"]
        print(
            f"whole run, limits on with null_space_fade = 1: median {f['median_us']:.1f}, p99 "
            f"{f['p99_us']:.1f}, worst {f['max_us']:.1f} us (the schedule is the same; the "
            "trajectory is the faded law's)"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    result = run(args.seconds)
    report(result)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
