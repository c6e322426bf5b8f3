"""TALOS's self-collision avoidance: smoothstack's CollisionTask, mink and pink on one scene.

The TALOS counterpart of ``bench_collision_peers.py`` (the UR5 and the table; its helpers are
imported: the timed runs, the measures, the MuJoCo model, the table). The scene: TALOS
(example-robot-data's ``talos_reduced.urdf`` and ``talos.srdf``, free flyer, 38 DOF) from
half_sitting, the waist (``base_link``) held, the two grippers (``gripper_{right,left}_base_link``)
sent across each other in front of the torso, their orientation held: each one's target
``FORWARD`` m forward, ``UP`` m up and ``CROSS`` m past the midline on the other hand's side
(the right gripper's at y = +0.15 m, the left's at -0.15 m; out of reach), reached along a
cosine ramp over ``RAMP`` = 1 s (zero speed at both ends: no step of the targets at t = 0),
tracked with gain 2 1/s. Without the collision rows the arms pass through each other and the
elbows through the torso. Damping 1e-2 (bench_inequalities.py's), the posture below, no joint
limits (as bench_collision_peers.py: the changes of qdot are the collision rows' only; how far
the wrists go past their limits is reported), for ``--seconds`` (2 s) at 250 and 500 Hz,
integrating q <- q (+) qdot dt.

The pairs, the same for all: TALOS's self pairs (its URDF's collision geometry, 52 convex hulls
and primitives, minus the SRDF's disabled pairs: 887, smoothstack's ``CollisionModel``) less the
4 on a parent and a child joint, which mink drops (the grippers' motor_double with
inner_single and fingertip_3, 1.0 cm apart at q0): 883 pairs, the whole robot (not only the
arms: the full set's distance pass costs each at most ~0.5 ms, ``info.full_set_us``). Safety
distance d_s = 1 cm, influence/detection distance d_i = 5 cm (bench_inequalities.py's).

* ``smoothstack``: a ``CollisionTask`` (``pairs="self"``, gain 0.5 m/s, capacity 64: more than
  the pairs ever in reach, reported; beyond it the task keeps the closest pairs) on a
  ``CollisionModel`` whose SRDF also disables the 4 pairs, then the waist's ``FrameTask``, the
  right hand's, the left hand's (bench_inequalities.py's order), the ``PostureTask`` (gain
  1), each its own strict level; one ``Stack.step_integrate`` per cycle (targets set first).
  Its bound: the linear damper ``ḋ >= -0.5 (d - d_s)/(d_i - d_s)`` reshaped to -inf at d_i.
* ``mink``: ``CollisionAvoidanceLimit`` on the MuJoCo model of ``mjcf_from_robot`` with the
  URDF's collision geometries as geoms (meshes, collided by MuJoCo as their convex hulls, the
  wrists' cylinders, the camera's box), the pairs given one by one, ``gain = 12.5 dt^2`` (the
  linear damper of slope 12.5 1/s, as bench_collision_peers.py explains), d_s, d_i; the
  waist's frame task as an equality constraint (``constraints``), the hands' frame tasks
  (cost 1 each, gain 2 dt) and a posture task (cost ``POSTURE_COST``, gain dt) in one cost.
  ``mink_default_gain``: its default gain 0.85 (a bound that holds only within a step of d_s).
* ``pink``: ``SelfCollisionBarrier`` on a Pinocchio GeometryModel of the same convex hulls and
  pairs, gain 12.5 1/s, ``d_min = d_s``, ``safe_displacement_gain=0``, its rows those of the
  64 closest pairs (``n_collision_pairs``, pink's counterpart of the capacity); no detection
  distance (its rows are always in the QP: "entry" is n/a); the same constraint and cost.

Measured as in bench_collision_peers.py (interleaved timed runs, gc frozen; from the first
run, afterwards and the same way for all, every pair's distance by Pinocchio + coal on the
convex hulls): the cycle time (median, p99, worst), the smallest distance, the hands' final
position error (the worse of the two), the largest per-step ``|Δqdot|_inf`` in the approach,
around a pair entering d_i, pressed, and the ratios 500 / 250 Hz (about 0.5 for a law
continuous in time, about 1 for a jump). The pressed phase starts when a pair the motion
brings in (one farther than d_i at q0) comes within 5 mm of d_s: the shoulder pairs
(torso_2 - arm_2, 1.4 cm at q0) are in reach from the start and left out of that test.
A second table: the same maxima without the steps where a held pair's witness point jumps
``SWITCH`` = 3 mm or more (two hulls' closest features switch, the row's Jacobian jumps: a
jump of the geometry, not of the control law), those steps apart.

Usage: ``python benchmarks/bench_collision_talos_peers.py [--quick] [--out PATH] [--seconds S]``
(``--quick``: 0.6 s, one timed run). A peer that is not installed (or whose model does not
build) is reported as skipped, with the reason.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import datetime  # noqa: E402
import io  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import xml.etree.ElementTree as ET  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_collision_peers as peers  # noqa: E402
from bench_collision_peers import RATES, Controller, mujoco_model, qp_solver  # noqa: E402

SECONDS = 2.0
QUICK_SECONDS = 0.6  # --quick: the shoulders near d_s, the hands not yet met
DAMPING = 1e-2
REACH_GAIN = 2.0  # 1/s
FORWARD, UP, CROSS = 0.3, 0.2, 0.15  # m: each hand's target, from its start; y past the midline
SAFETY, INFLUENCE, GAIN = 0.01, 0.05, 0.5  # m, m, m/s (bench_inequalities.py's)
SLOPE = GAIN / (INFLUENCE - SAFETY)  # 1/s: the linear damper's rate, mink's and pink's gain
CAPACITY = 64
POSTURE_GAIN = 1.0  # 1/s
POSTURE_COST = 1e-3  # the peers' posture weight (the hands': 1)
WAIST = "base_link"
HANDS = {"right_hand": "gripper_right_base_link", "left_hand": "gripper_left_base_link"}
SWITCH = 0.003  # m: a witness point moving this much in one step has switched features
RAMP = 1.0  # s: the targets move from the hands' start to their final place over this
CONTROLLERS = ("smoothstack", "mink", "mink_default_gain", "pink")


# ----------------------------------------------------------------------------- scene


@dataclass
class Scene:
    robot: object  # smoothstack.Robot
    q0: np.ndarray
    start: dict  # hand -> pin.SE3 at q0
    target: dict  # hand -> pin.SE3
    waist: object  # pin.SE3, the waist at q0
    geometry: object  # pin.GeometryModel: the convex hulls and primitives, the pairs
    pairs: list[tuple[str, str]]  # geometry names, the GeometryModel's order
    link_geometries: list[str]  # the geometries in a pair (mujoco_model's)
    srdf: str  # TALOS's SRDF, the pairs out of the subset disabled too (smoothstack's)
    full_pairs: int  # smoothstack's pairs on the whole robot
    _last: tuple | None = None  # the last distances computed (qs, d)
    switches: np.ndarray | None = None

    def distances(self, qs: np.ndarray) -> np.ndarray:
        """Each pair's distance (steps, pairs) [m], Pinocchio + coal; the last call's kept,
        with ``switches`` (steps - 1,): the largest move of a witness point [m] from one
        step to the next among the pairs held (within PRESSED of d_s at both)."""
        import pinocchio as pin

        if self._last is not None and self._last[0] is qs:
            return self._last[1]
        model = self.robot.model
        data, gdata = model.createData(), pin.GeometryData(self.geometry)
        out = np.empty((len(qs), len(self.geometry.collisionPairs)))
        switches = np.zeros(max(len(qs) - 1, 0))
        before: dict[int, np.ndarray] = {}
        for k, q in enumerate(qs):
            pin.updateGeometryPlacements(model, data, self.geometry, gdata, q)
            pin.computeDistances(self.geometry, gdata)
            results = gdata.distanceResults
            out[k] = [r.min_distance for r in results]
            held = {}
            for i in np.flatnonzero(out[k] < SAFETY + peers.PRESSED):
                r = results[int(i)]
                held[int(i)] = np.r_[r.getNearestPoint1(), r.getNearestPoint2()]
                if int(i) in before:
                    move = np.abs(held[int(i)] - before[int(i)]).reshape(2, 3)
                    switches[k - 1] = max(
                        switches[k - 1], float(np.linalg.norm(move, axis=1).max())
                    )
            before = held
        self._last, self.switches = (qs, out), switches
        return out

    def targets(self, dt: float) -> list[dict]:
        """Cycle k's targets (hand -> pin.SE3), k up to the ramp's end (then the last): from
        the start to the final targets along a cosine ramp over RAMP s (zero speed at both
        ends), the orientation held."""
        import pinocchio as pin

        out = []
        for k in range(round(RAMP / dt)):
            s = 0.5 * (1.0 - np.cos(np.pi * (k + 1) * dt / RAMP))
            out.append(
                {
                    h: pin.SE3(M.rotation, (1 - s) * M.translation + s * self.target[h].translation)
                    for h, M in self.start.items()
                }
            )
        return out

    def tool_error(self, q: np.ndarray) -> float:
        """The worse hand's position error to its target [m]."""
        return max(self.hand_errors(q).values())

    def hand_errors(self, q: np.ndarray) -> dict:
        import pinocchio as pin

        model = self.robot.model
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        return {
            h: float(np.linalg.norm(data.oMf[model.getFrameId(f)].translation - t.translation))
            for (h, f), t in zip(HANDS.items(), self.target.values(), strict=True)
        }


