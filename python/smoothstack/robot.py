"""A robot model on Pinocchio, shared by the robot tasks of a stack.

A :class:`Robot` owns a ``pinocchio.Model`` and its ``pinocchio.Data``. One call to
:meth:`Robot.update` per control step computes the kinematics that every task of the
stack reads (frame placements and the joint Jacobians); the center of mass and its
Jacobian are computed on first request only, so a stack without a CoM task does not
pay for them.

Conventions (as Pinocchio's):

* ``q`` has shape ``(nq,)``; a free-flyer root stores ``[x, y, z, qx, qy, qz, qw]``.
* velocities ``v`` live in the tangent space, shape ``(nv,)``; a free-flyer root has
  its linear then angular velocity, both in the base (LOCAL) frame.
* lengths in m, angles in rad, velocities in m/s and rad/s, efforts in N and N·m.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable, Mapping
from numbers import Integral
from typing import Any

import numpy as np
import pinocchio as pin

from ._convert import real, real_array
from .exceptions import InvalidInputError, NotUpdatedError, UnknownNameError

__all__ = ["Robot", "NotUpdatedError", "close_matches_message"]


def close_matches_message(kind: str, name: object, candidates: Iterable[str]) -> str:
    """Return the message of an :class:`UnknownNameError` with the closest matches.

    Args:
        kind: What was looked up, e.g. ``"frame"``, ``"joint"`` or ``"robot"``.
        name: The name that was not found.
        candidates: The valid names.

    Returns:
        A message such as ``unknown frame 'tool' (closest matches: 'tool0', 'tool1')``.
    """
    names = list(candidates)
    matches = difflib.get_close_matches(str(name), names, n=5, cutoff=0.5)
    if not matches:
        # Fall back on substring matches so that e.g. "gripper" still suggests something.
        needle = str(name).lower()
        matches = [n for n in names if needle and (needle in n.lower() or n.lower() in needle)]
        matches = matches[:5]
    if matches:
        hint = ", ".join(repr(m) for m in matches)
        return f"unknown {kind} {name!r} (closest matches: {hint})"
    return f"unknown {kind} {name!r} ({len(names)} {kind}s available, no close match)"


def _as_vector(value: Any, size: int, what: str) -> np.ndarray:
    """Convert ``value`` to a finite float64 vector of shape ``(size,)`` (a new array)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise InvalidInputError(f"{what} must be an array of shape ({size},), got {value!r}")
    arr = np.array(real_array(value, what), copy=True)  # no strings, bools or objects
    if arr.shape != (size,):
        raise InvalidInputError(f"{what} must have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be finite (got NaN or Inf)")
    return arr


def _as_real(value: Any, what: str) -> float:
    """Convert ``value`` to a finite float (bools are refused)."""
    out = real(value, what)
    if not np.isfinite(out):
        raise InvalidInputError(f"{what} must be finite, got {out}")
    return out


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=np.float64, copy=True)
    arr.flags.writeable = False
    return arr


