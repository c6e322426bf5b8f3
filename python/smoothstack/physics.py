"""A torque-controlled physics simulation of a robot in MuJoCo, built from its Pinocchio model.

:func:`mjcf_from_robot` writes the MJCF of a :class:`~smoothstack.Robot` from its Pinocchio
model (:attr:`Robot.model`), the one source of truth for the controllers of this package:

* one MuJoCo body per Pinocchio joint, placed by ``model.jointPlacements`` in its parent's
  body, with the joint's inertia (``model.inertias``: mass, center of mass, rotational inertia
  at the center of mass in the joint frame);
* the joints with the model's axes, position ranges (enforced as MuJoCo limit constraints,
  unless ``joint_limits=False``) and the armature of the controller's model
  (:attr:`Robot.armature`: the motors' inertia, e.g. from the SRDF); a free-flyer root
  becomes a free joint. No joint damping or dry friction: Pinocchio's dynamics (``rnea``,
  ``aba``) have none, and the simulated robot is the model its controllers use;
* one motor per actuated joint (gear 1, so a control is a torque in N·m or a force in N),
  its ``ctrlrange`` the model's effort limit;
* a box on each foot sole (a frame, e.g. TALOS's ``left_sole_link``), its footprint taken from
  the robot's collision mesh on that body (or given), and a floor plane. No other collision
  geometry and no meshes: the feet are the only contacts.

:class:`TorqueSimulation` steps the model with torques and hands out its state in Pinocchio's
conventions. The conventions differ on a free-flyer root (rotation ``R`` from the base to the
world, ``p`` the base origin in the world):

==========  ======================================  ======================================
            Pinocchio                               MuJoCo (free joint)
==========  ======================================  ======================================
``q``       ``[p, qx, qy, qz, qw]``                 ``qpos = [p, qw, qx, qy, qz]``
``v``       ``[Rᵀ ṗ; ω]``, both in the base frame   ``qvel = [ṗ; ω]``: ṗ in the world axes,
                                                    ω in the base frame
==========  ======================================  ======================================

so ``qvel = T(q) v`` with ``T = diag(R, I, ..., I)`` (and the joints permuted by name should the
two orders differ). Generalized forces are dual: ``τ_pin = Tᵀ τ_mj``; the mass matrices are
``M_pin = Tᵀ M_mj T`` and, since ``d/dt(T v) = T v̇ + Ṫ v`` with ``Ṫ v = [R (ω × Rᵀṗ); 0]``,
the bias forces ``h_pin = Tᵀ (b_mj + M_mj Ṫ v)``.

Units: m, rad, kg, s; velocities in m/s and rad/s; torques in N·m, forces in N.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ._convert import boolean, finite_real, vector
from .exceptions import InvalidInputError, NumericalError, UnknownNameError
from .extras import require
from .names import close_matches_message
from .robot import Robot

mujoco = require("mujoco", "the MuJoCo simulator (smoothstack.physics)")

__all__ = [
    "SoleBox",
    "sole_box_from_collision",
    "mjcf_from_robot",
    "TorqueSimulation",
    "place_on_floor",
]

# TALOS's sole frames, the default feet.
_TALOS_FEET = ("left_sole_link", "right_sole_link")
# Half thickness of a sole box (m): thin, so that its top never touches anything.
_SOLE_HALF_THICKNESS = 0.005
# Mesh vertices within this height of the lowest one make the footprint (m).
_FOOTPRINT_BAND = 0.005
_INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")
# MuJoCo's bound on the values of a sane state or control (mjMAXVAL).
_MAX_VALUE = 1e10
# The warnings of a MuJoCo step that reset its state.
_DIVERGENCE = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)

# Pinocchio's one-dof joints: their MuJoCo type and axis (None: read from the joint model).
_ONE_DOF = {
    "JointModelRX": ("hinge", (1.0, 0.0, 0.0)),
    "JointModelRY": ("hinge", (0.0, 1.0, 0.0)),
    "JointModelRZ": ("hinge", (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnaligned": ("hinge", None),
    "JointModelPX": ("slide", (1.0, 0.0, 0.0)),
    "JointModelPY": ("slide", (0.0, 1.0, 0.0)),
    "JointModelPZ": ("slide", (0.0, 0.0, 1.0)),
    "JointModelPrismaticUnaligned": ("slide", None),
}


@dataclass(frozen=True)
class SoleBox:
    """A foot's contact box, in its sole frame.

    Args:
        frame: The sole frame's name (a Pinocchio frame of the robot).
        center: The box's center in the sole frame (3,) [m]; its faces are parallel to the
            frame's axes.
        half_size: Half extents along the frame's x, y, z (3,) [m].
    """

    frame: str
    center: tuple[float, float, float]
    half_size: tuple[float, float, float]


def _fmt(values: Iterable[float]) -> str:
    return " ".join(repr(float(x)) for x in values)


def _frame_index(model: pin.Model, name: Any) -> int:
    if not isinstance(name, str) or not model.existFrame(name):
        names = [f.name for f in model.frames]
        raise UnknownNameError(close_matches_message("frame", name, names))
    return model.getFrameId(name)


def sole_box_from_collision(robot: Robot, frame: str, band: float = _FOOTPRINT_BAND) -> SoleBox:
    """The contact box of a foot, from the robot's collision mesh on the sole's body.

    The vertices of the collision meshes attached to the sole frame's joint are expressed in
    the sole frame; those within ``band`` of the lowest one are the sole's footprint, whose
    bounding rectangle (in the frame's x, y) is the box's. The box's bottom face is at the
    lowest vertex, its thickness ``2 × 5 mm``. TALOS (``talos_reduced.urdf``, the mesh
    ``ankle_X_collision.stl``): 0.211 m × 0.124 m, bottom 0.4 mm below the sole frame.

    Args:
        robot: The robot; its URDF file is read for the collision geometry.
        frame: The sole frame's name.
        band: Height of the footprint above the lowest vertex [m], > 0.

    Returns:
        The foot's :class:`SoleBox`.

    Raises:
        UnknownNameError: ``frame`` is not a frame of the robot.
        InvalidInputError: The robot has no URDF file, or no collision mesh on that body.
    """
    band = finite_real(band, "band")
    if band <= 0.0:
        raise InvalidInputError(f"band must be > 0, got {band}")
    model = robot.model
    fid = _frame_index(model, frame)
    if robot.urdf_path is None:
        raise InvalidInputError("the collision geometry needs a URDF file: give the sole size")
    geometry = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    joint = model.frames[fid].parentJoint
    sole = model.frames[fid].placement  # the sole in its joint's frame
    points = []
    for obj in geometry.geometryObjects:
        if obj.parentJoint != joint or not hasattr(obj.geometry, "vertices"):
            continue
        vertices = np.asarray(obj.geometry.vertices(), dtype=np.float64)
        if vertices.size == 0:
            continue
        in_sole = sole.inverse() * obj.placement
        points.append(vertices @ in_sole.rotation.T + in_sole.translation)
    if not points:
        raise InvalidInputError(
            f"no collision mesh on the body of frame {frame!r}: give the sole size"
        )
    cloud = np.vstack(points)
    bottom = float(cloud[:, 2].min())
    foot = cloud[cloud[:, 2] <= bottom + band, :2]
    low, high = foot.min(axis=0), foot.max(axis=0)
    center = 0.5 * (low + high)
    half = 0.5 * (high - low)
    return SoleBox(
        frame,
        (float(center[0]), float(center[1]), bottom + _SOLE_HALF_THICKNESS),
        (float(half[0]), float(half[1]), _SOLE_HALF_THICKNESS),
    )


def _sole_boxes(
    robot: Robot, feet: Sequence[str], sole_size: Sequence[float] | None
) -> list[SoleBox]:
    if sole_size is None:
        return [sole_box_from_collision(robot, f) for f in feet]
    size = vector(sole_size, 2, "sole_size")
    if np.any(size <= 0.0):
        raise InvalidInputError(f"sole_size must be > 0 (length, width in m), got {size}")
    for f in feet:
        _frame_index(robot.model, f)
    return [
        SoleBox(
            f,
            (0.0, 0.0, -_SOLE_HALF_THICKNESS),
            (0.5 * size[0], 0.5 * size[1], _SOLE_HALF_THICKNESS),
        )
        for f in feet
    ]


def _body_names(model: pin.Model) -> list[str]:
    """A MuJoCo body name per Pinocchio joint: its link's (the BODY frame at the joint)."""
    names = [""] * model.njoints
    for frame in model.frames:
        j = frame.parentJoint
        if (
            j > 0
            and not names[j]
            and frame.type == pin.FrameType.BODY
            and frame.placement.isIdentity(1e-12)
        ):
            names[j] = frame.name
    used = set()
    for j in range(1, model.njoints):
        if not names[j] or names[j] in used:
            names[j] = model.names[j]
        used.add(names[j])
    return names


def _inertial(inertia: pin.Inertia) -> ET.Element | None:
    if inertia.mass <= 0.0:
        return None
    i = inertia.inertia
    return ET.Element(
        "inertial",
        pos=_fmt(inertia.lever),
        mass=repr(float(inertia.mass)),
        fullinertia=_fmt((i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])),
    )


