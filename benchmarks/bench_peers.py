"""The C++ peers (TSID, PlaCo) on the benchmark's TALOS problem, each in its own environment.

TSID and PlaCo pin other Pinocchio versions than smoothstack's, so ``run.py`` runs this
script in one virtual environment per peer (``build/bench/venv-<peer>``). It must not import
smoothstack: the only thing shared with the main environment is the problem (a JSON file
written by ``bench_python.py``: URDF, q0, frames, targets, gains, weights, dt, damping) and a
common baseline run in every environment, interleaved with the peer:

* ``baseline``: a numpy strict cascade (pinv + projectors, damped, as in
  ``tests/python/reference.py``) on the same four frame tasks (log6 errors, their Jacobians
  from Pinocchio's Python bindings), then ``pinocchio.integrate``. Its cost is dominated by
  numpy's SVDs, so it weighs about the same in every environment, and a peer's time divided
  by it can be compared with smoothstack's divided by the same baseline in the main one.
* ``tsid``: TSID's ``InverseDynamicsFormulationAccForce`` with the four ``TaskSE3Equality``
  (weights 1e4 / 1e2 / 1 / 1 in one cost level, Kp = gain^2, Kd = 2 gain: the acceleration
  analogue of the velocity tasks), no contact and no gravity (the velocity problem has
  neither), a ``TaskJointPosture`` with Kp = 0 and weight ``damping`` as a regulariser of the
  joint accelerations (without it the cycle diverged), solved by ``SolverHQuadProgFast``; per cycle
  ``computeProblemData`` (kinematics and dynamics), the solve, ``getAccelerations`` and the
  integration of (q, v). TSID has no velocity-level formulation: this is the closest problem
  it can express, and it carries more (the mass matrix, the 6 free-flyer dynamics rows).
* ``placo``: PlaCo's ``KinematicsSolver`` with four frame tasks (soft, the same weights), a
  regularisation task of weight ``damping``, its joint and velocity limits off; per cycle
  ``update_kinematics`` and one ``solve(True)`` (which integrates). Its tasks have no gain:
  each solve corrects the whole error (a gain of 1/dt). Also ``placo_default_limits``: the
  same with PlaCo's default limits (its joint limits as inequalities).

The torque-level cycle (``--dynamics P.json``, the problem written by bench_dynamics.cpp):

* ``pinocchio_floor``: the Pinocchio calls of bench_dynamics.cpp's floor from this
  environment's Python bindings (no baseline: this floor plays its part).
* ``tsid_cycle``: TSID's ``InverseDynamicsFormulationAccForce`` on the same problem (two
  levels only: the dynamics and contacts hard, the tasks weighted), solved by
  ``SolverHQuadProgFast``; per cycle ``computeProblemData`` + ``solve`` +
  ``getActuatorForces``, alternating the problem's two states. Its parts: ``tsid_compute``,
  ``tsid_solve``, ``tsid_torque``.

Usage: ``python bench_peers.py --peer {none,tsid,placo} --problem P.json [--quick] [--out O]``,
or ``--peer {none,tsid} --dynamics P.json``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from importlib.metadata import version  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

TOL = 1e-10  # rank threshold of the cascade, relative to ||J||


# ----------------------------------------------------------------------------- timing
# The method of every Python benchmark here (bench_python.py imports it from this file,
# which must run alone, with numpy only, in the peers' environments).


def stats(samples_ns: list[int]) -> dict:
    """Median, p99, mean and min in microseconds."""
    s = np.sort(np.asarray(samples_ns, dtype=np.float64)) * 1e-3
    if s.size == 0:
        return {"n": 0}
    return {
        "n": int(s.size),
        "median_us": float(np.median(s)),
        "p99_us": float(s[int(round(0.99 * (s.size - 1)))]),
        "mean_us": float(s.mean()),
        "min_us": float(s[0]),
    }


def measure(
    cases: dict[str, Callable[[], object]],
    warmup: int,
    rounds: int,
    chunk: int,
    before_round: Callable[[], None] | None = None,
) -> dict[str, dict]:
    """Times every call of every case, interleaved in ``rounds`` rounds of ``chunk`` calls."""
    clock = time.perf_counter_ns
    samples: dict[str, list[int]] = {name: [] for name in cases}
    for fn in cases.values():
        for _ in range(warmup):
            fn()
    for _ in range(rounds):
        if before_round is not None:
            before_round()
        for name, fn in cases.items():
            out = samples[name]
            for _ in range(chunk):
                t0 = clock()
                fn()
                out.append(clock() - t0)
    return {name: stats(s) for name, s in samples.items()}


# ----------------------------------------------------------------------------- the problem


def kinematic_urdf(urdf_path: str) -> str:
    """The URDF without visual and collision elements (no mesh is needed), in a temp file."""
    text = Path(urdf_path).read_text()
    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", text, flags=re.S)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
        return f.name


class Problem:
    """The problem file: TALOS with a free flyer, four frame tasks, dt, damping."""

    def __init__(self, source: Path | dict):
        p = source if isinstance(source, dict) else json.loads(Path(source).read_text())
        self.urdf = p["urdf"]
        self.q0 = np.array(p["q0"], dtype=np.float64)
        self.names = list(p["tasks"])
        self.frames = [p["tasks"][n]["frame"] for n in self.names]
        self.targets = [np.array(p["tasks"][n]["target"]) for n in self.names]  # 4 x 4
        self.gains = [float(p["tasks"][n]["gain"]) for n in self.names]
        self.weights = [float(p["tasks"][n]["weight"]) for n in self.names]
        self.dt = float(p["dt"])
        self.damping = float(p["damping"])


# ----------------------------------------------------------------------------- baseline
# The strict damped cascade of tests/python/reference.py (eq. 5 / eq. 8), its few lines.


def _pinv(M: np.ndarray, scale: float, damping: float = 0.0) -> np.ndarray:
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    keep = s > TOL * scale
    if not np.any(keep):
        return np.zeros((M.shape[1], M.shape[0]))
    s_k = s[keep]
    inv = s_k / (s_k**2 + damping) if damping > 0.0 else 1.0 / s_k
    return (Vt[keep].T * inv) @ U[:, keep].T


def cascade(levels: list[tuple[np.ndarray, np.ndarray]], n: int, damping: float) -> np.ndarray:
    """qdot of the strict hierarchy, each level damped by ``damping``: pinv + projectors."""
    v = np.zeros(n)
    P = np.eye(n)
    for i, (J, e) in enumerate(levels):
        scale = float(np.linalg.svd(J, compute_uv=False)[0])
        v = v + _pinv(J @ P, scale, damping) @ (e - J @ v)
        Jbar = np.vstack([Jk for Jk, _ in levels[: i + 1]])
        P = np.eye(n) - _pinv(Jbar, float(np.linalg.svd(Jbar, compute_uv=False)[0])) @ Jbar
    return v


def baseline_cycle(problem: Problem) -> tuple[Callable[[], None], Callable[[], None], dict]:
    """The numpy cascade's cycle on Pinocchio's Python bindings, and its reset."""
    import pinocchio as pin

    path = kinematic_urdf(problem.urdf)
    try:
        model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    finally:
        os.unlink(path)
    data = model.createData()
    fids = [model.getFrameId(f) for f in problem.frames]
    targets = [pin.SE3(T[:3, :3], T[:3, 3]) for T in problem.targets]
    state = {"q": problem.q0.copy()}

    def run() -> None:
        q = state["q"]
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        levels = []
        for fid, target, gain in zip(fids, targets, problem.gains, strict=True):
            rel = target.actInv(data.oMf[fid])
            J = pin.Jlog6(rel) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL)
            levels.append((J, -gain * pin.log6(rel).vector))
        v = cascade(levels, model.nv, problem.damping)
        state["q"] = pin.integrate(model, q, v * problem.dt)

    def reset() -> None:
        state["q"] = problem.q0.copy()

    return run, reset, {"pinocchio": pin.__version__, "numpy": np.__version__}


# ----------------------------------------------------------------------------- peers


def tsid_cycle(problem: Problem) -> tuple[dict[str, Callable[[], None]], Callable[[], None], dict]:
    """TSID: the acceleration-level problem closest to the four velocity tasks."""
    import pinocchio as pin
    import tsid

    if not hasattr(tsid, "RobotWrapper"):  # the 1.7.1 wheel nests its package one level down
        from tsid import tsid_pywrap as tsid

    path = kinematic_urdf(problem.urdf)
    try:
        robot = tsid.RobotWrapper(path, [], pin.JointModelFreeFlyer(), False)
    finally:
        os.unlink(path)
    # No contact and no gravity: the velocity-level problem has neither; with gravity the
    # floating robot falls and the waist task fights it.
    robot.setGravity(pin.Motion.Zero())
    model = robot.model()
    formulation = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    v0 = np.zeros(model.nv)
    formulation.computeProblemData(0.0, problem.q0, v0)
    # TSID's objects hold C++ references to each other (the formulation to the robot, to
    # the tasks): all must outlive the cycle.
    keep: list = [robot]
    for name, frame, T, gain, weight in zip(
        problem.names,
        problem.frames,
        problem.targets,
        problem.gains,
        problem.weights,
        strict=True,
    ):
        task = tsid.TaskSE3Equality(name, robot, frame)
        task.setKp(gain**2 * np.ones(6))
        task.setKd(2.0 * gain * np.ones(6))
        formulation.addMotionTask(task, weight, 1, 0.0)
        traj = tsid.TrajectorySE3Constant(name, pin.SE3(T[:3, :3], T[:3, 3]))
        task.setReference(traj.computeNext())
        keep += [task, traj]
    # A joint-space regulariser, the analogue of the damping: TaskJointPosture with Kp = 0
    # (no posture is tracked) damps the joint accelerations. Without it the QP is regularised
    # only by TSID's 1e-8 on the Hessian and the cycle diverged to NaN here.
    na = model.nv - 6
    posture = tsid.TaskJointPosture("regularisation", robot)
    posture.setKp(np.zeros(na))
    posture.setKd(2.0 * max(problem.gains) * np.ones(na))
    formulation.addMotionTask(posture, problem.damping, 1, 0.0)
    posture_ref = tsid.TrajectoryEuclidianConstant("regularisation", problem.q0[7:])
    posture.setReference(posture_ref.computeNext())
    keep += [posture, posture_ref]
    solver = tsid.SolverHQuadProgFast("qp")
    solver.resize(formulation.nVar, formulation.nEq, formulation.nIn)
    dt = problem.dt
    state = {"t": 0.0, "q": problem.q0.copy(), "v": v0.copy()}

    def run(_keep: list = keep) -> None:
        hqp = formulation.computeProblemData(state["t"], state["q"], state["v"])
        sol = solver.solve(hqp)
        if sol.status != 0:
            raise RuntimeError(f"TSID's QP failed (status {sol.status})")
        state["v"] = state["v"] + dt * formulation.getAccelerations(sol)
        state["q"] = pin.integrate(model, state["q"], dt * state["v"])
        state["t"] += dt

    def reset() -> None:
        state.update(t=0.0, q=problem.q0.copy(), v=v0.copy())

    run()  # fails here, not in the timing, if TSID cannot solve the problem
    reset()
    info = {
        "tsid": version("tsid"),
        "measured": "InverseDynamicsFormulationAccForce + 4 TaskSE3Equality (weights "
        + "/".join(f"{w:g}" for w in problem.weights)
        + f", Kp = gain^2, Kd = 2 gain) + TaskJointPosture regulariser (weight "
        f"{problem.damping:g}, Kp = 0), no contact, SolverHQuadProgFast; per cycle "
        "computeProblemData + solve + getAccelerations + integrate (q, v)",
        "variables": int(formulation.nVar),
        "equalities": int(formulation.nEq),
    }
    return {"tsid": run}, reset, info


def placo_cycle(problem: Problem) -> tuple[dict[str, Callable[[], None]], Callable[[], None], dict]:
    """PlaCo: its KinematicsSolver with four soft frame tasks, one solve per cycle.

    Two cases: ``placo`` (joint and velocity limits off: the same problem as the others) and
    ``placo_default_limits`` (PlaCo's defaults, its joint limits as inequalities).
    """
    import placo

    def make(limits_off: bool) -> tuple[Callable[[], None], Callable[[], None]]:
        path = kinematic_urdf(problem.urdf)
        try:
            robot = placo.RobotWrapper(path, placo.Flags.ignore_collisions)
        finally:
            os.unlink(path)
        solver = placo.KinematicsSolver(robot)
        solver.dt = problem.dt
        if limits_off:
            solver.enable_joint_limits(False)
            solver.enable_velocity_limits(False)
        for name, frame, T, weight in zip(
            problem.names, problem.frames, problem.targets, problem.weights, strict=True
        ):
            task = solver.add_frame_task(frame, np.array(T))
            task.configure(name, "soft", weight, weight)
        # PlaCo's tasks have no gain: each solve corrects the whole error. Without limits
        # that diverges on these (unreachable) targets; the regularisation delta ||dq||^2
        # (its analogue of the damping) keeps it bounded.
        solver.add_regularization_task(problem.damping)

        def reset() -> None:
            robot.state.q = problem.q0.copy()
            robot.update_kinematics()

        def run(_keep: tuple = (robot, solver)) -> None:
            robot.update_kinematics()
            solver.solve(True)

        reset()
        return run, reset

    run, reset = make(True)
    run_limits, reset_limits = make(False)
    info = {
        "placo": version("placo"),
        "measured": "KinematicsSolver + 4 frame tasks (soft, weights "
        + "/".join(f"{w:g}" for w in problem.weights)
        + f"), regularisation task {problem.damping:g}, joint and velocity limits off; per "
        "cycle update_kinematics + solve(True) (solve and integrate); placo_default_limits: "
        "the same with PlaCo's default limits",
    }
    return (
        {"placo": run, "placo_default_limits": run_limits},
        lambda: (reset(), reset_limits()),
        info,
    )


# ----------------------------------------------------------------------------- torque level
# The torque-level cycle of bench_dynamics.cpp, whose JSON "problem" is read here: TALOS on
# both soles (6D contacts), CoM, the two hands, the posture and a force regularisation.


class DynamicsProblem:
    """bench_dynamics.cpp's problem: two states, frames, targets, gains, TSID's weights."""

    def __init__(self, source: Path | dict):
        p = source if isinstance(source, dict) else json.loads(Path(source).read_text())
        self.urdf = p["urdf"]
        self.q = [np.array(q, dtype=np.float64) for q in p["q"]]
        self.v = [np.array(v, dtype=np.float64) for v in p["v"]]
        self.feet = list(p["feet"])
        self.hands = list(p["hands"])
        self.hand_targets = [np.array(T, dtype=np.float64) for T in p["hand_targets"]]
        self.com_target = np.array(p["com_target"], dtype=np.float64)
        self.q_posture = np.array(p["q_posture"], dtype=np.float64)
        self.force_reference = np.array(p["force_reference"], dtype=np.float64)
        self.kp = float(p["kp"])
        self.kd = float(p["kd"])
        self.weights = {k: float(w) for k, w in p["weights"].items()}


def _free_flyer_model(urdf: str):
    import pinocchio as pin

    path = kinematic_urdf(urdf)
    try:
        return pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    finally:
        os.unlink(path)


def dynamics_floor(problem: DynamicsProblem) -> tuple[dict[str, Callable[[], None]], dict]:
    """The Pinocchio calls of bench_dynamics.cpp's floor, from Python (this environment's pin)."""
    import pinocchio as pin

    model = _free_flyer_model(problem.urdf)
    data, data_com = model.createData(), model.createData()
    frames = [model.getFrameId(f) for f in problem.feet + problem.hands]
    targets = [pin.SE3(T[:3, :3], T[:3, 3]) for T in problem.hand_targets]
    zero = np.zeros(model.nv)
    state = {"k": 0}
    local = pin.ReferenceFrame.LOCAL

    def run() -> None:
        k = state["k"] = 1 - state["k"]
        q, v = problem.q[k], problem.v[k]
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)
        pin.forwardKinematics(model, data, q, v, zero)
        pin.computeJointJacobians(model, data)
        pin.updateFramePlacements(model, data)
        for f in frames:
            pin.getFrameJacobian(model, data, f, local)
            pin.getFrameAcceleration(model, data, f, local)
        for f, target in zip(frames[2:], targets, strict=True):
            pin.getFrameVelocity(model, data, f, local)
            pin.log6(target.actInv(data.oMf[f]))
        pin.centerOfMass(model, data_com, q, v, zero)
        pin.jacobianCenterOfMass(model, data_com, False)
        pin.difference(model, problem.q_posture, q)

    return {"pinocchio_floor": run}, {"pinocchio": pin.__version__, "numpy": np.__version__}


# The soles' corners for TSID's Contact6d (m, in the sole frame): TALOS's foot, 0.21 x 0.138.
TALOS_SOLE = (0.10, 0.11, 0.069, 0.069)  # forward, backward, left, right half-extents


def tsid_dynamics(problem: DynamicsProblem) -> tuple[dict[str, Callable[[], None]], dict]:
    """TSID's InverseDynamicsFormulationAccForce on bench_dynamics.cpp's problem.

    Level 0 (hard): the dynamics and the two Contact6d (Kp = Kd = 0: zero sole acceleration,
    as ours). Level 1, one weighted cost (TSID's HQP solvers take two levels): the CoM, the two
    hands (TaskSE3Equality), the posture and the contacts' force regularisation towards the
    same reference, weights decreasing with our priority order. TSID's Contact6d also brings
    what ours has not: its wrench as four 3D corner forces (12 variables per sole, not 6) and
    their friction pyramids and normal-force bounds as inequalities (mu 0.3, 0 .. 1e4 N,
    inactive here).
    """
    import pinocchio as pin
    import tsid

    if not hasattr(tsid, "RobotWrapper"):  # the 1.7.1 wheel nests its package one level down
        from tsid import tsid_pywrap as tsid

    path = kinematic_urdf(problem.urdf)
    try:
        robot = tsid.RobotWrapper(path, [], pin.JointModelFreeFlyer(), False)
    finally:
        os.unlink(path)
    model = robot.model()
    if model.nq != problem.q[0].size:
        raise RuntimeError(f"TSID's model has nq = {model.nq}, the problem {problem.q[0].size}")
    formulation = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    formulation.computeProblemData(0.0, problem.q[0], problem.v[0])
    data = formulation.data()
    w = problem.weights
    kp, kd = problem.kp, problem.kd
    fwd, back, left, right = TALOS_SOLE
    corners = np.array(
        [[-back, -back, fwd, fwd], [-right, left, -right, left], [0.0, 0.0, 0.0, 0.0]]
    )
    keep: list = [robot]  # TSID's objects hold C++ references to each other
    for name, frame in zip(("left_foot", "right_foot"), problem.feet, strict=True):
        contact = tsid.Contact6d(
            name, robot, frame, corners, np.array([0.0, 0.0, 1.0]), 0.3, 0.0, 1e4
        )
        contact.setKp(np.zeros(6))
        contact.setKd(np.zeros(6))
        contact.setReference(robot.framePosition(data, model.getFrameId(frame)))
        contact.setForceReference(problem.force_reference)
        contact.setRegularizationTaskWeightVector(np.ones(6))
        formulation.addRigidContact(contact, w["forces"], 1.0, 0)
        keep.append(contact)
    com = tsid.TaskComEquality("com", robot)
    com.setKp(kp * np.ones(3))
    com.setKd(kd * np.ones(3))
    com_ref = tsid.TrajectoryEuclidianConstant("com", problem.com_target)
    com.setReference(com_ref.computeNext())
    formulation.addMotionTask(com, w["com"], 1, 0.0)
    keep += [com, com_ref]
    for name, frame, T in zip(
        ("left_hand", "right_hand"), problem.hands, problem.hand_targets, strict=True
    ):
        task = tsid.TaskSE3Equality(name, robot, frame)
        task.setKp(kp * np.ones(6))
        task.setKd(kd * np.ones(6))
        traj = tsid.TrajectorySE3Constant(name, pin.SE3(T[:3, :3], T[:3, 3]))
        task.setReference(traj.computeNext())
        formulation.addMotionTask(task, w[name], 1, 0.0)
        keep += [task, traj]
    na = model.nv - 6
    posture = tsid.TaskJointPosture("posture", robot)
    posture.setKp(kp * np.ones(na))
    posture.setKd(kd * np.ones(na))
    posture_ref = tsid.TrajectoryEuclidianConstant("posture", problem.q_posture[7:])
    posture.setReference(posture_ref.computeNext())
    formulation.addMotionTask(posture, w["posture"], 1, 0.0)
    keep += [posture, posture_ref]
    solver = tsid.SolverHQuadProgFast("qp")
    solver.resize(formulation.nVar, formulation.nEq, formulation.nIn)
    state = {"k": 0}

    def cycle(_keep: list = keep) -> None:
        k = state["k"] = 1 - state["k"]
        hqp = formulation.computeProblemData(0.0, problem.q[k], problem.v[k])
        sol = solver.solve(hqp)
        if sol.status != 0:
            raise RuntimeError(f"TSID's QP failed (status {sol.status})")
        formulation.getActuatorForces(sol)

    def compute() -> None:
        k = state["k"] = 1 - state["k"]
        formulation.computeProblemData(0.0, problem.q[k], problem.v[k])

    # The parts at the first state: the solve of its HQP data, the torques of its solution.
    hqp0 = formulation.computeProblemData(0.0, problem.q[0], problem.v[0])
    sol0 = solver.solve(hqp0)
    if sol0.status != 0:  # fails here, not in the timing, if TSID cannot solve the problem
        raise RuntimeError(f"TSID's QP failed (status {sol0.status})")
    tau0 = formulation.getActuatorForces(sol0)
    corner_forces = [formulation.getContactForce(n, sol0) for n in ("left_foot", "right_foot")]
    wrenches = [keep[1 + i].getForceGeneratorMatrix @ f for i, f in enumerate(corner_forces)]
    # Whether the contacts' inequalities bind: the corners' normal forces and friction ratios.
    corners3 = np.concatenate(corner_forces).reshape(-1, 3)
    friction = np.hypot(corners3[:, 0], corners3[:, 1]) / np.maximum(corners3[:, 2], 1e-12)

    def solve() -> None:
        solver.solve(hqp0)

    def torque() -> None:
        formulation.getActuatorForces(sol0)

    cases = {"tsid_cycle": cycle, "tsid_compute": compute, "tsid_solve": solve}
    cases["tsid_torque"] = torque
    info = {
        "tsid": version("tsid"),
        "solver": "SolverHQuadProgFast (eiquadprog)",
        "measured": "InverseDynamicsFormulationAccForce; level 0: dynamics + 2 Contact6d "
        "(Kp = Kd = 0); level 1 (weighted): TaskComEquality, 2 TaskSE3Equality, "
        "TaskJointPosture, force regularisation (weights "
        + "/".join(f"{w[k]:g}" for k in ("com", "left_hand", "right_hand", "posture", "forces"))
        + "); per cycle computeProblemData + SolverHQuadProgFast.solve + getActuatorForces",
        "variables": int(formulation.nVar),
        "equalities": int(formulation.nEq),
        "inequalities": int(formulation.nIn),
        "tau": [float(t) for t in tau0],
        "forces": [float(f) for wr in wrenches for f in wr],
        "min_corner_normal_force": float(corners3[:, 2].min()),
        "max_corner_friction_ratio": float(friction.max()),
    }
    return cases, info


PEERS = {"tsid": tsid_cycle, "placo": placo_cycle}
DYNAMICS_PEERS = {"tsid": tsid_dynamics}


def run_dynamics(args: argparse.Namespace) -> dict:
    """The torque-level cases: the Pinocchio floor, and the peer's cycle and its parts."""
    problem = DynamicsProblem(args.dynamics)
    cases, info = dynamics_floor(problem)
    if args.peer != "none":
        if args.peer not in DYNAMICS_PEERS:
            raise SystemExit(f"--dynamics: no torque-level case for {args.peer}")
        peer_cases, peer_info = DYNAMICS_PEERS[args.peer](problem)
        cases.update(peer_cases)
        info.update(peer_info)
    budget = (2, 2, 3) if args.quick else (100, 10, 200)
    return {
        "schema": 1,
        "quick": args.quick,
        "python": sys.version.split()[0],
        "peer": args.peer,
        "info": info,
        "cycle": measure(cases, *budget),
    }


def write_result(result: dict, out: Path | None) -> None:
    """The JSON of a benchmark: to ``out`` (its folder made), else to stdout."""
    text = json.dumps(result, indent=1)
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text + "\n")
    else:
        print(text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--peer", choices=["none", *PEERS], default="none")
    parser.add_argument("--problem", type=Path, help="the velocity-level problem (bench_python)")
    parser.add_argument(
        "--dynamics", type=Path, help="instead, the torque-level problem (bench_dynamics.cpp)"
    )
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, help="JSON here (default: stdout)")
    args = parser.parse_args(argv)
    if args.dynamics:
        write_result(run_dynamics(args), args.out)
        return 0
    if args.problem is None:
        parser.error("--problem or --dynamics is required")

    problem = Problem(args.problem)
    base_run, base_reset, info = baseline_cycle(problem)
    cases = {"baseline": base_run}
    resets = [base_reset]
    if args.peer != "none":
        peer_cases, reset, peer_info = PEERS[args.peer](problem)
        cases.update(peer_cases)
        resets.append(reset)
        info.update(peer_info)
    budget = (2, 2, 3) if args.quick else (50, 10, 200)
    result = {
        "schema": 1,
        "quick": args.quick,
        "python": sys.version.split()[0],
        "peer": args.peer,
        "info": info,
        "cycle": measure(cases, *budget, before_round=lambda: [r() for r in resets]),
    }
    write_result(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
