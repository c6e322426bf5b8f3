"""Building a scenario: its robot, its initial configuration and its tasks.

What needs the robot model is checked here, as the tasks are built: frame and joint names
(with close matches), joint values against the limits, reference configurations. A
problem is recorded against the task's field and the other tasks are still built.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError
from .problems import Checker, FieldPath
from .schema import RobotSpec
from .task_schema import TaskSpec

if TYPE_CHECKING:
    from .loading import Scenario


def load_robot(ck: Checker, spec: RobotSpec) -> Any:
    """The robot of ``spec`` (example-robot-data or URDF), or ``None`` and a problem."""
    from ..exceptions import UnknownNameError
    from ..robot import Robot

    try:
        if spec.example is not None:
            return Robot.from_example(spec.example)
        return Robot.from_urdf(
            spec.urdf,
            package_dirs=list(spec.package_dirs),
            free_flyer=spec.free_flyer,
            srdf=spec.srdf,
            reference=spec.reference,
        )
    except InvalidInputError as exc:  # a bad file, or an unknown name (robot or reference)
        field = "reference" if isinstance(exc, UnknownNameError) else "urdf"
        ck.add(("robot",) if spec.example is not None else ("robot", field), str(exc))
    except Exception as exc:  # noqa: BLE001 - a loader failure is the user's robot's problem
        ck.add(("robot",), f"cannot load the robot: {type(exc).__name__}: {exc}")
    return None


def is_prismatic(joint: Any) -> bool:
    """Whether a Pinocchio joint model is prismatic (its coordinate in m, not an angle)."""
    # Pinocchio names prismatic joints JointModelP* (PX, PY, PZ, PrismaticUnaligned); every
    # other 1-dof joint is an angle (RX, RY, RZ, RevoluteUnaligned, RUB* continuous...).
    return joint.shortname().startswith("JointModelP")


def set_joints(
    ck: Checker,
    robot: Any,
    q: np.ndarray,
    values: Mapping[str, float],
    unit: str,
    path: FieldPath,
    target: str | None = None,
) -> np.ndarray:
    """A copy of ``q`` with the 1-dof joints of ``values`` set (problems at ``path``).

    A value is in rad (deg if ``unit`` is ``"deg"``) for a revolute joint, in m for a
    prismatic one. Beyond the joint's limits it is a problem, but for a task's ``target``
    (``"allow"``, or ``"warn"`` for a warning).
    """
    from ..exceptions import UnknownNameError

    q = q.copy()
    for name, value in values.items():
        jpath = path + (name,)
        try:
            jm = robot.model.joints[robot.joint_id(name)]
        except UnknownNameError as exc:
            ck.add(jpath, str(exc))
            continue
        if jm.nv != 1 or jm.nq not in (1, 2):
            ck.add(
                jpath,
                f"joint {name!r} ({jm.shortname()}) has {jm.nv} degrees of freedom; only 1-dof "
                "joints can be set by value",
            )
            continue
        prismatic = is_prismatic(jm)
        angle = math.radians(value) if unit == "deg" and not prismatic else value
        lo = float(robot.model.lowerPositionLimit[jm.idx_q])
        hi = float(robot.model.upperPositionLimit[jm.idx_q])
        if jm.nq == 1 and not lo - 1e-9 <= angle <= hi + 1e-9:
            units = "m" if prismatic else "rad"
            shown = f"{value:g} {unit}" if unit == "deg" and not prismatic else f"{value:g} {units}"
            hint = "" if prismatic or unit == "deg" else " (angles are in rad unless unit: deg)"
            message = (
                f"{shown} is outside the limits of joint {name!r}: expected "
                f"{lo:.4g} to {hi:.4g} {units}{hint}"
            )
            if not target:
                ck.add(jpath, message)
                continue
            # A task's target may lie beyond the range (the joint limits stop the joint
            # there); without the limits, the joint would leave its range.
            if target == "warn":
                ck.warn(jpath, message + " (and the stack's joint_limits are off)")
        # A continuous joint is stored as (cos, sin).
        coords = [math.cos(angle), math.sin(angle)] if jm.nq == 2 else [angle]
        q[jm.idx_q : jm.idx_q + jm.nq] = coords
    return q


def reference_configuration(ck: Checker, robot: Any, name: str, path: FieldPath) -> Any:
    """The robot's reference configuration ``name``, or ``None`` and a problem."""
    configs = robot.configurations
    if name in configs:
        return configs[name]
    from ..names import close_matches_message

    ck.add(path, close_matches_message("reference configuration", name, configs))
    return None


