"""Python-side benchmarks of smoothstack, with the peers measured in the same process.

Two groups, each run interleaved (rounds of A B C ... so that a noisy machine hits every
case alike and the ratios of one run stay meaningful):

* ``core``: the solver and the stack on the paper-size problem (38 DOF, four 6-row levels,
  the head a 6-row level of rank 4), through the Python API, with ``LinearTask``s.
* ``cycle``: the full control cycle of the paper scenario on TALOS (waist, head and two
  hands as ``FrameTask``s): kinematics, task errors and Jacobians, solve, integration (for
  smoothstack one ``Stack.step_integrate(dt, q, robot)``, all in C++; also timed as the
  two calls ``Stack.step(dt, q)`` then ``Robot.integrate``, ``smoothstack_two_calls``);
  against a numpy strict cascade (pinv + projectors), pink and mink with the same tasks
  (weights 1e4 / 1e2 / 1: they cannot express strict levels), Pinocchio's kinematics
  alone as the floor, and ``peer_baseline``: the baseline of ``bench_peers.py`` (through
  which the C++ peers, run in their own environments, are compared).
* ``cycle_breakdown``: the parts of smoothstack's cycle, each called alone from Python
  (named as in ``cpp/bench_robot.cpp``, whose C++ figures run.py prints beside them).

Usage: ``python benchmarks/bench_python.py [--quick] [--out PATH]`` (JSON on stdout by
default). Peers that are not installed are reported as skipped.
"""

from __future__ import annotations

import os

# Single-threaded BLAS: set before numpy is imported (2 noisy cores; no thread ramp-up).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections.abc import Callable  # noqa: E402
from importlib.metadata import version  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

# The timing method and the baseline of the C++ peers live in bench_peers.py (which must run
# alone in the peers' environments); this script's directory is on sys.path when run.
from bench_peers import measure, write_result  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NV = 38
DT = 1.0 / 500.0  # the paper's control rate
DAMPING = 1e-2  # the paper experiment's damping (every level)
# Peer weights per task (the waist above the head above the hands).
WEIGHTS = {"waist": 1e4, "head": 1e2, "right_hand": 1.0, "left_hand": 1.0}


# ----------------------------------------------------------------------------- core


def paper_problem(seed: int = 3) -> list[tuple[np.ndarray, np.ndarray]]:
    """The paper-size problem with TALOS's column structure (as bench_core.cpp's).

    Columns 0-5 free flyer, 18-19 torso, 20-26 left arm, 28-34 right arm, 36-37 head.
    The head depends on 4 columns only: a 6-row level of rank 4.
    """
    rng = np.random.default_rng(seed)
    cols = {
        "waist": np.r_[0:6],
        "head": np.r_[18:20, 36:38],
        "right_hand": np.r_[0:6, 18:20, 28:35],
        "left_hand": np.r_[0:6, 18:20, 20:27],
    }
    levels = []
    for c in cols.values():
        J = np.zeros((6, NV))
        J[:, c] = rng.standard_normal((6, c.size))
        levels.append((J, rng.standard_normal(6)))
    return levels


def core_cases() -> dict[str, Callable[[], object]]:
    import smoothstack

    levels = paper_problem()
    stacked = np.vstack([J for J, _ in levels])
    solver = smoothstack.HierarchicalSolver(NV)
    names = list(WEIGHTS)

    def make_stack(state: str) -> smoothstack.Stack:
        # skip_compatible=False: a compatible swap finishes at once; the blend is measured.
        stack = smoothstack.Stack(NV, skip_compatible=False)
        tasks = [smoothstack.LinearTask(n, J, r) for n, (J, r) in zip(names, levels, strict=True)]
        for t in tasks if state != "activation" else tasks[:-1]:
            stack.push(t, duration=0.0)
        stack.step(DT)
        if state == "swap":
            stack.swap("head", "right_hand", duration=1e6)  # under way for every step
        if state == "activation":
            stack.push(tasks[-1], duration=1e6)
        stack.step(DT)
        assert len(stack.transitions) == (0 if state == "steady" else 1)
        return stack

    stacks = {s: make_stack(s) for s in ("steady", "swap", "activation")}
    hierarchy = load_reference()
    return {
        "numpy_qr_floor": lambda: np.linalg.qr(stacked),
        "numpy reference cascade (tests)": lambda: hierarchy(levels, NV),
        "solve": lambda: smoothstack.solve(levels),
        "HierarchicalSolver.solve": lambda: solver.solve(levels),
        "Stack.step steady": lambda: stacks["steady"].step(DT),
        "Stack.step swap": lambda: stacks["swap"].step(DT),
        "Stack.step activation": lambda: stacks["activation"].step(DT),
    }


