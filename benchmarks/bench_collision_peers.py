"""Collision avoidance against a table: smoothstack's CollisionTask, mink and pink on one scene.

The scene (``scenarios/ur5_table.yaml``'s): a UR5 (example-robot-data), its joints at
shoulder_lift -90, elbow 90, wrist_1 -90, wrist_2 -90 deg, a table (a box 0.8 x 0.8 x 0.1 m
centred at (0.49, 0.11, 0.18) m, its top 0.2 m under the tool) watched against the
geometries of the forearm and the three wrist links. The tool (``tool0``) is sent 0.5 m
down, through the table, its orientation held: one 6-D frame task (log6 error; pink's and
mink's frame tasks are log6 too), damping 5e-2, no posture, no joint limits (the UR5's ±2π
are not reached), for ``--seconds`` (2 s). Two reach gains (``REACH_GAINS``): 2 1/s, the
scenario's (the arm reaches d_i slower than 0.6 m/s), and 5 1/s (faster: a linear damper's
row then enters active).

The controllers, with the same safety distance d_s = 2 cm and influence/detection
distance d_i = 10 cm:

* ``smoothstack``: a ``CollisionTask`` (capacity 8, ``pairs="obstacles"``, gain 0.6 m/s)
  above the ``FrameTask``; one ``Stack.step_integrate`` per cycle (kinematics, distances,
  the two strict levels, integration). Its bound: the linear damper
  ``ḋ >= -0.6 (d - d_s)/(d_i - d_s)`` reshaped to -inf at d_i (a row enters inactive).
* ``mink``: ``CollisionAvoidanceLimit`` on the MuJoCo model of ``mjcf_from_robot`` (bodies
  from the Pinocchio model) with the URDF's collision meshes added as mesh geoms (MuJoCo
  collides a mesh as its convex hull) and the table as a box geom, its
  ``minimum_distance_from_collisions = d_s``, ``collision_detection_distance = d_i``. Its
  row (mink 1.3) is ``-n^T J Δq <= gain (d - d_s)/dt`` with Δq = qdot dt, i.e.
  ``ḋ >= -(gain/dt^2)(d - d_s)``; with ``gain = 7.5 dt^2`` it is smoothstack's linear
  damper, 0 at d_s and -0.6 m/s at d_i (slope 7.5 1/s), at every rate. A pair's row appears
  when it comes within d_i. Per cycle ``solve_ik`` (with the distances) and
  ``integrate_inplace`` (kinematics).
* ``mink_default_gain``: the same with mink's default gain 0.85 (per step, as its docstring
  puts it): ``ḋ >= -(0.85/dt^2)(d - d_s)``, a bound that holds only within a step of d_s.
* ``pink``: ``SelfCollisionBarrier`` on a Pinocchio GeometryModel of the same meshes as
  convex hulls (coal's qhull, as smoothstack's ``CollisionModel``) plus the table, a
  geometry on the universe joint, and the table-link pairs as its collision pairs; ``d_min
  = d_s``, gain 7.5 1/s (the same linear damper ``ḋ >= -7.5 (d - d_s)``), its
  ``safe_displacement_gain`` 0 (its default 1 adds the cost |Δq|^2 / |J|_F^2 of the barrier's
  Jacobian J, here a damping of 0.6-0.8, 12-16 times the others'). pink has no detection
  distance: every pair's row is in every QP. Per cycle ``solve_ik`` and ``integrate_inplace``
  (kinematics and distances of every pair).

pink and mink solve with daqp when qpsolvers has it (else its first solver). Each is run at
two rates (``RATES``: 250 and 500 Hz), the same duration, integrating q <- q (+) qdot dt.
Measured per controller and rate:

* the time of each control cycle (median, p99, worst), over ``rounds`` runs of the whole
  trajectory from the start, the controllers interleaved run by run (the garbage collected
  and the heap frozen before each run, so that no full collection lands in a cycle);
* from the first run (all are the same), afterwards and the same way for all: the
  distance between the arm and the table at every recorded configuration (Pinocchio +
  coal's ``computeDistances`` on the convex hulls and the box, the geometry pink uses);
  its smallest value; the tool's final position error to its target;
* the largest per-step ``|Δqdot|_inf`` (from the second step to the third on: the first
  change is kept apart, ``first_step_dqdot``) in the approach (until the arm first comes
  within ``PRESSED`` = 5 mm of d_s), over the steps around a pair entering d_i (the step
  before, the step the row appears, the step after; by the measured distances), and once
  pressed on the table (after); and the ratio of each at 500 Hz to 250 Hz: about 0.5 for a
  law continuous in time, about 1 for a jump.

Usage: ``python benchmarks/bench_collision_peers.py [--quick] [--out PATH] [--seconds S]``.
A peer that is not installed (or whose model does not build) is reported as skipped, with
the reason.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import datetime  # noqa: E402
import gc  # noqa: E402
import io  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import xml.etree.ElementTree as ET  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from importlib.metadata import version  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_peers import stats, write_result  # noqa: E402

RATES = (250, 500)  # Hz
SECONDS = 2.0
DAMPING = 5e-2
REACH_GAINS = (2.0, 5.0)  # 1/s: the scenario's, and an approach faster than 0.6 m/s at d_i
DROP = 0.5  # m, the tool's target under its start
SAFETY, INFLUENCE, GAIN = 0.02, 0.10, 0.6  # m, m, m/s (smoothstack's gain: speed at d_i)
SLOPE = GAIN / (INFLUENCE - SAFETY)  # 1/s: the linear damper's rate, mink's and pink's gain
CAPACITY = 8
PRESSED = 0.005  # m: within this of d_s, the arm is held on the table
INITIAL_DEG = {"shoulder_lift_joint": -90, "elbow_joint": 90}
INITIAL_DEG |= {"wrist_1_joint": -90, "wrist_2_joint": -90}
TABLE_SIZE = (0.8, 0.8, 0.1)  # m
TABLE_POSITION = (0.49, 0.11, 0.18)  # m, world
LINKS = ("forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link")
TOOL = "tool0"
CONTROLLERS = ("smoothstack", "mink", "mink_default_gain", "pink")
MINK_DEFAULT_GAIN = 0.85  # CollisionAvoidanceLimit's default


# ----------------------------------------------------------------------------- scene


@dataclass
class Scene:
    robot: object  # smoothstack.Robot
    q0: np.ndarray
    start: object  # pin.SE3, the tool at q0
    target: object  # pin.SE3
    geometry: object  # pin.GeometryModel: the links' convex hulls, the table, their pairs
    link_geometries: list[str]
    reach_gain: float = REACH_GAINS[0]  # 1/s

    def distances(self, qs: np.ndarray) -> np.ndarray:
        """Each table-link pair's distance (steps, pairs) [m], Pinocchio + coal."""
        import pinocchio as pin

        model = self.robot.model
        data, gdata = model.createData(), pin.GeometryData(self.geometry)
        out = np.empty((len(qs), len(self.geometry.collisionPairs)))
        for k, q in enumerate(qs):
            pin.updateGeometryPlacements(model, data, self.geometry, gdata, q)
            pin.computeDistances(self.geometry, gdata)
            out[k] = [r.min_distance for r in gdata.distanceResults]
        return out

    def tool_error(self, q: np.ndarray) -> float:
        """The tool's position error to its target [m]."""
        import pinocchio as pin

        model = self.robot.model
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        p = data.oMf[model.getFrameId(TOOL)].translation
        return float(np.linalg.norm(p - self.target.translation))