def make_scene() -> Scene:
    import coal
    import pinocchio as pin

    import smoothstack

    robot = smoothstack.Robot.from_example("talos")
    q0 = robot.q0.copy()
    robot.update(q0)
    start = {h: robot.frame_placement(f) for h, f in HANDS.items()}
    target = {}
    for h, side in (("right_hand", 1.0), ("left_hand", -1.0)):
        p = start[h].translation + [FORWARD, 0.0, UP]
        p[1] = side * CROSS  # the other side of the midline
        target[h] = pin.SE3(start[h].rotation, p)
    model = robot.model
    full = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    objects = {go.name: go for go in full.geometryObjects}
    link = {n: model.frames[go.parentFrame].name for n, go in objects.items()}
    every = smoothstack.CollisionModel(
        robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs
    )

    def related(a: str, b: str) -> bool:  # on one joint, or a parent and child joint
        ja, jb = objects[a].parentJoint, objects[b].parentJoint
        return ja == jb or model.parents[ja] == jb or model.parents[jb] == ja

    pairs = [(a, b) for a, b in every.pairs if not related(a, b)]
    # smoothstack's set: the SRDF, the pairs left out (by their links) disabled too.
    srdf = ET.parse(robot.srdf_path).getroot()
    kept = {frozenset((link[a], link[b])) for a, b in pairs}
    for a, b in every.pairs:
        if frozenset((link[a], link[b])) not in kept:
            ET.SubElement(srdf, "disable_collisions", link1=link[a], link2=link[b])
    names = sorted({g for pair in pairs for g in pair}, key=list(objects).index)
    geometry = pin.GeometryModel()
    for n in names:
        go = objects[n]
        g = go.geometry
        if isinstance(g, coal.BVHModelBase):  # a mesh: its convex hull, as smoothstack's
            g.buildConvexHull(False, "Qt")
            go.geometry = g.convex
        geometry.addGeometryObject(go)
    for a, b in pairs:
        geometry.addCollisionPair(
            pin.CollisionPair(geometry.getGeometryId(a), geometry.getGeometryId(b))
        )
    return Scene(
        robot,
        q0,
        start,
        target,
        robot.frame_placement(WAIST),
        geometry,
        pairs,
        names,
        ET.tostring(srdf, encoding="unicode"),
        len(every.pairs),
    )


