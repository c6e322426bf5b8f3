"""A robot model on Pinocchio's C++ library, shared by the robot tasks of a stack.

:class:`Robot` is the C++ ``smoothstack::Robot`` (``smoothstack._core.Robot``): it owns a
``pinocchio::Model`` and its ``pinocchio::Data``. One :meth:`Robot.update` per control step
(done by :meth:`smoothstack.Stack.step` when it is given ``q``) computes the kinematics that
every task reads — joint placements, joint Jacobians, frame placements — once; the center of
mass and its Jacobian are computed on first request after an update only, so a stack without
a CoM task does not pay for them. This class adds what stays in Python: loading robots of
example-robot-data, ``pin.SE3`` placements, and a ``pinocchio.Model`` of the same robot
(:attr:`Robot.model`) for simulation and display.

Conventions (as Pinocchio's):

* ``q`` has shape ``(nq,)``; a free-flyer root stores ``[x, y, z, qx, qy, qz, qw]``.
* velocities ``v`` live in the tangent space, shape ``(nv,)``; a free-flyer root has
  its linear then angular velocity, both in the base (LOCAL) frame.
* lengths in m, angles in rad, velocities in m/s and rad/s, efforts in N and N·m.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from numbers import Integral, Real
from typing import Any

import numpy as np
import pinocchio as pin

from . import _core
from ._convert import vector
from .exceptions import InvalidInputError, NotUpdatedError, UnknownNameError
from .names import close_matches_message

__all__ = ["Robot", "NotUpdatedError"]


def _same_inertias(a: pin.Model, b: pin.Model) -> bool:
    """Whether two models of a robot have the same joints' inertias and armature."""
    if a.njoints != b.njoints or a.nv != b.nv:
        return False
    same = np.array_equal(np.asarray(a.armature), np.asarray(b.armature))
    for ia, ib in zip(a.inertias, b.inertias, strict=True):
        same = same and abs(ia.mass - ib.mass) <= 1e-12 * max(1.0, ib.mass)
        same = same and np.allclose(ia.lever, ib.lever, rtol=0, atol=1e-12)
        same = same and np.allclose(ia.inertia, ib.inertia, rtol=0, atol=1e-12)
    return bool(same)


_REFERENCE_FRAMES = {
    pin.LOCAL: "local",
    pin.WORLD: "world",
    pin.LOCAL_WORLD_ALIGNED: "local_world_aligned",
}