def table_placement():
    import pinocchio as pin

    return pin.SE3(np.eye(3), np.array(TABLE_POSITION))


def make_scene(reach_gain: float) -> Scene:
    import coal
    import pinocchio as pin

    import smoothstack

    robot = smoothstack.Robot.from_example("ur5")
    q0 = robot.configuration_from({n: np.deg2rad(v) for n, v in INITIAL_DEG.items()})
    robot.update(q0)
    start = robot.frame_placement(TOOL)
    target = pin.SE3(start.rotation, start.translation - [0.0, 0.0, DROP])
    model = robot.model
    full = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    geometry = pin.GeometryModel()
    names = []
    for go in full.geometryObjects:
        if model.frames[go.parentFrame].name not in LINKS:
            continue
        g = go.geometry
        if isinstance(g, coal.BVHModelBase):  # a mesh: its convex hull, as smoothstack's
            g.buildConvexHull(False, "Qt")
            go.geometry = g.convex
        geometry.addGeometryObject(go)
        names.append(go.name)
    table = pin.GeometryObject("table", 0, 0, table_placement(), coal.Box(*TABLE_SIZE))
    tid = geometry.addGeometryObject(table)
    for i in range(len(names)):
        geometry.addCollisionPair(pin.CollisionPair(i, tid))
    return Scene(robot, q0, start, target, geometry, names, reach_gain)