# ----------------------------------------------------------------------------- full cycle


def load_reference():
    """The numpy strict cascade of the tests (tests/python/reference.py)."""
    sys.path.insert(0, str(ROOT / "tests" / "python"))
    try:
        import reference
    finally:
        sys.path.pop(0)
    return reference.hierarchy


def talos_mujoco_model(urdf_path: str):
    """TALOS in MuJoCo, from the example-robot-data URDF, for mink.

    Kinematics only: the visual and collision geometry is dropped (MuJoCo needs no mesh
    for inverse kinematics), fixed links are kept as bodies (``fusestatic="false"``, so the
    gripper and camera frames exist) and a free joint is added at the root, as Pinocchio's
    free flyer.
    """
    import mujoco

    text = Path(urdf_path).read_text()
    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", text, flags=re.S)
    text = re.sub(
        r"(<robot\b[^>]*>)",
        r'\1<mujoco><compiler fusestatic="false" discardvisual="true"/></mujoco>',
        text,
        count=1,
    )
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
        path = f.name
    try:
        spec = mujoco.MjSpec.from_file(path)
    finally:
        os.unlink(path)
    spec.worldbody.first_body().add_freejoint()
    return spec.compile()


def pin_to_mujoco_q(robot, mj_model) -> Callable[[np.ndarray], np.ndarray]:
    """Maps a Pinocchio configuration to MuJoCo's qpos (joints by name, wxyz quaternion)."""
    import mujoco

    src, dst = [], []
    for jid in range(2, robot.model.njoints):
        jm = robot.model.joints[jid]
        mj = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, robot.model.names[jid])
        if jm.nq == 1 and mj >= 0:
            src.append(jm.idx_q)
            dst.append(int(mj_model.jnt_qposadr[mj]))
    src, dst = np.array(src), np.array(dst)

    def convert(q: np.ndarray) -> np.ndarray:
        out = np.array(mj_model.qpos0)
        out[:3] = q[:3]
        out[3:7] = q[[6, 3, 4, 5]]  # (x, y, z, w) -> (w, x, y, z)
        out[dst] = q[src]
        return out

    return convert


def paper_tasks() -> tuple[object, dict, np.ndarray]:
    """TALOS, the paper's four frame tasks (scenarios/paper_talos.yaml) and q0."""
    from smoothstack.scenario import load_scenario

    robot, _, tasks, _, q0 = load_scenario(ROOT / "scenarios" / "paper_talos.yaml").build()
    return robot, tasks, q0