def initial_q(ck: Checker, sc: Scenario) -> np.ndarray:
    """The initial configuration of ``initial:`` (a reference one, then joint values).

    Robot-free: ``initial.q``, or zeros (``(nv,)``).
    """
    if sc.robot is None:
        return np.array(sc.initial.get("q", np.zeros(sc.nv)), dtype=np.float64)
    q, path = sc.robot.q0, ("initial",)
    if "configuration" in sc.initial:
        ref = reference_configuration(
            ck, sc.robot, sc.initial["configuration"], path + ("configuration",)
        )
        if ref is not None:
            q = np.array(ref, dtype=np.float64)
    if "joints" in sc.initial:
        unit = sc.initial.get("unit", "rad")
        q = set_joints(ck, sc.robot, q, sc.initial["joints"], unit, path + ("joints",))
    return q


def build_tasks(
    ck: Checker, sc: Scenario, q0: np.ndarray, world: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Create every task at ``q0``; problems are recorded against the task's fields.

    ``world``, if given, receives the collision model the ``collision`` tasks share (key
    ``"collision"``), so that a run can move its obstacles.
    """
    import pinocchio as pin

    from .._core import LinearTask
    from ..exceptions import UnknownNameError
    from ..tasks import ComTask, FrameTask, JointTask, PostureTask, RelativeFrameTask
    from ..tasks.frame import offset_placement

    robot = sc.robot
    # Targets beyond a joint's range: what the joint limits are for, else worth a warning.
    beyond = "allow" if sc.stack.get("joint_limits", True) else "warn"
    data = None
    if robot is not None:
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q0)

    def frame_id(spec: TaskSpec, key: str) -> int | None:
        try:
            return robot.frame_id(spec.params[key])
        except UnknownNameError as exc:
            ck.add(("tasks", spec.name, key), str(exc))
            return None

    def pose(current: Any, target: tuple | None) -> Any:
        if target is None:
            return pin.SE3(current)
        if target[0] == "absolute":
            _, pos, rot = target
            return pin.SE3(
                current.rotation if rot is None else rot,
                current.translation if pos is None else pos,
            )
        _, trans, rot, frame = target
        return offset_placement(current, pin.SE3(np.eye(3) if rot is None else rot, trans), frame)

    collision_model = None

    def collision() -> Any:
        """The collision model of the robot and the scenario's obstacles (built once)."""
        nonlocal collision_model
        if collision_model is None:
            collision_model = build_collision_model(ck, sc)
            if world is not None:
                world["collision"] = collision_model
        return collision_model

    def build(spec: TaskSpec) -> Any:
        """The task of ``spec``, or ``None`` and a problem."""
        p, path = spec.params, ("tasks", spec.name)
        if spec.type in ("frame_bound", "com_polygon", "collision"):
            return build_inequality_task(ck, sc, spec, data, frame_id, collision)
        # The task classes' keywords, where the file gives them (the defaults are theirs).
        options = {k: p[k] for k in ("gain", "damping", "mask", "error") if k in p}
        if spec.type == "linear":
            if p["J"].shape[1] != sc.nv:
                ck.add(
                    path + ("J",), f"expected rows of nv = {sc.nv} numbers, got {p['J'].shape[1]}"
                )
                return None
            task = LinearTask(spec.name, p["J"], p["ref"])
            if "damping" in p:
                task.damping = p["damping"]
            return task
        if spec.type in ("frame", "relative_frame"):
            ids = [frame_id(spec, k) for k in ("frame", "reference_frame") if k in p]
            if None in ids:
                return None
            if spec.type == "frame":
                target = pose(data.oMf[ids[0]], p.get("target"))
                return FrameTask(spec.name, robot, ids[0], target, **options)
            if ids[0] == ids[1]:
                ck.add(path + ("reference_frame",), "expected a frame other than 'frame'")
                return None
            target = pose(data.oMf[ids[1]].actInv(data.oMf[ids[0]]), p.get("target"))
            return RelativeFrameTask(spec.name, robot, *ids, target, **options)
        if spec.type == "com":
            com = np.array(pin.centerOfMass(robot.model, robot.model.createData(), q0))
            target = p.get("target")
            if target is not None:
                com = target[1] if target[0] == "absolute" else com + target[1]
            return ComTask(spec.name, robot, com, **options)
        unit, jpath, joints = p.get("unit", "rad"), path + ("joints",), p.get("joints", {})
        before = len(ck.problems)
        if spec.type == "posture":
            base = q0
            if "configuration" in p:
                base = reference_configuration(
                    ck, robot, p["configuration"], path + ("configuration",)
                )
                if base is None:
                    return None
            target = set_joints(ck, robot, np.asarray(base), joints, unit, jpath, beyond)
        elif isinstance(joints, list):  # a joint task's joints by name, targets kept
            target = q0
            for i, n in enumerate(joints):
                try:
                    robot.joint_id(n)
                except UnknownNameError as exc:
                    ck.add(jpath + (i,), str(exc))
        else:
            target = set_joints(ck, robot, q0, joints, unit, jpath, beyond)
        if len(ck.problems) > before:
            return None
        if spec.type == "posture":
            return PostureTask(spec.name, robot, target, **options)
        task = JointTask(spec.name, robot, list(joints), **options)
        task.target = target[task.q_indices]  # the joints' coordinates, in order
        return task

    if sc.obstacles and not any(t.type == "collision" for t in sc.tasks.values()):
        ck.warn(("obstacles",), "obstacles are seen by 'collision' tasks only, and there is none")
    out: dict[str, Any] = {}
    for spec in sc.tasks.values():
        try:
            task = build(spec)
        except InvalidInputError as exc:
            text = str(exc)
            key = "mask" if "mask" in text and "mask" in spec.params else None
            ck.add(("tasks", spec.name) + ((key,) if key else ()), text)
            continue
        if task is not None:
            out[spec.name] = task
    return out


def build_collision_model(ck: Checker, sc: Scenario) -> Any:
    """The robot's collision model with the scenario's obstacles, or ``None`` and a problem.

    The geometry is the URDF's collision geometry, minus the SRDF's disabled pairs.
    """
    import pinocchio as pin

    from .._core import CollisionModel

    robot = sc.robot
    try:
        model = CollisionModel(robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs)
    except InvalidInputError as exc:
        ck.add(("robot",), f"cannot read the robot's collision geometry: {exc}")
        return None
    for ob in sc.obstacles.values():
        path = ("obstacles", ob.name)
        links = list(ob.links) or None
        M = pin.SE3(np.eye(3) if ob.rotation is None else ob.rotation, ob.position_at(0.0))
        p = ob.params
        try:
            if ob.shape == "sphere":
                model.add_sphere(ob.name, p["radius"], M, links)
            elif ob.shape == "box":
                model.add_box(ob.name, p["size"], M, links)
            elif ob.shape == "capsule":
                model.add_capsule(ob.name, p["radius"], p["length"], M, links)
            elif ob.shape == "cylinder":
                model.add_cylinder(ob.name, p["radius"], p["length"], M, links)
            else:
                model.add_half_space(ob.name, p["normal"], p["offset"], links)
        except InvalidInputError as exc:  # an unknown link, mostly
            ck.add(path + (("links",) if "link" in str(exc) else ()), str(exc))
    return model


def build_inequality_task(
    ck: Checker, sc: Scenario, spec: TaskSpec, data: Any, frame_id: Any, collision: Any
) -> Any:
    """A task of inequality rows (``frame_bound``, ``com_polygon``, ``collision``), or None."""
    import pinocchio as pin

    from .._core import CollisionTask, ComPolygonTask, FramePositionBoundTask

    p, robot = spec.params, sc.robot
    options = {k: p[k] for k in ("gain",) if k in p}
    if spec.type == "frame_bound":
        fid = frame_id(spec, "frame")
        if fid is None:
            return None
        region = p.get("region")
        # The region's axes are the world's unless a rotation is given; a relative region's
        # origin is the frame's starting position, offset in world (or the frame's) axes.
        placement = pin.SE3.Identity()
        if region is not None and region[0] == "absolute":
            _, position, rotation = region
            placement = pin.SE3(
                np.eye(3) if rotation is None else rotation,
                np.zeros(3) if position is None else position,
            )
        elif region is not None:
            _, translation, rotation, axes = region
            start = data.oMf[fid]
            offset = translation if axes == "world" else start.rotation @ translation
            placement = pin.SE3(
                np.eye(3) if rotation is None else rotation, start.translation + offset
            )
        task = FramePositionBoundTask(
            spec.name,
            robot,
            robot.frame_name(fid),
            placement,
            p.get("lower"),
            p.get("upper"),
            **options,
        )
    elif spec.type == "com_polygon":
        task = ComPolygonTask(spec.name, robot, p["vertices"], p.get("margin", 0.0), **options)
    else:
        model = collision()
        if model is None:
            return None
        settings = {k: p[k] for k in ("capacity", "safety", "influence", "gain", "pairs") if k in p}
        task = CollisionTask(spec.name, robot, model, **settings)
    if "damping" in p:
        task.damping = p["damping"]
    return task


def obstacle_motion(sc: Scenario, model: Any) -> Any:
    """A ``before_step(t)`` that moves the obstacles with a ``velocity`` to their place at t.

    ``None`` when none moves (or no collision task built the model).
    """
    import pinocchio as pin

    moving = [ob for ob in sc.obstacles.values() if ob.velocity is not None]
    if model is None or not moving:
        return None
    rotations = {ob.name: np.eye(3) if ob.rotation is None else ob.rotation for ob in moving}

    def before_step(t: float) -> None:
        # Where it is and how it moves (the rows make the robot give way to it): set here, so
        # that a model whose obstacles nobody moves does not see them moving.
        for ob in moving:
            model.set_obstacle_placement(ob.name, pin.SE3(rotations[ob.name], ob.position_at(t)))
            model.set_obstacle_velocity(ob.name, ob.velocity)

    return before_step