# ----------------------------------------------------------------------------- controllers
# Each: ``step() -> (q before the step, qdot)`` in Pinocchio's order and ``reset()``, at
# one period dt. The same objects are timed and measured.


@dataclass
class Controller:
    step: Callable[[], tuple[np.ndarray, np.ndarray]]
    reset: Callable[[], None]


def qp_solver() -> str:
    import qpsolvers

    names = qpsolvers.available_solvers
    return "daqp" if "daqp" in names else names[0]


def smoothstack_controller(scene: Scene, dt: float) -> Controller:
    import smoothstack
    from smoothstack.tasks import FrameTask

    robot = smoothstack.Robot.from_example("ur5")  # its own (the stack updates it)
    model = smoothstack.CollisionModel(
        robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs
    )
    model.add_box("table", list(TABLE_SIZE), table_placement().homogeneous, list(LINKS))
    avoid = smoothstack.CollisionTask(
        "table", robot, model, CAPACITY, SAFETY, INFLUENCE, GAIN, pairs="obstacles"
    )
    reach = FrameTask("reach", robot, TOOL, target=scene.target, gain=scene.reach_gain)
    stack = smoothstack.Stack(robot.nv, damping=DAMPING, joint_limits=False)
    stack.push(avoid, 0.0)
    stack.push(reach, 0.0)
    state = {"q": scene.q0.copy()}

    def step() -> tuple[np.ndarray, np.ndarray]:
        q = state["q"]
        qdot, state["q"] = stack.step_integrate(dt, q, robot)
        return q, qdot

    def reset() -> None:
        state["q"] = scene.q0.copy()

    return Controller(step, reset)


def _mujoco_primitive(g) -> tuple[str, tuple] | None:
    """A coal box, cylinder or sphere as MuJoCo's geom type and size (half sides; radius and
    half length; radius); None for another geometry."""
    import coal

    if isinstance(g, coal.Box):
        return "box", tuple(g.halfSide)
    if isinstance(g, coal.Cylinder):
        return "cylinder", (g.radius, g.halfLength)
    if isinstance(g, coal.Sphere):
        return "sphere", (g.radius,)
    return None


