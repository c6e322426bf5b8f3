"""Inequality levels on TALOS: the cost of a self-collision level and a hand-above-table bound.

The problem: TALOS (free flyer, 38 DOF) at 500 Hz, the waist (``base_link``, held) above the two
hands (``gripper_{right,left}_base_link``), whose targets swing across the torso and back
(period 2 s), so that the arms cross in front of it: self-collision pairs come within reach and
leave again. Two stacks, the same targets, damping 1e-2, joint limits on (the default):

* ``equalities``: waist, right hand, left hand, posture;
* ``inequalities``: a ``CollisionTask`` of TALOS's self pairs (SRDF-disabled pairs removed;
  capacity 32, safety 1 cm, influence 5 cm, gain 0.5 m/s) and a ``FramePositionBoundTask``
  keeping the right hand above a table 5 cm under its start, then the same four tasks.

Measured: the time of one control cycle (targets set, collision distances, solve, integrate),
the two cases interleaved in rounds of ``chunk`` cycles, each continuing its own trajectory;
median, p99 and the worst cycle, and the ratio of the medians (issue 23's target is 2x). And,
from one untimed run, the pairs in reach per step, the smallest distance, the largest per-step
``|Δqdot|_inf``.

The inequality levels are solved by the dense reference active set (``InequalityCascade``):
this benchmark is where its cost shows.

Usage: ``python benchmarks/bench_inequalities.py [--quick] [--out PATH] [--seconds S]``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_peers import stats, write_result  # noqa: E402

DT = 1.0 / 500.0
DAMPING = 1e-2
GAIN = 2.0
PERIOD = 2.0  # s, of the hands' swing
FRAMES = {"waist": "base_link", "right_hand": "gripper_right_base_link"}
FRAMES["left_hand"] = "gripper_left_base_link"


class Controller:
    """One stack on its own robot, following the swinging targets from half_sitting."""

    def __init__(self, inequalities: bool):
        import pinocchio as pin

        import smoothstack
        from smoothstack.tasks import FrameTask, PostureTask

        robot = smoothstack.Robot.from_example("talos")
        self.robot, self.q0 = robot, robot.q0.copy()
        robot.update(self.q0)
        self.start = {n: robot.frame_placement(f) for n, f in FRAMES.items()}
        self.tasks = {
            n: FrameTask(n, robot, f, target=self.start[n], gain=GAIN) for n, f in FRAMES.items()
        }
        self.stack = smoothstack.Stack(robot.nv, damping=DAMPING)
        self.collision = None
        if inequalities:
            model = smoothstack.CollisionModel(
                robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs
            )
            self.collision = smoothstack.CollisionTask(
                "self_collision", robot, model, 32, 0.01, 0.05, 0.5, pairs="self"
            )
            table = pin.SE3(np.eye(3), self.start["right_hand"].translation - [0.0, 0.0, 0.05])
            bound = smoothstack.FramePositionBoundTask(
                "above_table", robot, FRAMES["right_hand"], table, lower=[-np.inf, -np.inf, 0.0]
            )
            self.stack.push(self.collision, 0.0)
            self.stack.push(bound, 0.0)
        for n in FRAMES:
            self.stack.push(self.tasks[n], 0.0)
        self.stack.push(PostureTask("posture", robot, gain=1.0), 0.0)
        self.reset()

    def reset(self) -> None:
        self.q = self.q0.copy()
        self.k = 0

    def targets(self, k: int) -> None:
        # The hands swing towards and past the midline (y = 0) and back: the arms cross.
        s = 0.5 * (1.0 - np.cos(2.0 * np.pi * k * DT / PERIOD))
        for name, sign in (("right_hand", 1.0), ("left_hand", -1.0)):
            M = self.start[name].copy()
            M.translation = M.translation + [0.25 * s, sign * 0.45 * s, 0.1 * s]
            self.tasks[name].target = M

    def cycle(self) -> np.ndarray:
        self.targets(self.k)
        qdot, self.q = self.stack.step_integrate(DT, self.q, self.robot)
        self.k += 1
        return qdot


def quality(seconds: float) -> dict:
    out = {}
    for name in ("equalities", "inequalities"):
        c = Controller(name == "inequalities")
        last, jump, in_reach, smallest = None, 0.0, [], np.inf
        for _ in range(round(seconds / DT)):
            qdot = c.cycle().copy()
            if last is not None:
                jump = max(jump, float(np.max(np.abs(qdot - last))))
            last = qdot
            if c.collision is not None:
                in_reach.append(c.collision.pairs_in_reach)
                smallest = min(smallest, c.collision.smallest_distance)
        row = {"largest_dqdot": jump}
        if in_reach:
            row.update(
                pairs_in_reach_median=float(np.median(in_reach)),
                pairs_in_reach_max=int(np.max(in_reach)),
                smallest_distance_m=float(smallest),
            )
        out[name] = row
    return out


def timing(seconds: float, rounds: int, chunk: int) -> dict:
    cases = {name: Controller(name == "inequalities") for name in ("equalities", "inequalities")}
    steps = round(seconds / DT)
    samples = {name: [] for name in cases}
    clock = time.perf_counter_ns
    for _ in range(rounds):
        for name, c in cases.items():
            out = samples[name]
            for _ in range(chunk):
                if c.k >= steps:
                    c.reset()
                t0 = clock()
                c.cycle()
                out.append(clock() - t0)
    result = {}
    for name, s in samples.items():
        row = stats(s)
        row["max_us"] = float(max(s)) * 1e-3
        result[name] = row
    result["ratio_of_medians"] = (
        result["inequalities"]["median_us"] / result["equalities"]["median_us"]
    )
    return result


def report(result: dict) -> None:
    t = result["cycle"]
    print("TALOS cycle with a self-collision level and a hand-above-table bound (500 Hz)")
    print(f"{'case':<14}{'median us':>11}{'p99 us':>10}{'max us':>10}")
    for name in ("equalities", "inequalities"):
        r = t[name]
        print(f"{name:<14}{r['median_us']:>11.1f}{r['p99_us']:>10.1f}{r['max_us']:>10.1f}")
    print(f"ratio of medians: {t['ratio_of_medians']:.2f}x (target: 2x)")
    q = result["quality"]["inequalities"]
    print(
        f"pairs in reach: median {q['pairs_in_reach_median']:.0f}, max {q['pairs_in_reach_max']}; "
        f"smallest distance {q['smallest_distance_m'] * 100:.2f} cm; largest |dqdot| "
        f"{q['largest_dqdot']:.3f} rad/s (equalities: "
        f"{result['quality']['equalities']['largest_dqdot']:.3f})"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short run (a smoke test)")
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    seconds = 0.5 if args.quick else args.seconds
    rounds, chunk = (2, 20) if args.quick else (10, 100)
    result = {"quality": quality(seconds), "cycle": timing(seconds, rounds, chunk)}
    report(result)
    write_result(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