def cycle_cases(quick: bool) -> tuple[dict[str, Callable[[], object]], Callable[[], None], dict]:
    """The control cycles, each keeping its own configuration, and a reset of them all."""
    import pinocchio as pin

    import smoothstack

    info: dict = {"tasks": list(WEIGHTS), "dt": DT, "damping": DAMPING, "skipped": {}}
    cases: dict[str, Callable[[], object]] = {}
    resets: list[Callable[[], None]] = []

    def paper_stack() -> tuple[object, dict, np.ndarray, smoothstack.Stack]:
        """A robot of its own and the paper's stack on it, every task active (outside
        transitions): each smoothstack case keeps its own trajectory."""
        robot, tasks, q0 = paper_tasks()
        stack = smoothstack.Stack(robot.nv, damping=DAMPING)
        for t in tasks.values():
            stack.push(t, duration=0.0)
        stack.step(DT, q0)
        assert not stack.busy
        return robot, tasks, q0, stack

    robot, tasks, q0, stack = paper_stack()
    targets = {name: t.target for name, t in tasks.items()}
    frames = {name: t.frame for name, t in tasks.items()}
    gains = {name: t.gain for name, t in tasks.items()}
    state = {"smoothstack": q0.copy()}

    # The cycle a Python control loop runs: one call (step + integrate, Stack.step_integrate),
    # into its own arrays (out=: q updated in place, nothing allocated).
    qdot_out = np.empty(robot.nv)

    def smoothstack_cycle() -> None:
        q = state["smoothstack"]
        stack.step_integrate(DT, q, robot, out=(qdot_out, q))

    cases["smoothstack"] = smoothstack_cycle

    # The same call returning new arrays (qdot, q_next).
    robot3, _, _, stack3 = paper_stack()
    state["smoothstack_new_arrays"] = q0.copy()

    def smoothstack_new_arrays() -> None:
        _, state["smoothstack_new_arrays"] = stack3.step_integrate(
            DT, state["smoothstack_new_arrays"], robot3
        )

    cases["smoothstack_new_arrays"] = smoothstack_new_arrays

    # The same cycle as two calls: stack.step(dt, q), then robot.integrate(q, qdot, dt).
    robot2, _, _, stack2 = paper_stack()
    state["smoothstack_two_calls"] = q0.copy()

    def smoothstack_two_calls() -> None:
        q = state["smoothstack_two_calls"]
        qdot = stack2.step(DT, q)
        state["smoothstack_two_calls"] = robot2.integrate(q, qdot, DT)

    cases["smoothstack_two_calls"] = smoothstack_two_calls

    # The textbook numpy strict cascade on the same tasks and robot model.
    hierarchy = load_reference()
    robot_np, tasks_np, _ = paper_tasks()  # a robot of its own
    state["numpy_cascade"] = q0.copy()

    def numpy_cycle() -> None:
        q = state["numpy_cascade"]
        robot_np.update(q)
        levels = [t.compute() for t in tasks_np.values()]
        v = hierarchy(levels, robot_np.nv, damping=DAMPING)
        state["numpy_cascade"] = robot_np.integrate(q, v, DT)

    cases["numpy_cascade"] = numpy_cycle

    # The baseline that bench_peers.py runs in every peer's environment (numpy cascade on
    # Pinocchio's Python bindings), here in the main one: the C++ peers' ratios go through it.
    problem = {
        "urdf": robot.urdf_path,
        "q0": q0.tolist(),
        "tasks": {
            name: {
                "frame": frames[name],
                "target": targets[name].homogeneous.tolist(),
                "gain": gains[name],
                "weight": WEIGHTS[name],
            }
            for name in WEIGHTS
        },
        "dt": DT,
        "damping": DAMPING,
    }
    info["problem"] = problem
    import bench_peers

    base_run, base_reset, _ = bench_peers.baseline_cycle(bench_peers.Problem(problem))
    cases["peer_baseline"] = base_run
    resets.append(base_reset)

    # Pinocchio alone: the kinematics four frame tasks need (the floor of a cycle).
    model = robot.model
    data = model.createData()
    fids = [model.getFrameId(f) for f in frames.values()]

    def pinocchio_floor() -> None:
        pin.computeJointJacobians(model, data, q0)
        pin.updateFramePlacements(model, data)
        for fid in fids:
            pin.getFrameJacobian(model, data, fid, pin.LOCAL)

    cases["pinocchio_floor"] = pinocchio_floor

    try:
        import pink
        import qpsolvers

        solver = "daqp" if "daqp" in qpsolvers.available_solvers else qpsolvers.available_solvers[0]
        info["qp_solver"] = solver
        conf = pink.Configuration(model, model.createData(), q0)
        pink_tasks = []
        for name in WEIGHTS:
            task = pink.tasks.FrameTask(
                frames[name],
                position_cost=WEIGHTS[name],
                orientation_cost=WEIGHTS[name],
                gain=min(1.0, gains[name] * DT),
            )
            task.set_target(targets[name])
            pink_tasks.append(task)

        def pink_cycle(limits) -> Callable[[], None]:
            def run() -> None:
                v = pink.solve_ik(
                    conf,
                    pink_tasks,
                    DT,
                    solver=solver,
                    damping=DAMPING,
                    limits=limits,
                    safety_break=False,
                )
                conf.integrate_inplace(v, DT)

            return run

        cases["pink"] = pink_cycle([])
        cases["pink_default_limits"] = pink_cycle(None)
        resets.append(lambda: conf.update(q0))
        info["pink"] = version("pin-pink")
    except ImportError as err:
        info["skipped"]["pink"] = str(err)

    try:
        import mink
        import qpsolvers

        solver = "daqp" if "daqp" in qpsolvers.available_solvers else qpsolvers.available_solvers[0]
        mj_model = talos_mujoco_model(robot.urdf_path)
        to_mj = pin_to_mujoco_q(robot, mj_model)
        mconf = mink.Configuration(mj_model, to_mj(q0))
        mink_tasks = []
        for name in WEIGHTS:
            task = mink.FrameTask(
                frames[name],
                "body",
                position_cost=WEIGHTS[name],
                orientation_cost=WEIGHTS[name],
                gain=min(1.0, gains[name] * DT),
            )
            task.set_target(mink.SE3.from_matrix(targets[name].homogeneous))
            mink_tasks.append(task)
        # The two models must agree: the waist frame of both at q0.
        waist_mj = mconf.get_transform_frame_to_world(frames["waist"], "body").as_matrix()
        robot.update(q0)
        info["mink_model_check"] = float(
            np.abs(waist_mj - robot.frame_placement(frames["waist"]).homogeneous).max()
        )

        def mink_cycle(limits) -> Callable[[], None]:
            def run() -> None:
                v = mink.solve_ik(
                    mconf, mink_tasks, DT, solver=solver, damping=DAMPING, limits=limits
                )
                mconf.integrate_inplace(v, DT)

            return run

        cases["mink"] = mink_cycle([])
        cases["mink_default_limits"] = mink_cycle(None)
        resets.append(lambda: mconf.update(to_mj(q0)))
        info["mink"] = version("mink")
        info["mujoco"] = version("mujoco")
    except Exception as err:  # any failure to build the MuJoCo model
        info["skipped"]["mink"] = f"{type(err).__name__}: {err}"

    def reset() -> None:
        # Every round starts again from the initial configuration, so that all the cycles
        # work in the same region of the configuration space.
        for key in state:
            state[key] = q0.copy()
        for r in resets:
            r()

    info["pinocchio"] = pin.__version__
    return cases, reset, info