def mujoco_model(scene: Scene, sites: tuple[str, ...] = (TOOL,), table: bool = True):
    """mjcf_from_robot's MJCF with the links' collision geometries and the table as geoms.

    ``scene.link_geometries``: the URDF's collision geometries taken (meshes, which MuJoCo
    collides as their convex hulls, boxes, cylinders, spheres); ``sites``: the frames marked
    with a site; ``table``: the table box added (bench_collision_talos_peers.py: none).
    """
    import coal
    import mujoco
    import pinocchio as pin

    from smoothstack.physics import mjcf_from_robot

    robot = scene.robot
    root = ET.fromstring(mjcf_from_robot(robot, feet=(), sites=list(sites), joint_limits=False))
    bodies = {}  # Pinocchio joint name -> its MuJoCo body
    for body in root.iter("body"):
        joint = body.find("joint")
        if joint is None:
            joint = body.find("freejoint")  # a free flyer's root body
        if joint is not None:
            bodies[joint.get("name")] = body
    asset = ET.SubElement(root, "asset")
    model = robot.model

    def pose(element: ET.Element, M) -> None:
        quat = pin.Quaternion(M.rotation)
        element.set("pos", " ".join(repr(float(x)) for x in M.translation))
        element.set("quat", " ".join(repr(float(x)) for x in (quat.w, quat.x, quat.y, quat.z)))

    full = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    for go in full.geometryObjects:
        if go.name not in scene.link_geometries:
            continue
        body = bodies[model.names[go.parentJoint]]
        g = go.geometry
        primitive = _mujoco_primitive(g)
        if primitive is not None:
            kind, size = primitive
            geom = ET.SubElement(body, "geom", name=go.name, type=kind)
            geom.set("size", " ".join(repr(float(x)) for x in size))
        elif isinstance(g, coal.BVHModelBase) and go.meshPath:
            scale = " ".join(repr(float(s)) for s in go.meshScale)
            ET.SubElement(asset, "mesh", name=go.name, file=go.meshPath, scale=scale)
            geom = ET.SubElement(body, "geom", name=go.name, type="mesh", mesh=go.name)
        else:
            raise RuntimeError(f"{go.name}: {type(g).__name__} is not translated to MuJoCo here")
        pose(geom, go.placement)
    if table:
        world = root.find("worldbody")
        box = ET.SubElement(world, "geom", name="table", type="box")
        box.set("size", " ".join(repr(0.5 * s) for s in TABLE_SIZE))
        pose(box, table_placement())
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def mink_controller(scene: Scene, dt: float, gain: float | None = None) -> Controller:
    """mink; ``gain`` None: ``SLOPE dt^2``, its bound then the others' linear damper."""
    import mink
    import mujoco

    mj_model = mujoco_model(scene)
    robot = scene.robot
    names = list(robot.joint_names)
    ids = [mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    qi = np.array([int(mj_model.jnt_qposadr[j]) for j in ids])  # MuJoCo index of each
    vi = np.array([int(mj_model.jnt_dofadr[j]) for j in ids])
    pq = np.array([robot.joint_q_index(n) for n in names])  # Pinocchio index of each
    pv = np.array(robot.v_indices)

    def to_mj(q: np.ndarray) -> np.ndarray:
        out = np.zeros(mj_model.nq)
        out[qi] = q[pq]
        return out

    def from_mj(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, v = scene.q0.copy(), np.zeros(robot.nv)
        q[pq], v[pv] = qpos[qi], qvel[vi]
        return q, v

    conf = mink.Configuration(mj_model, to_mj(scene.q0))
    task = mink.FrameTask(
        TOOL, "site", position_cost=1.0, orientation_cost=1.0, gain=min(1.0, scene.reach_gain * dt)
    )
    task.set_target(mink.SE3.from_matrix(scene.target.homogeneous))
    avoid = mink.CollisionAvoidanceLimit(
        mj_model,
        [(list(scene.link_geometries), ["table"])],
        gain=SLOPE * dt**2 if gain is None else gain,
        minimum_distance_from_collisions=SAFETY,
        collision_detection_distance=INFLUENCE,
    )
    solver = qp_solver()

    def step() -> tuple[np.ndarray, np.ndarray]:
        qpos = conf.q.copy()
        v = mink.solve_ik(conf, [task], dt, solver=solver, damping=DAMPING, limits=[avoid])
        conf.integrate_inplace(v, dt)
        return from_mj(qpos, v)

    def reset() -> None:
        conf.update(to_mj(scene.q0))

    return Controller(step, reset)


def pink_configuration(scene):
    """pink's Configuration of the scene's robot at q0, with its own copy of the geometry."""
    import pink
    import pinocchio as pin

    model = scene.robot.model
    geometry = pin.GeometryModel(scene.geometry)
    return pink.Configuration(
        model,
        model.createData(),
        scene.q0.copy(),
        collision_model=geometry,
        collision_data=pin.GeometryData(geometry),
    )


def pink_controller(scene: Scene, dt: float) -> Controller:
    import pink
    from pink.barriers import SelfCollisionBarrier

    conf = pink_configuration(scene)
    task = pink.tasks.FrameTask(
        TOOL, position_cost=1.0, orientation_cost=1.0, gain=min(1.0, scene.reach_gain * dt)
    )
    task.set_target(scene.target)
    barrier = SelfCollisionBarrier(
        n_collision_pairs=len(scene.geometry.collisionPairs),
        gain=SLOPE,
        safe_displacement_gain=0.0,
        d_min=SAFETY,
    )
    solver = qp_solver()

    def step() -> tuple[np.ndarray, np.ndarray]:
        q = conf.q.copy()
        v = pink.solve_ik(
            conf,
            [task],
            dt,
            solver=solver,
            damping=DAMPING,
            barriers=[barrier],
            limits=[],
            safety_break=False,
        )
        conf.integrate_inplace(v, dt)
        return q, v

    def reset() -> None:
        conf.update(scene.q0.copy())

    return Controller(step, reset)


MAKERS = {"smoothstack": smoothstack_controller, "mink": mink_controller}
MAKERS["mink_default_gain"] = lambda scene, dt: mink_controller(scene, dt, MINK_DEFAULT_GAIN)
MAKERS["pink"] = pink_controller


# ----------------------------------------------------------------------------- runs


def run(ctrl: Controller, steps: int) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """One trajectory from the start: q before each step, qdot, each cycle's time [ns]."""
    clock = time.perf_counter_ns
    ctrl.reset()
    # The recorded runs fill the heap: without this, the full collections they trigger
    # land in the timed cycles (the ones allocating most: pink's), a few ms each.
    gc.collect()
    gc.freeze()
    qs, qdots, times = [], [], []
    for _ in range(steps):
        t0 = clock()
        q, qdot = ctrl.step()
        times.append(clock() - t0)
        qs.append(np.array(q))
        qdots.append(np.array(qdot))
    gc.unfreeze()
    last, _ = ctrl.step()  # the configuration the last step reached (not timed)
    qs.append(np.array(last))
    return np.array(qs), np.array(qdots), times


def quality(
    scene: Scene,
    qs: np.ndarray,
    qdots: np.ndarray,
    dt: float,
    safety: float = SAFETY,
    influence: float = INFLUENCE,
    watched: np.ndarray | None = None,
    excluded: np.ndarray | None = None,
) -> dict:
    """The run's distances and changes of qdot; ``watched``: a mask of the pairs whose
    pressing starts the pressed phase (None: all); ``excluded``: a mask of the changes
    (``jumps``' indices) left out of the maxima (None: none)."""
    d = scene.distances(qs)  # (steps + 1, pairs)
    jumps = np.abs(np.diff(qdots, axis=0)).max(axis=1)  # jumps[k-1]: from step k-1 to k
    # The first change is left out (kept apart): at q0 mink's frame task gives another first
    # qdot than pink's and smoothstack's (its log6 Jacobian's coupling term differs while
    # the rotation error is zero), not a collision effect.
    first, jumps[0] = float(jumps[0]), 0.0
    if excluded is not None:
        jumps[excluded] = 0.0
    # Step k (its q: qs[k]) is where a pair's row appears: d >= d_i at k-1, < d_i at k.
    entering = np.flatnonzero(np.any((d[1:-1] < influence) & (d[:-2] >= influence), axis=1)) + 1
    speeds = [float(np.max(d[k - 1] - d[k]) / dt) for k in entering]  # approach at entry
    near = np.zeros(len(jumps), bool)
    for k in entering:  # the jumps into step k-1, into step k, into step k+1
        near[max(k - 2, 0) : min(k + 1, len(jumps))] = True
    smallest = d.min(axis=1)
    # Pressed: from the first step within PRESSED of d_s on (the arm held on the table).
    pressing = smallest if watched is None else d[:, watched].min(axis=1)
    held = np.flatnonzero(pressing[1:-1] < safety + PRESSED)
    start = int(held[0]) if held.size else len(jumps)  # jumps[start:]: into pressed steps
    approach, pressed = jumps[:start], jumps[start:]
    return {
        "smallest_distance_m": float(smallest.min()),
        "time_of_smallest_s": float(np.argmin(smallest) * dt),
        "final_distance_m": float(smallest[-1]),
        "final_tool_error_m": scene.tool_error(qs[-1]),
        "max_dqdot": float(jumps.max()),
        "max_dqdot_approach": float(approach.max()) if approach.size else None,
        "max_dqdot_at_entry": float(jumps[near].max()) if near.any() else None,
        "max_dqdot_pressed": float(pressed.max()) if pressed.size else None,
        "median_dqdot_pressed": float(np.median(pressed)) if pressed.size else None,
        "time_pressed_s": float((start + 1) * dt),
        "entries": int(len(entering)),
        "approach_speed_at_entry_m_s": max(speeds) if speeds else None,
        "first_step_dqdot": first,
        "max_abs_qdot": float(np.abs(qdots).max()),
        "steps_below_safety": int(np.count_nonzero(smallest < safety)),
    }


def measure(seconds: float, rounds: int, skipped: dict, reach_gain: float) -> tuple[dict, dict]:
    scene = make_scene(reach_gain)
    results = run_controllers(scene, MAKERS, CONTROLLERS, seconds, rounds, skipped, quality)
    info = {
        "pairs": [f"{n} - table" for n in scene.link_geometries],
        "tool_start_m": scene.start.translation.tolist(),
        "target_m": scene.target.translation.tolist(),
    }
    return results, info


def run_controllers(
    scene,
    makers: dict,
    names: tuple[str, ...],
    seconds: float,
    rounds: int,
    skipped: dict,
    measure_run: Callable[..., dict],
) -> dict:
    """Each controller at each rate: ``rounds`` interleaved timed runs; the first measured
    by ``measure_run(scene, qs, qdots, dt)``; the ratios 500 / 250 Hz."""
    ctrls: dict[tuple[str, int], Controller] = {}
    for name in names:
        for rate in RATES:
            try:
                ctrls[name, rate] = makers[name](scene, 1.0 / rate)
            except Exception as err:  # ImportError, or the peer's model does not build
                skipped[name] = f"{type(err).__name__}: {err}"
                break
    results: dict = {}
    samples: dict = {key: [] for key in ctrls}
    for r in range(rounds):
        for (name, rate), ctrl in ctrls.items():
            steps = round(seconds * rate)
            try:
                qs, qdots, times = run(ctrl, steps)
            except Exception as err:  # a peer failing mid-run: reported, not fatal
                skipped[name] = f"failed at run time: {type(err).__name__}: {err}"
                continue
            samples[name, rate] += times
            if r == 0:
                row = measure_run(scene, qs, qdots, 1.0 / rate)
                results.setdefault(name, {})[str(rate)] = row
    for (name, rate), s in samples.items():
        if name in skipped or not s:
            results.pop(name, None)
            continue
        row = stats(s)
        row["max_us"] = float(max(s)) * 1e-3
        results[name][str(rate)]["cycle"] = row
    for by_rate in results.values():
        lo, hi = (by_rate.get(str(r)) for r in RATES)
        if lo and hi:
            for key in ("max_dqdot", "max_dqdot_approach", "max_dqdot_at_entry"):
                if lo[key] and hi[key] is not None:
                    by_rate[f"ratio_{key}"] = hi[key] / lo[key]
            if lo["max_dqdot_pressed"] and hi["max_dqdot_pressed"] is not None:
                by_rate["ratio_max_dqdot_pressed"] = (
                    hi["max_dqdot_pressed"] / lo["max_dqdot_pressed"]
                )
    return results


# ----------------------------------------------------------------------------- report


def _cell(value, fmt: str) -> str:
    return "n/a" if value is None else format(value, fmt)


def _ratios(name: str, by_rate: dict, rate: int, suffix: str = "") -> str:
    """The ratio column, 500 Hz / 250 Hz of approach / entry / pressed (``ratio_max_dqdot_<k>
    <suffix>``), on the last rate's row only; pink has no entry (no detection distance)."""
    if rate != RATES[-1]:
        return ""
    keys = ("approach", "at_entry", "pressed")
    cells = [_cell(by_rate.get(f"ratio_max_dqdot_{k}{suffix}"), ".2f") for k in keys]
    if name == "pink":
        cells[1] = "n/a"
    return " / ".join(cells)


def _print_versions(info: dict) -> None:
    names = ("pin-pink", "mink", "mujoco", "pin")
    versions = ", ".join(f"{k} {info[k]}" for k in names if k in info)
    print(f"versions: {versions}; QP solver of pink and mink: {info.get('qp_solver')}")


def finish(info: dict, runs: dict, quick: bool, out: Path | None, report_fn) -> int:
    """The versions into ``info``, the result printed by ``report_fn`` and written to ``out``
    (None: not written); main()'s end, this script's and bench_collision_talos_peers.py's."""
    import pinocchio as pin

    info["pin"] = pin.__version__
    for dist in ("pin-pink", "mink", "mujoco", "coal", "qpsolvers", "daqp"):
        with contextlib.suppress(Exception):
            info[dist] = version(dist)
    with contextlib.suppress(Exception):
        info["qp_solver"] = qp_solver()
    result = {"schema": 1, "quick": quick, "python": sys.version.split()[0]}
    result |= {"info": info, "runs": runs}
    report_fn(result)
    if out:
        write_result(result, out)
    return 0


def report(result: dict) -> None:
    """The table (markdown): one row per controller and rate; the ratios on the 500 Hz row."""
    info = result["info"]
    print(
        f"UR5 tool sent {DROP} m down through a table; d_s {SAFETY * 100:g} cm, "
        f"d_i {INFLUENCE * 100:g} cm, damper slope {SLOPE:g} 1/s; {info['seconds']:g} s, "
        f"{info['rounds']} timed runs ({info['date']})"
    )
    print(
        "max |dqdot|_inf per step [rad/s]: approach (before the arm is within "
        f"{PRESSED * 1000:g} mm of d_s), at a pair's entry into d_i, pressed (after); "
        "ratio: its value at 500 Hz / at 250 Hz"
    )
    for key, runs in result["runs"].items():
        print(f"\n{key.replace('_', ' ')} 1/s")
        _table(runs, info)
    _print_versions(info)


def _table(
    runs: dict, info: dict, names: tuple[str, ...] = CONTROLLERS, error: str = "tool err cm"
) -> None:
    head = (
        f"| controller | Hz | median us | p99 us | worst us | min dist cm | {error} "
        "| approach | entry | pressed | ratio approach / entry / pressed |"
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for name in names:
        if name in info["skipped"]:
            print(f"| {name} | skipped: {info['skipped'][name]} |")
            continue
        by_rate = runs.get(name, {})
        for rate in RATES:
            row = by_rate.get(str(rate))
            if row is None:
                continue
            c = row["cycle"]
            # pink has no detection distance: no row enters at d_i.
            entry = "n/a" if name == "pink" else _cell(row["max_dqdot_at_entry"], ".3f")
            ratio = _ratios(name, by_rate, rate)
            print(
                f"| {name} | {rate} | {c['median_us']:.0f} | {c['p99_us']:.0f} | "
                f"{c['max_us']:.0f} | {row['smallest_distance_m'] * 100:.2f} | "
                f"{row['final_tool_error_m'] * 100:.1f} | "
                f"{_cell(row['max_dqdot_approach'], '.3f')} | {entry} | "
                f"{_cell(row['max_dqdot_pressed'], '.3f')} | {ratio} |"
            )


# ----------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short run (a smoke test)")
    parser.add_argument("--out", type=Path, help="write the JSON here (default: none)")
    parser.add_argument("--seconds", type=float, help=f"length of a run (default {SECONDS})")
    args = parser.parse_args(argv)
    seconds = args.seconds or (0.4 if args.quick else SECONDS)
    rounds = 1 if args.quick else 20
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    info: dict = {"date": now, "seconds": seconds, "rounds": rounds, "rates_hz": list(RATES)}
    info |= {"damping": DAMPING, "reach_gains": list(REACH_GAINS), "drop_m": DROP}
    info |= {"safety_m": SAFETY, "influence_m": INFLUENCE, "smoothstack_gain_m_s": GAIN}
    info |= {"damper_slope_1_s": SLOPE, "skipped": {}}
    # Peers print warnings; keep them out of the report.
    with contextlib.redirect_stdout(io.StringIO()):
        runs = {}
        for g in REACH_GAINS:
            runs[f"reach_gain_{g:g}"], scene_info = measure(seconds, rounds, info["skipped"], g)
    info |= scene_info
    return finish(info, runs, args.quick, args.out, report)


if __name__ == "__main__":
    raise SystemExit(main())