class Robot:
    """A Pinocchio model and data, updated once per control step for all tasks.

    Args:
        model: The kinematic model. The robot keeps a reference to it (not a copy).
        q0: The default configuration, shape ``(nq,)``. When ``None``, the reference
            configuration named ``reference`` is used if the model has it, otherwise
            ``pin.neutral(model)``.
        reference: The name of the SRDF reference configuration used as ``q0``. If the
            model lacks it, ``q0`` falls back on the neutral configuration when the name is
            the default ``"half_sitting"``; any other missing name raises.
        name: The robot's name; defaults to ``model.name``.
        visual_model: An optional ``pin.GeometryModel`` for display (kept, never used
            by the kinematics).

    Attributes:
        quaternion_tolerance: Largest accepted deviation ``| ‖quat‖ − 1 |`` of the
            quaternions (and unit complex numbers) of ``q`` in :meth:`update`,
            :meth:`integrate` and :meth:`difference`.

    Raises:
        InvalidInputError: ``model`` is not a ``pin.Model`` or ``q0`` is not a valid
            configuration.
        UnknownNameError: ``reference`` is not one of the model's reference configurations.
    """

    quaternion_tolerance: float = 1e-6

    def __init__(
        self,
        model: pin.Model,
        *,
        q0: Any = None,
        reference: str | None = "half_sitting",
        name: str | None = None,
        visual_model: Any = None,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise InvalidInputError(f"model must be a pinocchio.Model, got {type(model).__name__}")
        self._model = model
        self._data = model.createData()
        self._name = str(name) if name is not None else str(model.name)
        self._visual_model = visual_model
        # Where the model came from (None for a bare model); used for display only.
        self.urdf_path: str | None = None
        self.srdf_path: str | None = None
        self.package_dirs: list[str] = []

        self._free_flyer = (
            model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"
        )
        first = 2 if self._free_flyer else 1
        # Actuated joints: every joint but the universe and a free-flyer root; joints
        # without velocity (e.g. mimic joints) are not driven independently.
        self._joint_ids = [j for j in range(first, model.njoints) if model.joints[j].nv > 0]
        self._joint_names = [str(model.names[j]) for j in self._joint_ids]
        q_idx: list[int] = []
        v_idx: list[int] = []
        for j in self._joint_ids:
            jm = model.joints[j]
            q_idx.extend(range(jm.idx_q, jm.idx_q + jm.nq))
            v_idx.extend(range(jm.idx_v, jm.idx_v + jm.nv))
        self._q_indices = np.array(q_idx, dtype=np.intp)
        self._v_indices = np.array(v_idx, dtype=np.intp)
        self._q_indices.flags.writeable = False
        self._v_indices.flags.writeable = False

        self._configurations = {
            str(e.key()): np.array(e.data(), dtype=np.float64)
            for e in model.referenceConfigurations
        }
        if q0 is not None:
            self._q0 = self._validate_q(q0, "q0")
        elif reference is not None and reference in self._configurations:
            self._q0 = self._validate_q(self._configurations[reference], f"{reference!r}")
        elif reference is None or reference == "half_sitting":
            self._q0 = pin.neutral(model)
        else:
            raise UnknownNameError(
                close_matches_message("reference configuration", reference, self._configurations)
            )
        self._q0.flags.writeable = False

        self._q: np.ndarray | None = None
        self._last_input: bytes | None = None
        self._com_valid = False
        self._revision = 0

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_example(cls, name: str, *, verbose: bool = False) -> Robot:
        """Load a robot of example-robot-data by name (``"talos"``, ``"ur5"``, ``"panda"``...).

        The reference configuration of the loader (e.g. TALOS's ``half_sitting``) becomes
        ``q0``; its visual model is kept for display.

        Args:
            name: A key of ``example_robot_data.robots_loader.ROBOTS``.
            verbose: Passed to the loader.

        Returns:
            The robot, not yet updated.

        Raises:
            UnknownNameError: ``name`` is not an example-robot-data robot (the message
                lists the close matches).
        """
        from example_robot_data import robots_loader

        if not isinstance(name, str) or name not in robots_loader.ROBOTS:
            raise UnknownNameError(close_matches_message("robot", name, robots_loader.ROBOTS))
        inst = robots_loader.ROBOTS[name](verbose=verbose)
        wrapper = inst.robot
        robot = cls(
            wrapper.model,
            q0=np.array(wrapper.q0, dtype=np.float64),
            name=name,
            visual_model=getattr(wrapper, "visual_model", None),
        )
        robot.urdf_path = getattr(inst, "df_path", None)
        robot.srdf_path = getattr(inst, "srdf_path", None)
        if robot.urdf_path is not None and getattr(inst, "model_path", None):
            robot.package_dirs = [os.path.join(inst.model_path, "../..")]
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
    ) -> Robot:
        """Build the kinematic model of a URDF file (no geometry is loaded).

        Args:
            path: The URDF file.
            package_dirs: Directories searched for ``package://`` meshes; kept in
                :attr:`package_dirs` for the lazily loaded :attr:`visual_model`.
            free_flyer: Add a free-flyer root joint (a floating base).
            srdf: An optional SRDF file whose reference configurations are loaded.
            reference: The reference configuration used as ``q0`` (see :class:`Robot`).
            name: The robot's name; defaults to the URDF's.

        Returns:
            The robot, not yet updated.

        Raises:
            InvalidInputError: A file cannot be read or parsed.
            UnknownNameError: ``reference`` is not in the SRDF (unless it is the default).
        """
        if not isinstance(path, (str, os.PathLike)) or not os.path.isfile(path):
            raise InvalidInputError(f"URDF file not found: {path!r}")
        try:
            if free_flyer:
                model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
            else:
                model = pin.buildModelFromUrdf(str(path))
            if srdf is not None:
                if not os.path.isfile(srdf):
                    raise InvalidInputError(f"SRDF file not found: {srdf!r}")
                pin.loadReferenceConfigurations(model, str(srdf), False)
        except InvalidInputError:
            raise
        except (RuntimeError, ValueError) as exc:
            raise InvalidInputError(f"cannot load {path!r}: {exc}") from None
        robot = cls(model, reference=reference, name=name)
        robot.urdf_path = str(path)
        robot.srdf_path = None if srdf is None else str(srdf)
        if package_dirs is None:
            robot.package_dirs = []
        elif isinstance(package_dirs, (str, os.PathLike)):
            robot.package_dirs = [str(package_dirs)]
        else:
            robot.package_dirs = [str(p) for p in package_dirs]
        return robot

    # ------------------------------------------------------------------ properties
    @property
    def model(self) -> pin.Model:
        """The Pinocchio model."""
        return self._model

    @property
    def data(self) -> pin.Data:
        """The Pinocchio data, valid for :attr:`q` after :meth:`update`."""
        return self._data

    @property
    def name(self) -> str:
        """The robot's name."""
        return self._name

    @property
    def nq(self) -> int:
        """Dimension of the configuration ``q``."""
        return int(self._model.nq)

    @property
    def nv(self) -> int:
        """Dimension of the tangent space (velocities, Jacobian columns)."""
        return int(self._model.nv)

    @property
    def free_flyer(self) -> bool:
        """Whether the root joint is a free flyer (a floating base)."""
        return self._free_flyer

    @property
    def configurations(self) -> dict[str, np.ndarray]:
        """The SRDF reference configurations, name → ``q`` (copies)."""
        return {k: v.copy() for k, v in self._configurations.items()}

    @property
    def q0(self) -> np.ndarray:
        """The default configuration (reference configuration or neutral), a copy."""
        return self._q0.copy()

    @property
    def q(self) -> np.ndarray | None:
        """The configuration of the last :meth:`update` (normalized copy), or ``None``."""
        return None if self._q is None else self._q.copy()

    @property
    def is_updated(self) -> bool:
        """Whether :meth:`update` has been called (the kinematic queries are valid)."""
        return self._q is not None

    @property
    def revision(self) -> int:
        """Counts the kinematic recomputations; changes whenever :attr:`data` changes."""
        return self._revision

    @property
    def joint_names(self) -> list[str]:
        """The actuated joints, in model order (no universe, no free-flyer root)."""
        return list(self._joint_names)

    @property
    def q_indices(self) -> np.ndarray:
        """Indices in ``q`` of the actuated joints' coordinates (read-only, model order)."""
        return self._q_indices

    @property
    def v_indices(self) -> np.ndarray:
        """Indices in ``v`` of the actuated joints' velocities (read-only, model order)."""
        return self._v_indices

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower position limits of the actuated joints, over ``q[q_indices]`` (m or rad)."""
        return _readonly(self._model.lowerPositionLimit[self._q_indices])

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper position limits of the actuated joints, over ``q[q_indices]`` (m or rad)."""
        return _readonly(self._model.upperPositionLimit[self._q_indices])

    @property
    def velocity_limits(self) -> np.ndarray:
        """Velocity limits of the actuated joints, over ``v[v_indices]`` (m/s or rad/s)."""
        return _readonly(self._model.velocityLimit[self._v_indices])

    @property
    def effort_limits(self) -> np.ndarray:
        """Effort limits of the actuated joints, over ``v[v_indices]`` (N or N·m)."""
        return _readonly(self._model.effortLimit[self._v_indices])

    @property
    def visual_model(self) -> Any:
        """The visual ``pin.GeometryModel``, loaded from :attr:`urdf_path` on first use.

        ``None`` if the robot was built from a bare model.
        """
        if self._visual_model is None and self.urdf_path is not None:
            self._visual_model = pin.buildGeomFromUrdf(
                self._model, self.urdf_path, pin.GeometryType.VISUAL, package_dirs=self.package_dirs
            )
        return self._visual_model

    # ------------------------------------------------------------------ names
    def joint_id(self, name: str) -> int:
        """Return the Pinocchio joint id of ``name`` (any joint but the universe).

        Raises:
            UnknownNameError: No such joint (the message lists the close matches).
        """
        if isinstance(name, str) and name != "universe" and self._model.existJointName(name):
            return int(self._model.getJointId(name))
        raise UnknownNameError(close_matches_message("joint", name, list(self._model.names)[1:]))

    def joint_q_index(self, name: str) -> int:
        """Return the index in ``q`` of the first coordinate of joint ``name``."""
        return int(self._model.joints[self.joint_id(name)].idx_q)

    def joint_v_index(self, name: str) -> int:
        """Return the index in ``v`` of the first velocity of joint ``name``."""
        return int(self._model.joints[self.joint_id(name)].idx_v)

    def frame_id(self, name: str | int) -> int:
        """Return the frame id of ``name`` (an id is checked and returned as is).

        Raises:
            UnknownNameError: No such frame (the message lists the close matches).
            InvalidInputError: ``name`` is neither a string nor a valid frame id.
        """
        if isinstance(name, str):
            if self._model.existFrame(name):
                return int(self._model.getFrameId(name))
            raise UnknownNameError(
                close_matches_message("frame", name, [f.name for f in self._model.frames])
            )
        if isinstance(name, (Integral, np.integer)) and not isinstance(name, bool):
            if 0 <= int(name) < self._model.nframes:
                return int(name)
            raise InvalidInputError(f"frame id {name} out of range [0, {self._model.nframes})")
        raise InvalidInputError(f"a frame is a name or an id, got {type(name).__name__}")

    # ------------------------------------------------------------------ configurations
    def _validate_q(self, q: Any, what: str = "q") -> np.ndarray:
        """Check shape, finiteness and normalization; return a normalized copy."""
        arr = _as_vector(q, self.nq, what)
        if self._model.nq != self._model.nv:
            if not pin.isNormalized(self._model, arr, self.quaternion_tolerance):
                raise InvalidInputError(
                    f"{what} has a quaternion (or unit complex) that is not normalized "
                    f"within {self.quaternion_tolerance:g}"
                )
            arr = pin.normalize(self._model, arr)
        return arr

    def validate_configuration(self, q: Any, what: str = "q") -> np.ndarray:
        """Return a normalized float64 copy of ``q`` after checking it.

        Raises:
            InvalidInputError: Not of shape ``(nq,)``, not finite, or a quaternion (unit
                complex) off the unit sphere by more than :attr:`quaternion_tolerance`.
        """
        return self._validate_q(q, what)

    def _validate_v(self, v: Any, what: str = "v") -> np.ndarray:
        return _as_vector(v, self.nv, what)

    def update(self, q: Any) -> None:
        """Compute the kinematics at ``q`` once for every task.

        Runs ``pin.computeJointJacobians`` (which includes the forward-kinematics pass:
        joint placements ``oMi`` and the joint Jacobians in WORLD) and
        ``pin.updateFramePlacements``. The CoM and its Jacobian are computed lazily by
        :meth:`com` / :meth:`com_jacobian`. Nothing is recomputed when ``q`` is
        bit-identical to the last update.

        Args:
            q: Configuration, shape ``(nq,)``, finite; quaternions normalized within
                :attr:`quaternion_tolerance` (they are renormalized for the computation).

        Raises:
            InvalidInputError: ``q`` is invalid; the robot is then left unchanged.
        """
        if isinstance(q, np.ndarray) and q.dtype == np.float64 and q.shape == (self.nq,):
            key = q.tobytes()
            if key == self._last_input:
                return
        else:
            key = None
        arr = self._validate_q(q)
        if key is None:
            key = np.asarray(q, dtype=np.float64).tobytes()
            if key == self._last_input:
                return
        pin.computeJointJacobians(self._model, self._data, arr)
        pin.updateFramePlacements(self._model, self._data)
        arr.flags.writeable = False
        self._q = arr
        self._last_input = key
        self._com_valid = False
        self._revision += 1

    def integrate(self, q: Any, v: Any, dt: float = 1.0) -> np.ndarray:
        """Return ``q ⊕ v·dt`` (``pin.integrate(model, q, v*dt)``), a new configuration.

        Args:
            q: Configuration, shape ``(nq,)``.
            v: Tangent velocity, shape ``(nv,)`` (m/s, rad/s).
            dt: Duration (s), finite, may be negative.

        Raises:
            InvalidInputError: Wrong shape, non-finite value or unnormalized quaternion.
        """
        qa = self._validate_q(q)
        va = self._validate_v(v)
        h = _as_real(dt, "dt")
        return np.asarray(pin.integrate(self._model, qa, va * h), dtype=np.float64)

    def difference(self, q0: Any, q1: Any) -> np.ndarray:
        """Return the tangent vector ``v`` with ``integrate(q0, v, 1) = q1``, shape ``(nv,)``.

        Raises:
            InvalidInputError: Wrong shape, non-finite value or unnormalized quaternion.
        """
        a = self._validate_q(q0, "q0")
        b = self._validate_q(q1, "q1")
        return np.asarray(pin.difference(self._model, a, b), dtype=np.float64)

    def neutral(self) -> np.ndarray:
        """Return ``pin.neutral(model)``."""
        return np.asarray(pin.neutral(self._model), dtype=np.float64)

    # ------------------------------------------------------------------ kinematic queries
    def _require_update(self, what: str) -> None:
        if self._q is None:
            raise NotUpdatedError(
                f"{what} of robot {self._name!r} queried before the first Robot.update(q)"
            )

    def frame_placement(self, frame: str | int) -> pin.SE3:
        """Return the placement ``oMf`` of a frame in the world (a copy, m).

        Raises:
            NotUpdatedError: Before the first :meth:`update`.
            UnknownNameError: No such frame.
        """
        fid = self.frame_id(frame)
        self._require_update("frame_placement")
        return pin.SE3(self._data.oMf[fid])

    def frame_jacobian(self, frame: str | int, reference: Any = pin.LOCAL) -> np.ndarray:
        """Return the frame Jacobian, shape ``(6, nv)``, rows ``[linear; angular]``.

        Args:
            frame: Frame name or id.
            reference: ``pin.LOCAL`` (twist in the frame), ``pin.WORLD`` or
                ``pin.LOCAL_WORLD_ALIGNED`` (frame origin velocity in world axes).

        Raises:
            NotUpdatedError: Before the first :meth:`update`.
            UnknownNameError: No such frame.
            InvalidInputError: ``reference`` is not a ``pin.ReferenceFrame``.
        """
        fid = self.frame_id(frame)
        if not isinstance(reference, pin.ReferenceFrame):
            raise InvalidInputError(f"reference must be a pin.ReferenceFrame, got {reference!r}")
        self._require_update("frame_jacobian")
        return np.array(pin.getFrameJacobian(self._model, self._data, fid, reference))

    def _ensure_com(self) -> None:
        self._require_update("the center of mass")
        if not self._com_valid:
            # Reuses the joint Jacobians of update(); also fills data.com[0].
            pin.jacobianCenterOfMass(self._model, self._data, False)
            self._com_valid = True

    def com(self) -> np.ndarray:
        """Return the center of mass in the world, shape ``(3,)`` (m), a copy."""
        self._ensure_com()
        return np.array(self._data.com[0], dtype=np.float64)

    def com_jacobian(self) -> np.ndarray:
        """Return the CoM Jacobian in the world, shape ``(3, nv)``, a copy."""
        self._ensure_com()
        return np.array(self._data.Jcom, dtype=np.float64)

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
        out = self._q0.copy() if q is None else self._validate_q(q)
        for jname, value in values.items():
            jm = self._model.joints[self.joint_id(jname)]
            out[jm.idx_q : jm.idx_q + jm.nq] = _as_vector(
                np.atleast_1d(value), jm.nq, f"value of joint {jname!r}"
            )
        return out

    def __repr__(self) -> str:
        base = "free-flyer" if self._free_flyer else "fixed-base"
        return f"Robot({self._name!r}, {base}, nq={self.nq}, nv={self.nv})"