def breakdown_cases() -> dict[str, Callable[[], object]]:
    """The parts of smoothstack's cycle, each alone (where the time of a cycle goes)."""
    import smoothstack
    from smoothstack import _core

    robot, by_name, q0 = paper_tasks()
    tasks = list(by_name.values())
    stack = smoothstack.Stack(robot.nv, damping=DAMPING)
    for t in tasks:
        stack.push(t, duration=0.0)
    stack.step(DT, q0)
    v = stack.qdot
    qs = [q0, robot.integrate(q0, v, DT)]  # alternated: update() skips an unchanged q
    flip = [0]

    def update() -> None:
        flip[0] ^= 1
        robot.update(qs[flip[0]])

    def evaluate() -> None:
        for t in tasks:
            t.update()

    def step_q() -> None:
        flip[0] ^= 1
        stack.step(DT, qs[flip[0]])

    # The names of bench_robot.cpp's breakdown, so that run.py can put them side by side.
    return {
        "robot_update": update,
        "tasks_update": evaluate,
        "stack_step_without_q": lambda: stack.step(DT),
        "stack_step_q": step_q,
        "integrate": lambda: robot.integrate(q0, v, DT),
        # The bound C++ method without the Python wrapper's argument checks.
        "integrate_bound": lambda: _core.Robot.integrate(robot, q0, v, DT),
    }


# ----------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few calls per case (smoke)")
    parser.add_argument("--out", type=Path, help="write the JSON here (default: stdout)")
    parser.add_argument("--skip-cycle", action="store_true", help="only the core group")
    args = parser.parse_args(argv)

    core_budget = (5, 2, 5) if args.quick else (500, 10, 400)
    cycle_budget = (2, 2, 3) if args.quick else (50, 10, 200)
    result: dict = {
        "schema": 1,
        "quick": args.quick,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
    }
    result["core"] = measure(core_cases(), *core_budget)
    if not args.skip_cycle:
        # Peers print warnings (e.g. limits); keep stdout for the JSON.
        with contextlib.redirect_stdout(io.StringIO()):
            cases, reset, info = cycle_cases(args.quick)
            result["cycle"] = measure(cases, *cycle_budget, before_round=reset)
        result["cycle_info"] = info
        result["cycle_breakdown"] = measure(breakdown_cases(), *core_budget)
    write_result(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
