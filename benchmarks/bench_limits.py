"""Joint limits on the TALOS problem: smoothstack against itself without limits, pink and mink.

The problem: TALOS (free flyer, 38 DOF) at 500 Hz with three 6-D frame tasks, the waist
(``base_link``, held) above the two hands (``gripper_{right,left}_base_link``), whose targets
go round circles 0.4 m in front of and 0.25 m above their initial poses (period 1.5 s): the
wrists (``arm_*_7``) and the torso (``torso_2``) are driven into their limits and out again,
over and over. Every controller runs the same targets from ``half_sitting`` with damping
1e-2; pink and mink with weights 1e4 (waist) / 1 (hands), as in ``bench_python.py``.

Two measurements:

* ``quality``: one run of ``--seconds`` (3 s, 1500 cycles) per controller, not timed: the
  largest limit violation (actuated joints, radians beyond the model's position limits),
  the largest per-step ``|Δqdot|_inf`` over the actuated joints, overall and in the steps
  around a joint entering or leaving the 1e-3 rad band at its limit, and for smoothstack
  the active-set changes per step (``stack.saturation``) and the largest jump into a step
  whose active set changed. The unbounded law's own largest jump (``smoothstack_no_limits``)
  is small: what the others add comes from their limits.
  ``quality_half_dt``: the same at 1 kHz (a continuous law's jumps halve with the period,
  a discontinuous one keeps its jump).
* ``cycle``: the time of one control cycle (targets set, solve, integrate), the cases
  interleaved in rounds of ``chunk`` cycles, each case continuing its own trajectory (and
  starting it again from ``half_sitting`` at its end), so that every case is timed over the
  same mix of free, saturating and saturated steps. Cases: ``smoothstack_limits`` (the
  default, ``joint_limits=True``), ``smoothstack_no_limits`` (the same stack,
  ``joint_limits=False``: the baseline of the 1.5x target), ``pink_default_limits``
  (``limits=None``: its configuration and velocity limits), ``mink_limits``
  (``ConfigurationLimit`` + ``VelocityLimit`` with the URDF's velocity limits).

Usage: ``python benchmarks/bench_limits.py [--quick] [--out PATH] [--seconds S]``.
Peers that are not installed are reported as skipped.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from importlib.metadata import version  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_peers import measure, write_result  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DT = 1.0 / 500.0
DAMPING = 1e-2
GAIN = 2.0  # 1/s, every task
WEIGHTS = {"waist": 1e4, "right_hand": 1.0, "left_hand": 1.0}  # pink and mink
FRAMES = {"waist": "base_link", "right_hand": "gripper_right_base_link"}
FRAMES["left_hand"] = "gripper_left_base_link"
PERIOD = 1.5  # s, of the hand targets' circles
BAND = 1e-3  # rad: a joint this close to a limit (or beyond) is "at the limit"


# ----------------------------------------------------------------------------- problem


@dataclass
class Problem:
    robot: object
    q0: np.ndarray
    start: dict  # frame name -> initial pin.SE3
    steps: int
    dt: float = DT
    names: list[str] = field(default_factory=list)  # actuated joints, model order

    def targets(self, k: int) -> dict:
        """The three targets (pin.SE3) at step ``k``."""
        import pinocchio as pin

        t = k * self.dt
        out = {"waist": self.start["waist"]}
        for name, side in (("right_hand", -1.0), ("left_hand", 1.0)):
            T = self.start[name]
            c, s = np.cos(2 * np.pi * t / PERIOD), np.sin(2 * np.pi * t / PERIOD)
            p = T.translation + np.array([0.4, 0.15 * side, 0.25]) + 0.15 * np.array([0, c, s])
            out[name] = pin.SE3(T.rotation, p)
        return out


def make_problem(seconds: float, dt: float = DT) -> Problem:
    import smoothstack

    robot = smoothstack.Robot.from_example("talos")
    q0 = np.array(robot.configurations["half_sitting"], dtype=np.float64)
    robot.update(q0)
    start = {name: robot.frame_placement(frame) for name, frame in FRAMES.items()}
    names = [n for n in robot.joint_names if robot.joint_nq(n) == 1]
    assert len(names) == len(robot.q_indices)
    return Problem(robot, q0, start, int(round(seconds / dt)), dt, names)


# ----------------------------------------------------------------------------- controllers
# Each controller: ``step(k) -> (actuated q before the step, actuated qdot)`` in the robot
# model's joint order, and ``reset()``. The same objects are timed and measured.


@dataclass
class Controller:
    step: Callable[[int], tuple[np.ndarray, np.ndarray]]
    reset: Callable[[], None]
    saturation: Callable[[], set] | None = None  # smoothstack: the saturated (joint, side)


def smoothstack_controller(problem: Problem, limits: bool) -> Controller:
    import smoothstack
    from smoothstack.tasks import FrameTask

    robot = problem.robot
    tasks = {
        name: FrameTask(name, robot, frame, target=problem.start[name], gain=GAIN)
        for name, frame in FRAMES.items()
    }
    stack = smoothstack.Stack(robot.nv, damping=DAMPING, joint_limits=limits)
    for t in tasks.values():
        stack.push(t, duration=0.0)
    qi, vi = robot.q_indices, robot.v_indices
    state = {"q": problem.q0.copy()}

    def step(k: int) -> tuple[np.ndarray, np.ndarray]:
        for name, T in problem.targets(k).items():
            if name != "waist":
                tasks[name].set_target(T)
        q = state["q"]
        qdot = stack.step(problem.dt, q)
        state["q"] = robot.integrate(q, qdot, problem.dt)
        return q[qi], qdot[vi]

    def reset() -> None:
        state["q"] = problem.q0.copy()

    def saturation() -> set:
        return {(s.joint, s.side) for s in stack.saturation}

    return Controller(step, reset, saturation if limits else None)


def pink_controller(problem: Problem) -> Controller:
    import pink
    import pinocchio as pin
    import qpsolvers

    solver = "daqp" if "daqp" in qpsolvers.available_solvers else qpsolvers.available_solvers[0]
    model = problem.robot.model
    conf = pink.Configuration(model, model.createData(), problem.q0)
    tasks = {}
    for name, frame in FRAMES.items():
        task = pink.tasks.FrameTask(
            frame,
            position_cost=WEIGHTS[name],
            orientation_cost=WEIGHTS[name],
            gain=min(1.0, GAIN * problem.dt),
        )
        task.set_target(problem.start[name])
        tasks[name] = task
    qi = np.array([model.joints[model.getJointId(n)].idx_q for n in problem.names])
    vi = np.array([model.joints[model.getJointId(n)].idx_v for n in problem.names])

    def step(k: int) -> tuple[np.ndarray, np.ndarray]:
        for name, T in problem.targets(k).items():
            if name != "waist":
                tasks[name].set_target(T)
        q = conf.q.copy()
        v = pink.solve_ik(
            conf,
            list(tasks.values()),
            problem.dt,
            solver=solver,
            damping=DAMPING,
            safety_break=False,
        )
        conf.integrate_inplace(v, problem.dt)
        return q[qi], v[vi]

    def reset() -> None:
        conf.update(problem.q0)

    del pin
    return Controller(step, reset)


def mink_controller(problem: Problem) -> Controller:
    import mink
    import mujoco
    import qpsolvers
    from bench_python import pin_to_mujoco_q, talos_mujoco_model

    solver = "daqp" if "daqp" in qpsolvers.available_solvers else qpsolvers.available_solvers[0]
    robot = problem.robot
    mj_model = talos_mujoco_model(robot.urdf_path)
    to_mj = pin_to_mujoco_q(robot, mj_model)
    conf = mink.Configuration(mj_model, to_mj(problem.q0))
    tasks = {}
    for name, frame in FRAMES.items():
        task = mink.FrameTask(
            frame,
            "body",
            position_cost=WEIGHTS[name],
            orientation_cost=WEIGHTS[name],
            gain=min(1.0, GAIN * problem.dt),
        )
        task.set_target(mink.SE3.from_matrix(problem.start[name].homogeneous))
        tasks[name] = task
    ids = [mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in problem.names]
    assert min(ids) >= 0, "every actuated joint of the Pinocchio model is in the MuJoCo one"
    qi = np.array([int(mj_model.jnt_qposadr[j]) for j in ids])
    vi = np.array([int(mj_model.jnt_dofadr[j]) for j in ids])
    vmax = np.asarray(robot.velocity_limits)
    velocities = {n: float(v) for n, v in zip(problem.names, vmax, strict=True) if v < 1e300}
    limits = [mink.ConfigurationLimit(mj_model)]
    if velocities:
        limits.append(mink.VelocityLimit(mj_model, velocities))

    def step(k: int) -> tuple[np.ndarray, np.ndarray]:
        for name, T in problem.targets(k).items():
            if name != "waist":
                tasks[name].set_target(mink.SE3.from_matrix(T.homogeneous))
        q = conf.q.copy()
        v = mink.solve_ik(
            conf, list(tasks.values()), problem.dt, solver=solver, damping=DAMPING, limits=limits
        )
        conf.integrate_inplace(v, problem.dt)
        return q[qi], v[vi]

    def reset() -> None:
        conf.update(to_mj(problem.q0))

    return Controller(step, reset)


# ----------------------------------------------------------------------------- quality


def quality(problem: Problem, ctrl: Controller) -> dict:
    """One run from q0: limit violation, |Δqdot|, active-set changes."""
    robot = problem.robot
    lo, up = np.asarray(robot.lower_limits), np.asarray(robot.upper_limits)
    ctrl.reset()
    qs, qdots, changes = [], [], []
    last: set = set()
    for k in range(problem.steps):
        q, qdot = ctrl.step(k)
        qs.append(q)
        qdots.append(qdot)
        if ctrl.saturation is not None:
            now = ctrl.saturation()
            changes.append(len(now ^ last))
            last = now
    ctrl.reset()
    qs, qdots = np.array(qs), np.array(qdots)
    beyond = np.maximum(qs - up, lo - qs)  # > 0 outside
    at_limit = beyond > -BAND
    jumps = np.abs(np.diff(qdots, axis=0)).max(axis=1)  # jumps[k-1]: from step k-1 to k
    switch = np.flatnonzero(np.any(at_limit[1:] != at_limit[:-1], axis=1)) + 1
    near = np.zeros(len(jumps), bool)
    for s in switch:  # the jumps into and out of step s, and the next one
        near[max(s - 2, 0) : min(s + 1, len(jumps))] = True
    names = np.array(problem.names)
    out = {
        "steps": int(problem.steps),
        "max_violation_rad": float(max(beyond.max(), 0.0)),
        "violating_joints": sorted(set(names[np.any(beyond > 1e-9, axis=0)].tolist())),
        "joints_at_limits": sorted(set(names[np.any(at_limit, axis=0)].tolist())),
        "limit_switches": int(len(switch)),
        "max_dqdot": float(jumps.max()),
        "max_dqdot_at_switch": float(jumps[near].max()) if near.any() else 0.0,
        "max_abs_qdot": float(np.abs(qdots).max()),
    }
    if changes:
        c = np.array(changes)
        # The jumps into the steps whose active set changed (smoothstack only).
        changed = c[1:] > 0
        out["max_dqdot_at_active_set_change"] = (
            float(jumps[changed].max()) if changed.any() else 0.0
        )
        out["active_set_changes"] = {
            "mean": float(c.mean()),
            "max": int(c.max()),
            "steps_with_changes": int(np.count_nonzero(c)),
            "histogram": {int(n): int(np.count_nonzero(c == n)) for n in np.unique(c)},
        }
    return out


# ----------------------------------------------------------------------------- main


def cycle_case(problem: Problem, ctrl: Controller) -> Callable[[], None]:
    """One timed cycle, continuing the controller's trajectory (restarted at its end)."""
    state = {"k": 0}

    def run() -> None:
        k = state["k"]
        if k == problem.steps:
            ctrl.reset()
            k = 0
        ctrl.step(k)
        state["k"] = k + 1

    return run