def _pose(element: ET.Element, placement: pin.SE3) -> None:
    element.set("pos", _fmt(placement.translation))
    quat = pin.Quaternion(placement.rotation).coeffs()  # x, y, z, w
    element.set("quat", _fmt((quat[3], quat[0], quat[1], quat[2])))


def mjcf_from_robot(
    robot: Robot,
    *,
    feet: Sequence[str] = _TALOS_FEET,
    sole_size: Sequence[float] | None = None,
    timestep: float = 1e-3,
    integrator: str = "Euler",
    friction: float = 1.0,
    joint_limits: bool = True,
    effort_limits: bool = True,
    floor_height: float = 0.0,
    sites: Sequence[str] = (),
) -> str:
    """The MJCF (MuJoCo's XML) of a robot, generated from its Pinocchio model.

    Args:
        robot: The robot (its :attr:`Robot.model`).
        feet: Sole frames that get a contact box; ``()`` for none (then no floor contact).
        sole_size: ``(length, width)`` of every sole box [m], centered on the sole frame with
            its bottom face on the frame's xy plane; ``None`` takes each from the collision
            mesh (:func:`sole_box_from_collision`).
        timestep: The physics step [s], > 0.
        integrator: MuJoCo's integrator: ``"Euler"`` (semi-implicit), ``"RK4"``,
            ``"implicit"`` or ``"implicitfast"``.
        friction: Coulomb friction coefficient of the soles on the floor, > 0.
        joint_limits: Enforce the model's finite position limits (MuJoCo limit constraints).
        effort_limits: Clamp each motor's torque to the model's effort limit (``ctrlrange``).
        floor_height: Height of the floor plane [m].
        sites: Further frames to mark with a MuJoCo site (named as the frame), for
            measurements; the feet always have one.

    Returns:
        The MJCF text. Bodies are named after their links (else their joints), joints and
        motors after the Pinocchio joints, sites after the frames, sole geoms
        ``<frame>_box``, the floor ``floor``.

    Raises:
        InvalidInputError: A joint MuJoCo cannot represent the same way (spherical, planar,
            continuous, composite...; a free flyer is only accepted as the root, at the
            world's origin), a moving body without mass, or a bad setting.
        UnknownNameError: A foot or site frame is not in the model.
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError(f"robot must be a smoothstack.Robot, got {type(robot).__name__}")
    timestep = finite_real(timestep, "timestep")
    if timestep <= 0.0:
        raise InvalidInputError(f"timestep must be > 0 s, got {timestep}")
    if integrator not in _INTEGRATORS:
        raise InvalidInputError(f"integrator must be one of {_INTEGRATORS}, got {integrator!r}")
    friction = finite_real(friction, "friction")
    if friction <= 0.0:
        raise InvalidInputError(f"friction must be > 0, got {friction}")
    joint_limits = boolean(joint_limits, "joint_limits")
    effort_limits = boolean(effort_limits, "effort_limits")
    floor_height = finite_real(floor_height, "floor_height")
    feet = [feet] if isinstance(feet, str) else list(feet)
    sites = [sites] if isinstance(sites, str) else list(sites)
    model = robot.model
    armature = np.asarray(robot.armature)  # the C++ model's: what InverseDynamics' M has
    boxes = _sole_boxes(robot, feet, sole_size)

    root = ET.Element("mujoco", model=robot.name or "robot")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    gravity = model.gravity.linear
    ET.SubElement(
        root, "option", timestep=repr(timestep), gravity=_fmt(gravity), integrator=integrator
    )
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(
        world,
        "geom",
        name="floor",
        type="plane",
        size="0 0 1",
        pos=_fmt((0.0, 0.0, floor_height)),
        friction=_fmt((friction, 0.005, 0.0001)),
    )
    names = _body_names(model)
    bodies: dict[int, ET.Element] = {0: world}
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        parent = model.parents[j]
        body = ET.SubElement(bodies[parent], "body", name=names[j])
        bodies[j] = body
        _pose(body, model.jointPlacements[j])
        inertial = _inertial(model.inertias[j])
        if inertial is None:
            raise InvalidInputError(
                f"joint {model.names[j]!r} moves a body without mass: MuJoCo cannot simulate it"
            )
        body.append(inertial)
        if kind == "JointModelFreeFlyer":
            if parent != 0 or not model.jointPlacements[j].isIdentity(1e-12):
                raise InvalidInputError(
                    f"free-flyer joint {model.names[j]!r}: only a root at the world's origin"
                )
            ET.SubElement(body, "freejoint", name=model.names[j])
            continue
        if kind not in _ONE_DOF:
            raise InvalidInputError(
                f"joint {model.names[j]!r} of type {kind}: not supported by the MuJoCo model "
                f"(one-dof revolute or prismatic joints and a free-flyer root only)"
            )
        mj_type, axis = _ONE_DOF[kind]
        if axis is None:
            axis = tuple(np.asarray(joint.extract().axis, dtype=np.float64))
        iq, iv = model.idx_qs[j], model.idx_vs[j]
        attributes = {
            "name": model.names[j],
            "type": mj_type,
            "axis": _fmt(axis),
            "armature": repr(float(armature[iv])),
        }
        low, high = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
        if joint_limits and np.isfinite(low) and np.isfinite(high) and low < high < 1e10:
            attributes["range"] = _fmt((low, high))
            attributes["limited"] = "true"
        else:
            attributes["limited"] = "false"
        ET.SubElement(body, "joint", attributes)

    for box in boxes:
        fid = model.getFrameId(box.frame)
        frame = model.frames[fid]
        placement = frame.placement * pin.SE3(np.eye(3), np.asarray(box.center))
        geom = ET.SubElement(
            bodies[frame.parentJoint],
            "geom",
            name=f"{box.frame}_box",
            type="box",
            size=_fmt(box.half_size),
            friction=_fmt((friction, 0.005, 0.0001)),
        )
        _pose(geom, placement)
    for name in dict.fromkeys([*feet, *sites]):
        fid = _frame_index(model, name)
        frame = model.frames[fid]
        site = ET.SubElement(bodies[frame.parentJoint], "site", name=name)
        _pose(site, frame.placement)

    actuators = ET.SubElement(root, "actuator")
    for jname, iv in zip(robot.joint_names, robot.v_indices, strict=True):
        limit = float(model.effortLimit[iv])
        attributes = {"name": jname, "joint": jname, "gear": "1"}
        if effort_limits and np.isfinite(limit) and 0.0 < limit < 1e10:
            attributes["ctrlrange"] = _fmt((-limit, limit))
            attributes["ctrllimited"] = "true"
        else:
            attributes["ctrllimited"] = "false"
        ET.SubElement(actuators, "motor", attributes)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")


class TorqueSimulation:
    """A robot under joint torques in MuJoCo, with its state in Pinocchio's conventions.

    The MuJoCo model is :func:`mjcf_from_robot`'s; see the module's docstring for the
    conversions of ``q``, ``v`` and of generalized forces.

    Args:
        robot: The robot.
        q0: The initial configuration (nq,), Pinocchio's convention; defaults to
            ``robot.q0``. See :func:`place_on_floor` to put the soles on the floor.
        v0: The initial velocity (nv,) [m/s, rad/s]; defaults to zero.
        timestep: The physics step [s], > 0.
        **options: Further settings of :func:`mjcf_from_robot` (``feet``, ``sole_size``,
            ``integrator``, ``friction``, ``joint_limits``, ``effort_limits``,
            ``floor_height``, ``sites``).

    Raises:
        InvalidInputError: A bad configuration, velocity or setting; a model MuJoCo cannot
            compile.
        UnknownNameError: An unknown foot or site frame.
    """

    def __init__(
        self,
        robot: Robot,
        q0: Any = None,
        v0: Any = None,
        *,
        timestep: float = 1e-3,
        **options: Any,
    ) -> None:
        allowed = {
            "feet",
            "sole_size",
            "integrator",
            "friction",
            "joint_limits",
            "effort_limits",
            "floor_height",
            "sites",
        }
        unknown = set(options) - allowed
        if unknown:
            raise InvalidInputError(f"unknown options {sorted(unknown)}: use {sorted(allowed)}")
        self.robot = robot
        self.xml = mjcf_from_robot(robot, timestep=timestep, **options)
        try:
            self.mj_model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as error:  # MuJoCo's compiler errors
            raise InvalidInputError(f"MuJoCo cannot compile the robot's model: {error}") from error
        self.mj_data = mujoco.MjData(self.mj_model)
        self._probe = mujoco.MjData(self.mj_model)  # for queries at the current state
        feet = options.get("feet", _TALOS_FEET)
        self.feet: tuple[str, ...] = (feet,) if isinstance(feet, str) else tuple(feet)
        self._index_maps()
        q = robot.q0 if q0 is None else q0
        v = np.zeros(robot.nv) if v0 is None else v0
        self.set_state(q, v)

    # ------------------------------------------------------------------ conversions
    def _index_maps(self) -> None:
        """Where each Pinocchio coordinate lives in qpos / qvel (matched by joint name)."""
        model, mj = self.robot.model, self.mj_model
        self._qpos = np.zeros(model.nq, dtype=np.intp)
        self._qvel = np.zeros(model.nv, dtype=np.intp)
        self._free: tuple[int, int, int, int] | None = None  # (q, v, qpos, qvel) starts
        for j in range(1, model.njoints):
            jid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])
            iq, iv = model.idx_qs[j], model.idx_vs[j]
            aq, av = int(mj.jnt_qposadr[jid]), int(mj.jnt_dofadr[jid])
            nq, nv = model.nqs[j], model.nvs[j]
            self._qpos[iq : iq + nq] = np.arange(aq, aq + nq)
            self._qvel[iv : iv + nv] = np.arange(av, av + nv)
            if mj.jnt_type[jid] == mujoco.mjtJoint.mjJNT_FREE:
                self._free = (iq, iv, aq, av)
                # xyzw -> wxyz
                self._qpos[iq + 3 : iq + 7] = [aq + 4, aq + 5, aq + 6, aq + 3]
        self._actuators = np.array(
            [
                mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
                for name in self.robot.joint_names
            ],
            dtype=np.intp,
        )
        self._sites = {
            name: mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, name)
            for name in (mj.site(i).name for i in range(mj.nsite))
        }
        self._foot_geoms = {
            foot: mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, f"{foot}_box")
            for foot in self.feet
        }
        self._root_body = 1 if mj.nbody > 1 else 0

    def _rotation(self, q: np.ndarray) -> np.ndarray:
        iq = self._free[0]
        return pin.Quaternion(q[iq + 3 : iq + 7]).normalized().toRotationMatrix()

    def to_mujoco(self, q: Any, v: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(qpos, qvel)`` of a Pinocchio state ``(q, v)``.

        Raises:
            InvalidInputError: ``q`` (nq,) or ``v`` (nv,) is not finite or of the wrong size,
                or a quaternion is not of unit norm.
        """
        q = self.robot.validate_configuration(q)
        v = vector(v, self.robot.nv, "v")
        qpos = np.zeros(self.mj_model.nq)
        qvel = np.zeros(self.mj_model.nv)
        qpos[self._qpos] = q
        qvel[self._qvel] = v
        if self._free is not None:
            _, iv, _, av = self._free
            qvel[av : av + 3] = self._rotation(q) @ v[iv : iv + 3]
        return qpos, qvel

    def from_mujoco(self, qpos: Any, qvel: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(q, v)`` in Pinocchio's conventions of a MuJoCo state ``(qpos, qvel)``.

        Raises:
            InvalidInputError: ``qpos`` or ``qvel`` is not finite or of the wrong size.
        """
        qpos = vector(qpos, self.mj_model.nq, "qpos")
        qvel = vector(qvel, self.mj_model.nv, "qvel")
        q = qpos[self._qpos]
        v = qvel[self._qvel]
        if self._free is not None:
            _, iv, _, av = self._free
            v[iv : iv + 3] = self._rotation(q).T @ qvel[av : av + 3]
        return q, v

    def velocity_map(self, q: Any) -> np.ndarray:
        """``T(q)`` with ``qvel = T v`` (nv, nv): the change of velocity coordinates.

        Raises:
            InvalidInputError: A bad ``q``.
        """
        q = self.robot.validate_configuration(q)
        nv = self.robot.nv
        t = np.zeros((self.mj_model.nv, nv))
        t[self._qvel, np.arange(nv)] = 1.0
        if self._free is not None:
            _, iv, _, av = self._free
            t[av : av + 3, iv : iv + 3] = self._rotation(q)
        return t

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        """Simulated time since the start [s]."""
        return float(self.mj_data.time)

    @property
    def timestep(self) -> float:
        """The physics step [s]."""
        return float(self.mj_model.opt.timestep)

    @property
    def na(self) -> int:
        """Number of actuated joints (the size of ``tau``)."""
        return len(self._actuators)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The current ``(q, v)`` in Pinocchio's conventions (new arrays)."""
        return self.from_mujoco(self.mj_data.qpos, self.mj_data.qvel)

    def set_state(self, q: Any, v: Any) -> None:
        """Set the state (Pinocchio's conventions) and recompute the contacts at it.

        The time is kept; the torques are set to zero until the next :meth:`step`.

        Raises:
            InvalidInputError: A bad ``q`` or ``v``; the simulation is then unchanged.
        """
        qpos, qvel = self.to_mujoco(q, v)
        self.mj_data.qpos[:] = qpos
        self.mj_data.qvel[:] = qvel
        self.mj_data.qacc_warmstart[:] = 0.0
        self.mj_data.ctrl[:] = 0.0
        mujoco.mj_forward(self.mj_model, self.mj_data)

    def step(self, tau: Any, steps: int = 1) -> None:
        """Apply the actuated torques ``tau`` for ``steps`` physics steps (zero-order hold).

        Args:
            tau: Torques (or forces) of the actuated joints (na,), in the order of
                ``robot.joint_names`` [N·m or N]; clamped to the effort limits when the model
                has them (``effort_limits=True``).
            steps: Number of physics steps, >= 1.

        Raises:
            InvalidInputError: ``tau`` is not finite, beyond ``±1e10`` or not of shape
                ``(na,)``, or ``steps`` is not a positive integer; nothing is stepped.
            NumericalError: The state diverged (MuJoCo then resets it); the simulation is
                put back at its state before the call.
        """
        tau = vector(tau, self.na, "tau")
        if np.any(np.abs(tau) > _MAX_VALUE):
            # MuJoCo would replace the controls by zeros and go on.
            raise InvalidInputError(f"tau must be within ±{_MAX_VALUE:g}, got {tau}")
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise InvalidInputError(f"steps must be a positive integer, got {steps!r}")
        data = self.mj_data
        warnings = [data.warning[w].number for w in _DIVERGENCE]
        before = (data.time, data.qpos.copy(), data.qvel.copy())
        data.ctrl[self._actuators] = tau
        mujoco.mj_step(self.mj_model, data, nstep=int(steps))
        diverged = [data.warning[w].number for w in _DIVERGENCE] != warnings
        if diverged or not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            # MuJoCo has reset its state: put the one before the call back.
            data.qpos[:], data.qvel[:] = before[1], before[2]
            data.qacc_warmstart[:] = 0.0
            data.ctrl[:] = 0.0
            mujoco.mj_forward(self.mj_model, data)
            data.time = before[0]
            raise NumericalError(
                "the simulation diverged (MuJoCo found a position, velocity or acceleration "
                f"that is not finite or beyond {_MAX_VALUE:g})"
            )

    # ------------------------------------------------------------------ measurements
    def _at_current_state(self) -> mujoco.MjData:
        probe = self._probe
        probe.qpos[:] = self.mj_data.qpos
        mujoco.mj_kinematics(self.mj_model, probe)
        mujoco.mj_comPos(self.mj_model, probe)
        return probe

    def com(self) -> np.ndarray:
        """The robot's center of mass in the world at the current state (3,) [m]."""
        return np.array(self._at_current_state().subtree_com[self._root_body])

    @property
    def mass(self) -> float:
        """The robot's total mass [kg]."""
        return float(self.mj_model.body_subtreemass[self._root_body])

    def site_placement(self, name: str) -> pin.SE3:
        """The world placement of a site (a foot or a frame of ``sites``) at the current state.

        Raises:
            UnknownNameError: Not a site of the model.
        """
        sid = self._site(name)
        probe = self._at_current_state()
        return pin.SE3(probe.site_xmat[sid].reshape(3, 3).copy(), probe.site_xpos[sid].copy())

    def _site(self, name: Any) -> int:
        if not isinstance(name, str) or name not in self._sites:
            raise UnknownNameError(close_matches_message("site", name, self._sites))
        return self._sites[name]

    def foot_wrenches(self) -> dict[str, np.ndarray]:
        """The floor's wrench on each foot during the last physics step.

        Each is ``[force (N); moment (N·m)]`` at the sole frame's origin, in the sole frame's
        axes (the LOCAL convention of a 6D contact of ``InverseDynamics``), summed over the
        contact points of the sole box (MuJoCo's contacts, as at the start of the last step;
        after :meth:`set_state`, at the new state with zero torques). Zero for a foot that
        does not touch the floor.

        Returns:
            A dict ``{foot frame: wrench (6,)}``.
        """
        model, data = self.mj_model, self.mj_data
        out = {}
        local = np.zeros(6)
        for foot, geom in self._foot_geoms.items():
            sid = self._sites[foot]
            origin = data.site_xpos[sid]
            rotation = data.site_xmat[sid].reshape(3, 3)
            force = np.zeros(3)
            moment = np.zeros(3)
            for i in range(data.ncon):
                contact = data.contact[i]
                if geom not in (contact.geom1, contact.geom2):
                    continue
                mujoco.mj_contactForce(model, data, i, local)
                axes = contact.frame.reshape(3, 3)  # rows: the contact frame's axes
                # The force is geom1's on geom2 (normal from geom1 to geom2).
                sign = 1.0 if contact.geom2 == geom else -1.0
                f = sign * (axes.T @ local[:3])
                force += f
                moment += np.cross(contact.pos - origin, f) + sign * (axes.T @ local[3:])
            out[foot] = np.concatenate([rotation.T @ force, rotation.T @ moment])
        return out

    def feet_in_contact(self) -> dict[str, bool]:
        """Whether each foot's box touches the floor (a MuJoCo contact at the last step)."""
        data = self.mj_data
        touching = set()
        for i in range(data.ncon):
            touching.update((int(data.contact[i].geom1), int(data.contact[i].geom2)))
        return {foot: geom in touching for foot, geom in self._foot_geoms.items()}


def place_on_floor(
    robot: Robot,
    q: Any = None,
    feet: Sequence[str] = _TALOS_FEET,
    *,
    floor_height: float = 0.0,
    sole_size: Sequence[float] | None = None,
) -> np.ndarray:
    """``q`` with its free-flyer base moved vertically so the lowest sole touches the floor.

    Args:
        robot: A free-flyer robot.
        q: The configuration (nq,); defaults to ``robot.q0``.
        feet: The sole frames.
        floor_height: Height of the floor [m].
        sole_size: As in :func:`mjcf_from_robot` (``None``: from the collision mesh).

    Returns:
        A new configuration, the lowest corner of the sole boxes at ``floor_height``.

    Raises:
        InvalidInputError: A fixed-base robot, a bad ``q`` or setting.
    """
    if not robot.free_flyer:
        raise InvalidInputError("place_on_floor needs a free-flyer robot")
    q = robot.validate_configuration(robot.q0 if q is None else q)
    floor_height = finite_real(floor_height, "floor_height")
    feet = [feet] if isinstance(feet, str) else list(feet)
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    lowest = np.inf
    signs = np.array([[sx, sy, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
    for box in _sole_boxes(robot, feet, sole_size):
        placement = data.oMf[model.getFrameId(box.frame)]
        corners = np.asarray(box.center) + signs * np.asarray(box.half_size)
        lowest = min(
            lowest, float((corners @ placement.rotation.T + placement.translation)[:, 2].min())
        )
    q = q.copy()
    q[model.idx_qs[1] + 2] += floor_height - lowest
    return q