# ----------------------------------------------------------------------------- controllers


def smoothstack_controller(scene: Scene, dt: float) -> Controller:
    import smoothstack
    from smoothstack.tasks import FrameTask, PostureTask

    robot = smoothstack.Robot.from_example("talos")  # its own (the stack updates it)
    robot.update(scene.q0)
    model = smoothstack.CollisionModel(robot, robot.urdf_path, scene.srdf, robot.package_dirs)
    if {frozenset(p) for p in model.pairs} != {frozenset(p) for p in scene.pairs}:
        raise RuntimeError("smoothstack's CollisionModel does not watch the scene's pairs")
    avoid = smoothstack.CollisionTask(
        "self", robot, model, CAPACITY, SAFETY, INFLUENCE, GAIN, pairs="self"
    )
    stack = smoothstack.Stack(robot.nv, damping=DAMPING, joint_limits=False)
    stack.push(avoid, 0.0)
    stack.push(FrameTask("waist", robot, WAIST, target=scene.waist), 0.0)
    plan = scene.targets(dt)
    hands = {
        h: FrameTask(h, robot, f, target=plan[0][h], gain=REACH_GAIN) for h, f in HANDS.items()
    }
    for task in hands.values():
        stack.push(task, 0.0)
    stack.push(PostureTask("posture", robot, gain=POSTURE_GAIN), 0.0)
    state = {"q": scene.q0.copy(), "k": 0}

    def step() -> tuple[np.ndarray, np.ndarray]:
        q, targets = state["q"], plan[min(state["k"], len(plan) - 1)]
        for h, task in hands.items():
            task.target = targets[h]
        state["k"] += 1
        qdot, state["q"] = stack.step_integrate(dt, q, robot)
        IN_REACH[dt] = max(IN_REACH.get(dt, 0), avoid.pairs_in_reach)
        return q, qdot

    def reset() -> None:
        state["q"], state["k"] = scene.q0.copy(), 0

    return Controller(step, reset)