def controllers(problem: Problem, skipped: dict) -> dict[str, Controller]:
    out = {
        "smoothstack_limits": smoothstack_controller(problem, True),
        "smoothstack_no_limits": smoothstack_controller(problem, False),
    }
    try:
        out["pink_default_limits"] = pink_controller(problem)
    except ImportError as err:
        skipped["pink"] = str(err)
    try:
        out["mink_limits"] = mink_controller(problem)
    except Exception as err:  # ImportError, or the MuJoCo model does not build
        skipped["mink"] = f"{type(err).__name__}: {err}"
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few cycles (smoke)")
    parser.add_argument("--out", type=Path, help="write the JSON here (default: stdout)")
    parser.add_argument("--seconds", type=float, help="length of the quality runs (default 3)")
    args = parser.parse_args(argv)
    seconds = args.seconds or (0.2 if args.quick else 3.0)
    budget = (2, 2, 5) if args.quick else (50, 30, 100)
    result: dict = {"schema": 1, "quick": args.quick, "python": sys.version.split()[0]}
    info: dict = {"dt": DT, "damping": DAMPING, "gain": GAIN, "weights": WEIGHTS}
    info["frames"], info["skipped"], info["seconds"] = FRAMES, {}, seconds
    # Peers print warnings (e.g. outside their limits); keep stdout for the JSON.
    with contextlib.redirect_stdout(io.StringIO()):
        problem = make_problem(seconds)
        ctrls = controllers(problem, info["skipped"])
        result["quality"] = {name: quality(problem, c) for name, c in ctrls.items()}
        # The same runs at half the period: a continuous law's jumps halve, a jump stays.
        half = make_problem(seconds, DT / 2)
        result["quality_half_dt"] = {
            name: quality(half, c) for name, c in controllers(half, {}).items()
        }
        cases = {name: cycle_case(problem, c) for name, c in ctrls.items()}
        result["cycle"] = measure(cases, *budget)
    import pinocchio as pin

    info["pinocchio"] = pin.__version__
    for dist in ("pin-pink", "mink", "mujoco", "daqp"):
        with contextlib.suppress(Exception):
            info[dist] = version(dist)
    result["info"] = info
    write_result(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
