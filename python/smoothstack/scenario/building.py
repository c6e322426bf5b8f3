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
from .problems import Checker, Path_
from .schema import RobotSpec, TaskSpec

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


def joint_coordinates(
    ck: Checker,
    robot: Any,
    name: str,
    value: float,
    unit: str,
    path: Path_,
    target: str | None = None,
) -> np.ndarray | None:
    """The coordinates of a 1-dof joint for a value (rad or deg for revolute joints, m)."""
    from ..exceptions import UnknownNameError

    try:
        jid = robot.joint_id(name)
    except UnknownNameError as exc:
        ck.add(path, str(exc))
        return None
    jm = robot.model.joints[jid]
    kind = jm.shortname()
    if jm.nv != 1 or jm.nq not in (1, 2):
        ck.add(
            path,
            f"joint {name!r} ({kind}) has {jm.nv} degrees of freedom; only 1-dof "
            "joints can be set by value",
        )
        return None
    prismatic = is_prismatic(jm)
    angle = math.radians(value) if unit == "deg" and not prismatic else value
    if jm.nq == 2:  # continuous joint stored as (cos, sin)
        return np.array([math.cos(angle), math.sin(angle)])
    lo = float(robot.model.lowerPositionLimit[jm.idx_q])
    hi = float(robot.model.upperPositionLimit[jm.idx_q])
    if not lo - 1e-9 <= angle <= hi + 1e-9:
        units = "m" if prismatic else "rad"
        shown = f"{value:g} {unit}" if unit == "deg" and not prismatic else f"{value:g} {units}"
        hint = "" if prismatic or unit == "deg" else " (angles are in rad unless unit: deg)"
        message = (
            f"{shown} is outside the limits of joint {name!r}: expected "
            f"{lo:.4g} to {hi:.4g} {units}{hint}"
        )
        if not target:
            ck.add(path, message)
            return None
        # A task's target may lie beyond the range (the joint limits stop the joint there);
        # without the limits, the joint would leave its range.
        if target == "warn":
            ck.warn(path, message + " (and the stack's joint_limits are off)")
    return np.array([angle])


def set_joints(
    ck: Checker,
    robot: Any,
    q: np.ndarray,
    values: Mapping[str, float],
    unit: str,
    path: Path_,
    target: str | None = None,
) -> np.ndarray:
    """A copy of ``q`` with the 1-dof joints of ``values`` set (problems at ``path``)."""
    q = q.copy()
    for name, value in values.items():
        coords = joint_coordinates(ck, robot, name, value, unit, path + (name,), target)
        if coords is not None:
            jm = robot.model.joints[robot.joint_id(name)]
            q[jm.idx_q : jm.idx_q + jm.nq] = coords
    return q


def reference_configuration(ck: Checker, robot: Any, name: str, path: Path_) -> Any:
    """The robot's reference configuration ``name``, or ``None`` and a problem."""
    configs = robot.configurations
    if name in configs:
        return configs[name]
    from ..robot import close_matches_message

    ck.add(path, close_matches_message("reference configuration", name, configs))
    return None


def initial_q(ck: Checker, sc: Scenario) -> np.ndarray:
    """The initial configuration of ``initial:`` (a reference one, then joint values)."""
    robot = sc.robot
    q = robot.q0
    if "configuration" in sc.initial:
        ref = reference_configuration(
            ck, robot, sc.initial["configuration"], ("initial", "configuration")
        )
        if ref is not None:
            q = np.array(ref, dtype=np.float64)
    if "joints" in sc.initial:
        q = set_joints(
            ck, robot, q, sc.initial["joints"], sc.initial.get("unit", "rad"), ("initial", "joints")
        )
    return q


def build_tasks(ck: Checker, sc: Scenario, q0: np.ndarray) -> dict[str, Any]:
    """Create every task at ``q0``; problems are recorded against the task's fields."""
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

    out: dict[str, Any] = {}
    for spec in sc.tasks.values():
        p = spec.params
        path: Path_ = ("tasks", spec.name)
        common = {k: p[k] for k in ("gain", "damping") if k in p}
        try:
            if spec.type == "linear":
                J, ref = p["J"], p["ref"]
                if J.shape[1] != sc.nv:
                    ck.add(
                        path + ("J",), f"expected rows of nv = {sc.nv} numbers, got {J.shape[1]}"
                    )
                    continue
                task = LinearTask(spec.name, J, ref)
                if "damping" in p:
                    task.damping = p["damping"]
            elif spec.type == "frame":
                fid = frame_id(spec, "frame")
                if fid is None:
                    continue
                target = pose(data.oMf[fid], p.get("target"))
                task = FrameTask(
                    spec.name,
                    robot,
                    fid,
                    target,
                    error=p.get("error", "log6"),
                    mask=p.get("mask"),
                    **common,
                )
            elif spec.type == "relative_frame":
                fa, fb = frame_id(spec, "frame"), frame_id(spec, "reference_frame")
                if fa is None or fb is None:
                    continue
                if fa == fb:
                    ck.add(path + ("reference_frame",), "expected a frame other than 'frame'")
                    continue
                current = data.oMf[fb].actInv(data.oMf[fa])
                task = RelativeFrameTask(
                    spec.name,
                    robot,
                    fa,
                    fb,
                    pose(current, p.get("target")),
                    mask=p.get("mask"),
                    **common,
                )
            elif spec.type == "com":
                com = np.array(pin.centerOfMass(robot.model, robot.model.createData(), q0))
                target = p.get("target")
                if target is not None:
                    com = target[1] if target[0] == "absolute" else com + target[1]
                task = ComTask(spec.name, robot, com, mask=p.get("mask"), **common)
            elif spec.type == "posture":
                base = q0
                if "configuration" in p:
                    base = reference_configuration(
                        ck, robot, p["configuration"], path + ("configuration",)
                    )
                    if base is None:
                        continue
                before = len(ck.problems)
                target = set_joints(
                    ck,
                    robot,
                    np.asarray(base),
                    p.get("joints", {}),
                    p.get("unit", "rad"),
                    path + ("joints",),
                    target=beyond,
                )
                if len(ck.problems) > before:
                    continue
                task = PostureTask(spec.name, robot, target, **common)
            else:  # joint
                joints = p["joints"]
                before = len(ck.problems)
                if isinstance(joints, list):
                    names = joints
                    for i, n in enumerate(names):
                        try:
                            robot.joint_id(n)
                        except UnknownNameError as exc:
                            ck.add(path + ("joints", i), str(exc))
                    target_q = q0
                else:
                    names = list(joints)
                    target_q = set_joints(
                        ck, robot, q0, joints, p.get("unit", "rad"), path + ("joints",), beyond
                    )
                if len(ck.problems) > before:
                    continue
                task = JointTask(spec.name, robot, names, **common)
                task.target = target_q[task.q_indices]  # the joints' coordinates, in order
        except InvalidInputError as exc:
            text = str(exc)
            key = "mask" if "mask" in text and "mask" in p else None
            ck.add(path + ((key,) if key else ()), text)
            continue
        out[spec.name] = task
    return out