class Robot(_core.Robot):
    """A robot on Pinocchio's C++ library, updated once per control step for all its tasks.

    Args:
        urdf: A URDF file, or the URDF's XML text.
        srdf: An optional SRDF file (or XML text) whose reference configurations are loaded.
        free_flyer: Add a free-flyer root joint (a floating base).
        reference: The reference configuration used as :attr:`q0` when the SRDF has it. If it
            lacks it, ``q0`` is the neutral configuration when the name is the default
            ``"half_sitting"`` (or ``None``); any other missing name raises.
        q0: An explicit default configuration ``(nq,)`` (overrides ``reference``).
        locked_joints: Joints removed from the model, locked at their value in ``q0``.
        name: The robot's name; defaults to the URDF's.
        package_dirs: Directories searched for ``package://`` meshes (display only).
        rotor_parameters: Whether the SRDF's rotor parameters (``<rotor_params>``: each
            joint's rotor inertia I_r and gear ratio n) give the joints their armature
            I_r·n², the motor's inertia seen at the joint, as example-robot-data's loaders do.
        armature: The armature [kg·m², kg for a prismatic joint] of every actuated velocity
            coordinate (a number) or of each (``len(v_indices)`` numbers, in
            :attr:`v_indices` order), finite and ≥ 0, instead of the SRDF's. The mass matrix
            of :class:`InverseDynamics` and the simulated robot (:attr:`model`) both have it;
            see :attr:`armature`.

    Raises:
        InvalidInputError: A file cannot be found or parsed, ``q0`` is invalid, or the
            armature (given, or the SRDF's rotor parameters) is not finite and ≥ 0 or has the
            wrong size.
        UnknownNameError: ``reference`` or a locked joint is not in the model.
    """

    def __init__(
        self,
        urdf: str | os.PathLike,
        *,
        srdf: str | os.PathLike | None = None,
        free_flyer: bool = False,
        reference: str | None = "half_sitting",
        q0: Any = None,
        locked_joints: Iterable[str] = (),
        name: str | None = None,
        package_dirs: str | Iterable[str] | None = None,
        rotor_parameters: bool = True,
        armature: Any = None,
    ) -> None:
        if not isinstance(urdf, (str, os.PathLike)):
            raise InvalidInputError(
                f"urdf must be a path or the URDF's XML text, got {type(urdf).__name__}"
            )
        if srdf is not None and not isinstance(srdf, (str, os.PathLike)):
            raise InvalidInputError(f"srdf must be a path or XML text, got {type(srdf).__name__}")
        if reference is not None and not isinstance(reference, str):
            raise InvalidInputError(f"reference must be a string, got {reference!r}")
        locked = [locked_joints] if isinstance(locked_joints, str) else list(locked_joints)
        if isinstance(armature, (Real, np.floating, np.integer)) and not isinstance(armature, bool):
            armature = [armature]  # one number: every actuated coordinate
        super().__init__(
            str(urdf),
            "" if srdf is None else str(srdf),
            bool(free_flyer),
            "" if reference is None else reference,
            [str(j) for j in locked],
            "" if name is None else str(name),
            rotor_parameters,
            armature,
        )
        self._rotor_parameters = bool(rotor_parameters)
        text = str(urdf)
        self.urdf_path: str | None = None if text.lstrip().startswith("<") else text
        self._urdf = text
        self.srdf_path: str | None = None
        if srdf is not None and not str(srdf).lstrip().startswith("<"):
            self.srdf_path = str(srdf)
        self._srdf = None if srdf is None else str(srdf)
        self._locked = locked
        self._reference = "" if reference is None else reference
        if package_dirs is None:
            self.package_dirs: list[str] = []
        elif isinstance(package_dirs, (str, os.PathLike)):
            self.package_dirs = [str(package_dirs)]
        else:
            self.package_dirs = [str(p) for p in package_dirs]
        if q0 is not None:
            self._set_q0(vector(q0, self.nq, "q0"))
        self._pin_model: pin.Model | None = None
        self._visual_model: Any = None

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_example(cls, name: str, *, verbose: bool = False, armature: Any = None) -> Robot:
        """Load a robot of example-robot-data by name (``"talos"``, ``"ur5"``, ``"panda"``...).

        The loader gives the files; its reference configuration (e.g. TALOS's
        ``half_sitting``) becomes ``q0``, joints its model has removed are locked, and its
        armature (TALOS's, from the rotor parameters of its SRDF) is the robot's, unless
        ``armature`` is given (see :class:`Robot`).

        Raises:
            UnknownNameError: ``name`` is not an example-robot-data robot (the message
                lists the close matches).
        """
        from example_robot_data import robots_loader

        if not isinstance(name, str) or name not in robots_loader.ROBOTS:
            raise UnknownNameError(close_matches_message("robot", name, robots_loader.ROBOTS))
        inst = robots_loader.ROBOTS[name](verbose=verbose)
        wrapper = inst.robot
        urdf = inst.df_path
        srdf = getattr(inst, "srdf_path", None)
        if srdf is not None and not os.path.isfile(srdf):
            srdf = None
        free_flyer = bool(getattr(inst, "free_flyer", False))
        full = _core.Robot(urdf, srdf or "", free_flyer, "", [], "", False)
        reference = getattr(inst, "ref_posture", None)
        if reference not in full.configurations:
            reference = None
        kept = set(wrapper.model.names)
        locked = [j for j in full.joint_names if j not in kept]
        package_dirs = []
        if getattr(inst, "model_path", None):
            package_dirs = [os.path.join(inst.model_path, "../..")]
        robot = cls(
            urdf,
            srdf=srdf,
            free_flyer=free_flyer,
            reference=reference,
            locked_joints=locked,
            name=name,
            package_dirs=package_dirs,
            # the loader reads the rotor parameters of some SRDFs only (TALOS's)
            rotor_parameters=bool(getattr(inst, "has_rotor_parameters", False)),
            armature=armature,
        )
        q0 = np.array(wrapper.q0, dtype=np.float64)
        if q0.shape == (robot.nq,):
            robot._set_q0(q0)
        # The loader's model when it is the robot of the files (its extras kept: the free
        # flyer's position limits...); not when it is another (TALOS's legs alone, without the
        # mass of the rest) or has another armature: the controller's model is the files'.
        if robot.nq == wrapper.model.nq and _same_inertias(wrapper.model, robot.model):
            robot._pin_model = wrapper.model
            if armature is not None:
                robot._pin_model = pin.Model(wrapper.model)
                robot._pin_model.armature = np.array(robot.armature)
        robot._visual_model = getattr(wrapper, "visual_model", None)
        return robot

    @classmethod
    def from_urdf(
        cls,
        path: str,
        package_dirs: str | Iterable[str] | None = None,
        free_flyer: bool = False,
        srdf: str | None = None,
        reference: str | None = "half_sitting",
        *,
        name: str | None = None,
        rotor_parameters: bool = True,
        armature: Any = None,
    ) -> Robot:
        """Build the robot of a URDF file (see :class:`Robot`; no geometry is loaded).

        Raises:
            InvalidInputError: A file cannot be read or parsed.
            UnknownNameError: ``reference`` is not in the SRDF (unless it is the default).
        """
        if not isinstance(path, (str, os.PathLike)) or not os.path.isfile(path):
            raise InvalidInputError(f"URDF file not found: {path!r}")
        if srdf is not None and (
            not isinstance(srdf, (str, os.PathLike)) or not os.path.isfile(srdf)
        ):
            raise InvalidInputError(f"SRDF file not found: {srdf!r}")
        return cls(
            path,
            srdf=srdf,
            free_flyer=free_flyer,
            reference=reference,
            name=name,
            package_dirs=package_dirs,
            rotor_parameters=rotor_parameters,
            armature=armature,
        )

    # ------------------------------------------------------------------ Python-side models
    @property
    def model(self) -> pin.Model:
        """A ``pinocchio.Model`` of the same robot, for simulation and display.

        Built on first use from the same files (the C++ model is not shared with
        Pinocchio's Python bindings), with the C++ model's :attr:`armature`; the kinematics
        of the control cycle never use it. The simulator (:mod:`smoothstack.physics`) builds
        the simulated robot from it: the robot the controller models.
        """
        if self._pin_model is None:
            root = (pin.JointModelFreeFlyer(),) if self.free_flyer else ()
            if self.urdf_path is not None:
                model = pin.buildModelFromUrdf(self.urdf_path, *root)
            else:
                model = pin.buildModelFromXML(self._urdf, *root)
            if self._srdf is not None:
                if self.srdf_path is not None:
                    pin.loadReferenceConfigurations(model, self.srdf_path, False)
                else:
                    pin.loadReferenceConfigurationsFromXML(model, self._srdf, False)
            if self._locked:
                ids = [model.getJointId(j) for j in self._locked]
                unlocked = _core.Robot(
                    self._urdf, self._srdf or "", self.free_flyer, self._reference, [], ""
                )
                model = pin.buildReducedModel(model, ids, np.asarray(unlocked.q0))
            model.armature = np.array(self.armature)  # the SRDF's rotor parameters, or given
            model.name = self.name
            self._pin_model = model
        return self._pin_model

    @property
    def visual_model(self) -> Any:
        """The visual ``pin.GeometryModel``, loaded from :attr:`urdf_path` on first use.

        ``None`` if the robot was built from XML text.
        """
        if self._visual_model is None and self.urdf_path is not None:
            self._visual_model = pin.buildGeomFromUrdf(
                self.model, self.urdf_path, pin.GeometryType.VISUAL, package_dirs=self.package_dirs
            )
        return self._visual_model

    # ------------------------------------------------------------------ names
    def joint_id(self, name: str) -> int:
        """Return the Pinocchio joint id of ``name`` (any joint but the universe).

        Raises:
            UnknownNameError: No such joint (the message lists the close matches).
        """
        if not isinstance(name, str):
            raise UnknownNameError(f"unknown joint {name!r}")
        return super().joint_id(name)

    def frame_id(self, name: str | int) -> int:
        """Return the frame id of ``name`` (an id is checked and returned as is).

        Raises:
            UnknownNameError: No such frame (the message lists the close matches).
            InvalidInputError: ``name`` is neither a string nor a valid frame id.
        """
        if isinstance(name, str):
            return self._frame_id(name)
        if isinstance(name, (Integral, np.integer)) and not isinstance(name, bool):
            self._check_frame_id(int(name))
            return int(name)
        raise InvalidInputError(f"a frame is a name or an id, got {type(name).__name__}")

    def frame_name(self, frame: str | int) -> str:
        """The name of a frame given by name or id."""
        return self.frame_names[self.frame_id(frame)]

    # ------------------------------------------------------------------ kinematic queries
    def frame_placement(self, frame: str | int) -> pin.SE3:
        """Return the placement ``oMf`` of a frame in the world (a copy, m).

        Raises:
            NotUpdatedError: Before the first :meth:`update`.
            UnknownNameError: No such frame.
        """
        return pin.SE3(self._frame_placement(self.frame_id(frame)))

    def frame_jacobian(self, frame: str | int, reference: Any = pin.LOCAL) -> np.ndarray:
        """Return the frame Jacobian, shape ``(6, nv)``, rows ``[linear; angular]``.

        Args:
            frame: Frame name or id.
            reference: ``pin.LOCAL`` (twist in the frame), ``pin.WORLD`` or
                ``pin.LOCAL_WORLD_ALIGNED`` (frame origin velocity in world axes).
        """
        fid = self.frame_id(frame)
        if reference not in _REFERENCE_FRAMES:
            raise InvalidInputError(f"reference must be a pin.ReferenceFrame, got {reference!r}")
        return self._frame_jacobian(fid, _REFERENCE_FRAMES[reference])

    def configuration_from(self, values: Mapping[str, Any], q: Any = None) -> np.ndarray:
        """Return ``q`` (default :attr:`q0`) with some joints set by name.

        Args:
            values: Joint name → its coordinates (a float for a 1-dof joint, else an
                array of the joint's ``nq``).
            q: The base configuration; defaults to :attr:`q0`.

        Raises:
            UnknownNameError: An unknown joint.
            InvalidInputError: A value of the wrong size.
        """
        out = self.q0 if q is None else self.validate_configuration(q)
        for jname, value in values.items():
            start, nq = self.joint_q_index(jname), self.joint_nq(jname)
            out[start : start + nq] = vector(np.atleast_1d(value), nq, f"value of joint {jname!r}")
        return out

    def __repr__(self) -> str:
        base = "free-flyer" if self.free_flyer else "fixed-base"
        return f"Robot({self.name!r}, {base}, nq={self.nq}, nv={self.nv})"