IN_REACH: dict[float, int] = {}  # the most pairs in reach of smoothstack's task, by period


def mujoco_maps(mj_model, scene: Scene):
    """Pinocchio's q to MuJoCo's qpos, and MuJoCo's (qpos, qvel) to Pinocchio's (q, v)."""
    import mujoco
    import pinocchio as pin

    robot = scene.robot
    names = list(robot.joint_names)
    ids = [mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    qi = np.array([int(mj_model.jnt_qposadr[j]) for j in ids])  # MuJoCo index of each
    vi = np.array([int(mj_model.jnt_dofadr[j]) for j in ids])
    pq = np.array([robot.joint_q_index(n) for n in names])  # Pinocchio index of each
    pv = np.array(robot.v_indices)
    root = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, "root_joint")
    rq, rv = int(mj_model.jnt_qposadr[root]), int(mj_model.jnt_dofadr[root])

    def to_mj(q: np.ndarray) -> np.ndarray:
        out = np.zeros(mj_model.nq)
        out[qi] = q[pq]
        out[rq : rq + 3] = q[:3]
        out[rq + 3 : rq + 7] = q[[6, 3, 4, 5]]  # (x, y, z, w) -> (w, x, y, z)
        return out

    def from_mj(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, v = scene.q0.copy(), np.zeros(robot.nv)
        q[pq], v[pv] = qpos[qi], qvel[vi]
        q[:3], q[3:7] = qpos[rq : rq + 3], qpos[[rq + 4, rq + 5, rq + 6, rq + 3]]
        # MuJoCo's free joint: linear velocity in the world, angular in the body; Pinocchio's
        # free flyer: both in the body.
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        v[:3], v[3:6] = R.T @ qvel[rv : rv + 3], qvel[rv + 3 : rv + 6]
        return q, v

    return to_mj, from_mj


def _set_hand_targets(hands: dict, plan: list[dict], state: dict) -> None:
    """A peer's hand tasks to this step's targets (the plan's last past its end); next step."""
    targets = plan[min(state["k"], len(plan) - 1)]
    for h, task in hands.items():
        task.set_target(targets[h])
    state["k"] += 1


def mink_controller(scene: Scene, dt: float, gain: float | None = None) -> Controller:
    """mink; ``gain`` None: ``SLOPE dt^2``, its bound then the others' linear damper."""
    import mink

    mj_model = mujoco_model(scene, sites=tuple(HANDS.values()), table=False)
    to_mj, from_mj = mujoco_maps(mj_model, scene)
    conf = mink.Configuration(mj_model, to_mj(scene.q0))
    waist = mink.FrameTask(WAIST, "body", position_cost=1.0, orientation_cost=1.0, gain=1.0)
    waist.set_target(mink.SE3.from_matrix(scene.waist.homogeneous))
    plan = [
        {h: mink.SE3.from_matrix(M.homogeneous) for h, M in targets.items()}
        for targets in scene.targets(dt)
    ]
    hands = {
        h: mink.FrameTask(
            f, "site", position_cost=1.0, orientation_cost=1.0, gain=min(1.0, REACH_GAIN * dt)
        )
        for h, f in HANDS.items()
    }
    tasks = list(hands.values())
    posture = mink.PostureTask(mj_model, cost=POSTURE_COST, gain=min(1.0, POSTURE_GAIN * dt))
    posture.set_target(to_mj(scene.q0))
    tasks.append(posture)
    avoid = mink.CollisionAvoidanceLimit(
        mj_model,
        [([a], [b]) for a, b in scene.pairs],
        gain=SLOPE * dt**2 if gain is None else gain,
        minimum_distance_from_collisions=SAFETY,
        collision_detection_distance=INFLUENCE,
    )
    if len(avoid.geom_id_pairs) != len(scene.pairs):
        raise RuntimeError(f"mink keeps {len(avoid.geom_id_pairs)} of {len(scene.pairs)} pairs")
    solver = qp_solver()

    state = {"k": 0}

    def step() -> tuple[np.ndarray, np.ndarray]:
        qpos = conf.q.copy()
        _set_hand_targets(hands, plan, state)
        v = mink.solve_ik(
            conf, tasks, dt, solver=solver, damping=DAMPING, limits=[avoid], constraints=[waist]
        )
        conf.integrate_inplace(v, dt)
        return from_mj(qpos, v)

    def reset() -> None:
        conf.update(to_mj(scene.q0))
        state["k"] = 0

    return Controller(step, reset)


def pink_controller(scene: Scene, dt: float) -> Controller:
    import pink
    from pink.barriers import SelfCollisionBarrier

    conf = peers.pink_configuration(scene)
    waist = pink.tasks.FrameTask(WAIST, position_cost=1.0, orientation_cost=1.0, gain=1.0)
    waist.set_target(scene.waist)
    plan = scene.targets(dt)
    hands = {
        h: pink.tasks.FrameTask(
            f, position_cost=1.0, orientation_cost=1.0, gain=min(1.0, REACH_GAIN * dt)
        )
        for h, f in HANDS.items()
    }
    tasks = list(hands.values())
    posture = pink.tasks.PostureTask(cost=POSTURE_COST, gain=min(1.0, POSTURE_GAIN * dt))
    posture.set_target(scene.q0)
    tasks.append(posture)
    barrier = SelfCollisionBarrier(
        n_collision_pairs=min(CAPACITY, len(scene.pairs)),
        gain=SLOPE,
        safe_displacement_gain=0.0,
        d_min=SAFETY,
    )
    solver = qp_solver()

    state = {"k": 0}

    def step() -> tuple[np.ndarray, np.ndarray]:
        q = conf.q.copy()
        _set_hand_targets(hands, plan, state)
        v = pink.solve_ik(
            conf,
            tasks,
            dt,
            solver=solver,
            damping=DAMPING,
            barriers=[barrier],
            limits=[],
            constraints=[waist],
            safety_break=False,
        )
        conf.integrate_inplace(v, dt)
        return q, v

    def reset() -> None:
        conf.update(scene.q0.copy())
        state["k"] = 0

    return Controller(step, reset)


MAKERS = {"smoothstack": smoothstack_controller, "mink": mink_controller}
MAKERS["mink_default_gain"] = lambda scene, dt: mink_controller(scene, dt, peers.MINK_DEFAULT_GAIN)
MAKERS["pink"] = pink_controller


# ----------------------------------------------------------------------------- measures


def _side(geometry: str) -> str | None:
    """'left' or 'right' for an arm's geometry, else None."""
    for side in ("left", "right"):
        if geometry.startswith((f"arm_{side}", f"wrist_{side}", f"gripper_{side}")):
            return side
    return None


def quality(scene: Scene, qs: np.ndarray, qdots: np.ndarray, dt: float) -> dict:
    """bench_collision_peers.py's measures (the pressed phase: by the pairs out of reach at
    q0), and where the smallest distance is, the hands' errors, the joint limits' excess."""
    d = scene.distances(qs)
    watched = d[0] >= INFLUENCE
    row = peers.quality(scene, qs, qdots, dt, SAFETY, INFLUENCE, watched=watched)
    # The same without the changes where a held pair's witness point jumps (SWITCH or more
    # in a step: the closest features of two convex hulls switch, their row's Jacobian
    # jumps; bench_collision_peers.py's pressed phase, here in every phase).
    switch = scene.switches[: len(qdots) - 1] >= SWITCH  # as the changes of qdot
    clean = peers.quality(scene, qs, qdots, dt, SAFETY, INFLUENCE, watched, switch)
    for key in ("max_dqdot", "max_dqdot_approach", "max_dqdot_at_entry", "max_dqdot_pressed"):
        row[f"{key}_without_switches"] = clean[key]
    jumps = np.abs(np.diff(qdots, axis=0)).max(axis=1)
    jumps[0] = 0.0
    row["switches"] = int(np.count_nonzero(switch))
    row["max_dqdot_at_switches"] = float(jumps[switch].max()) if switch.any() else None
    row["largest_witness_jump_m"] = float(scene.switches.max())
    k, p = np.unravel_index(np.argmin(d), d.shape)
    row["smallest_pair"] = list(scene.pairs[p])
    arms = [
        i for i, (a, b) in enumerate(scene.pairs) if _side(a) and _side(b) and _side(a) != _side(b)
    ]
    row["smallest_distance_between_arms_m"] = float(d[:, arms].min())
    row["pairs_in_reach_max"] = int(np.max(np.sum(d < INFLUENCE, axis=1)))
    row["final_hand_errors_m"] = scene.hand_errors(qs[-1])
    model = scene.robot.model
    excess = np.maximum(model.lowerPositionLimit - qs, qs - model.upperPositionLimit)[:, 7:]
    row["joint_limit_excess_rad"] = float(max(0.0, excess.max()))
    return row


def full_set_cost(scene: Scene, calls: int = 20) -> dict:
    """The distance pass of each on TALOS's full pair set at q0 [us per call]: why the subset."""
    import coal
    import pinocchio as pin

    import smoothstack

    robot = scene.robot
    model = robot.model
    out = {}
    every = smoothstack.CollisionModel(
        robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs
    )
    robot.update(scene.q0)

    def timed(f) -> float:
        f()
        t0 = time.perf_counter_ns()
        for _ in range(calls):
            f()
        return (time.perf_counter_ns() - t0) * 1e-3 / calls

    out["smoothstack_compute_rows"] = timed(
        lambda: (every.compute(INFLUENCE), every.rows(SAFETY, INFLUENCE, GAIN))
    )
    full = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    ids = {go.name: i for i, go in enumerate(full.geometryObjects)}
    for go in full.geometryObjects:
        if isinstance(go.geometry, coal.BVHModelBase):
            go.geometry.buildConvexHull(False, "Qt")
            go.geometry = go.geometry.convex
    for a, b in every.pairs:
        full.addCollisionPair(pin.CollisionPair(ids[a], ids[b]))
    data, gdata = model.createData(), pin.GeometryData(full)

    def pink_pass() -> None:  # what pink.Configuration.update adds for its barrier
        pin.updateGeometryPlacements(model, data, full, gdata, scene.q0)
        pin.computeDistances(full, gdata)

    out["pink_compute_distances"] = timed(pink_pass)
    with contextlib.suppress(ImportError):
        import mink

        everything = Scene(**{**scene.__dict__, "link_geometries": list(ids)})
        mj_model = mujoco_model(everything, sites=(), table=False)
        limit = mink.CollisionAvoidanceLimit(
            mj_model,
            [([a], [b]) for a, b in every.pairs],
            gain=0.85,
            minimum_distance_from_collisions=SAFETY,
            collision_detection_distance=INFLUENCE,
        )
        conf = mink.Configuration(mj_model, mujoco_maps(mj_model, scene)[0](scene.q0))
        out["mink_pairs"] = len(limit.geom_id_pairs)
        out["mink_compute_qp_inequalities"] = timed(
            lambda: limit.compute_qp_inequalities(conf, 2e-3)
        )
    return out


def measure(seconds: float, rounds: int, skipped: dict) -> tuple[dict, dict]:
    scene = make_scene()
    results = peers.run_controllers(scene, MAKERS, CONTROLLERS, seconds, rounds, skipped, quality)
    for rate in RATES:
        row = results.get("smoothstack", {}).get(str(rate))
        if row is not None:
            row["task_pairs_in_reach_max"] = IN_REACH.get(1.0 / rate)
    for by_rate in results.values():
        lo, hi = (by_rate.get(str(r)) for r in RATES)
        if lo and hi:
            for key in ("approach", "at_entry", "pressed"):
                key = f"max_dqdot_{key}_without_switches"
                if lo[key] and hi[key] is not None:
                    by_rate[f"ratio_{key}"] = hi[key] / lo[key]
    d0 = scene.distances(scene.q0[None])[0]
    info = {
        "pairs": len(scene.pairs),
        "full_set_pairs": scene.full_pairs,
        "ramp_s": RAMP,
        "pairs_in_reach_at_q0": {
            f"{a} - {b}": float(x)
            for (a, b), x in zip(scene.pairs, d0, strict=True)
            if x < INFLUENCE
        },
        "hand_start_m": {h: M.translation.tolist() for h, M in scene.start.items()},
        "target_m": {h: M.translation.tolist() for h, M in scene.target.items()},
        "full_set_us": full_set_cost(scene),
    }
    return results, info


# ----------------------------------------------------------------------------- report


def report(result: dict) -> None:
    info = result["info"]
    print(
        f"TALOS's grippers sent across each other ({info['pairs']} of its {info['full_set_pairs']}"
        f" self pairs: those on a parent and child joint left out); d_s {SAFETY * 100:g} cm, "
        f"d_i {INFLUENCE * 100:g} cm, damper slope {SLOPE:g} 1/s; {info['seconds']:g} s, "
        f"{info['rounds']} timed runs ({info['date']})"
    )
    print(
        "max |dqdot|_inf per step [rad/s]: approach (before a pair the motion brings in is "
        f"within {peers.PRESSED * 1000:g} mm of d_s), at a pair's entry into d_i, pressed "
        "(after); ratio: its value at 500 Hz / at 250 Hz\n"
    )
    peers._table(result["runs"], info, CONTROLLERS, "hands err cm")
    print(
        f"\nThe same without the changes where a held pair's witness point jumps {SWITCH * 100:g}"
        " cm or more in a step (the convex hulls' closest features switch): those apart\n"
    )
    _switch_table(result["runs"], info)
    cost = info.get("full_set_us", {})
    if cost:
        cells = ", ".join(f"{k} {v:.0f}" for k, v in cost.items() if k != "mink_pairs")
        print(f"\nthe full set ({info['full_set_pairs']} pairs) at q0, us per call: {cells}")
    peers._print_versions(info)


def _switch_table(runs: dict, info: dict) -> None:
    cell = peers._cell
    head = (
        "| controller | Hz | approach | entry | pressed | ratio approach / entry / pressed "
        "| switches | at switches | largest witness jump cm | smallest between arms cm |"
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for name in CONTROLLERS:
        if name in info["skipped"]:
            print(f"| {name} | skipped: {info['skipped'][name]} |")
            continue
        by_rate = runs.get(name, {})
        for rate in RATES:
            row = by_rate.get(str(rate))
            if row is None:
                continue
            get = {k: row[f"max_dqdot_{k}_without_switches"] for k in ("approach", "pressed")}
            entry = (
                "n/a" if name == "pink" else cell(row["max_dqdot_at_entry_without_switches"], ".3f")
            )
            ratio = peers._ratios(name, by_rate, rate, "_without_switches")
            print(
                f"| {name} | {rate} | {cell(get['approach'], '.3f')} | {entry} | "
                f"{cell(get['pressed'], '.3f')} | {ratio} | {row['switches']} | "
                f"{cell(row['max_dqdot_at_switches'], '.3f')} | "
                f"{row['largest_witness_jump_m'] * 100:.1f} | "
                f"{row['smallest_distance_between_arms_m'] * 100:.2f} |"
            )


# ----------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short run (a smoke test)")
    parser.add_argument("--out", type=Path, help="write the JSON here (default: none)")
    parser.add_argument("--seconds", type=float, help=f"length of a run (default {SECONDS})")
    args = parser.parse_args(argv)
    seconds = args.seconds or (QUICK_SECONDS if args.quick else SECONDS)
    rounds = 1 if args.quick else 10
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    info: dict = {"date": now, "seconds": seconds, "rounds": rounds, "rates_hz": list(RATES)}
    info |= {"damping": DAMPING, "reach_gain": REACH_GAIN, "capacity": CAPACITY}
    info |= {"forward_up_cross_m": [FORWARD, UP, CROSS], "posture_cost": POSTURE_COST}
    info |= {"safety_m": SAFETY, "influence_m": INFLUENCE, "smoothstack_gain_m_s": GAIN}
    info |= {"damper_slope_1_s": SLOPE, "skipped": {}}
    # Peers print warnings (pink logs one per cycle with a joint past its limit: no joint
    # limits here); keep them out of the report.
    logging.disable(logging.WARNING)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            runs, scene_info = measure(seconds, rounds, info["skipped"])
    finally:
        logging.disable(logging.NOTSET)
    info |= scene_info
    return peers.finish(info, runs, args.quick, args.out, report)


if __name__ == "__main__":
    raise SystemExit(main())
